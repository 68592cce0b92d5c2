"""An observation that does not depend on N or on the order of the UEs (``obs_served=False`` with
``obs_coverage``): the same size for any N, and a shuffled layout gives the same observations and actions."""

import json

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env, uav_mec_v0

VIEW = {"obs_coverage": True, "obs_time": True, "obs_served": False, "action_encoding": "cartesian"}


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_without_the_served_block_the_observation_is_the_rest_of_the_full_one(backend):
    full = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, **{**VIEW, "obs_served": True})
    lean = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, **VIEW)
    n, m = full.config.num_ues, 3
    assert lean.observation_space("uav_0").shape[0] == full.observation_space("uav_0").shape[0] - n
    o_full, _ = full.reset(seed=2)
    o_lean, _ = lean.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(4):
        for a in full.agents:  # the S_n / T block sits after the position and the M - 1 distances
            np.testing.assert_array_equal(np.delete(o_full[a], np.s_[m + 1 : m + 1 + n]), o_lean[a])
            assert lean.observation_space(a).contains(o_lean[a])
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in full.agents}
        o_full, *_ = full.step(actions)
        o_lean, *_ = lean.step(actions)
    full_state = np.delete(full.state().reshape(m, -1), np.s_[m + 1 : m + 1 + n], 1).reshape(-1)
    np.testing.assert_array_equal(full_state, lean.state())


def test_the_observation_size_does_not_depend_on_n():
    sizes = {n: uav_mec_v0.parallel_env(num_uavs=3, num_ues=n, **VIEW).observation_space("uav_0").shape for n in (25, 50, 100)}
    assert len(set(sizes.values())) == 1, sizes
    paper = {n: uav_mec_v0.parallel_env(num_uavs=3, num_ues=n).observation_space("uav_0").shape for n in (25, 50)}
    assert paper[25] != paper[50]  # the paper's observation holds one S_n / T per UE


def test_shuffled_ues_give_the_same_observations_and_actions():
    env = make_vec_env(1, seed=0, num_uavs=3, ue_layout="random", **VIEW)
    model = MAT("MlpPolicy", env, seed=0, learning_starts=10, buffer_size=100,
                policy_kwargs={"net_arch": [32], "share_actor": True})  # fmt: skip
    ues = np.random.default_rng(4).uniform(0, 100, (50, 2))
    shuffled = ues[np.random.default_rng(5).permutation(50)]
    envs = {}
    for name, layout in (("layout", ues), ("shuffled", shuffled)):
        envs[name] = uav_mec_v0.parallel_env(num_uavs=3, ue_layout="random", **VIEW)
        envs[name].reset(seed=1, options={"ue_positions": layout})
    obs = {name: np.stack([e._visible()[m] for m in range(3)]) for name, e in envs.items()}
    changed = 0
    for _ in range(8):
        np.testing.assert_allclose(obs["layout"], obs["shuffled"], rtol=1e-5, atol=1e-6)
        acts = {name: model.predict(o, deterministic=True)[0] for name, o in obs.items()}
        np.testing.assert_allclose(acts["layout"], acts["shuffled"], atol=1e-5)
        for name, e in envs.items():
            out = e.step({f"uav_{m}": acts[name][m] for m in range(3)})[0]
            obs[name] = np.stack([out[f"uav_{m}"] for m in range(3)])
        changed += not np.allclose(obs["layout"][:, 2:], 0)
    assert changed  # the UAVs saw UEs (the coverage sums are not all zero)


@pytest.fixture(scope="module")
def anywhere(tmp_path_factory):
    """A tiny run of the rl-any preset on the random-layout scenario, M = 2."""
    from sb3_mat.zoo.training import train

    root = tmp_path_factory.mktemp("any")
    tiny = {"num_envs": 1, "learning_starts": 40, "batch_size": 16, "buffer_size": 2000}
    policy = {"net_arch": [16], "share_actor": True, "n_critics": 2, "waypoint_relative": True}
    run = train("UavMec-M2-random-v0", "mat-any", 6, 0, root, eval_every=2, eval_episodes=1,
                hyperparams={**tiny, "policy_kwargs": policy})  # fmt: skip
    return root, run


def test_a_random_layout_run_flies_held_out_layouts_of_another_n(anywhere, tmp_path):
    from typer.testing import CliRunner

    from sb3_mat.zoo.cli import app

    root, run = anywhere
    assert run.name == "UavMec-M2-random-v0_1" and (run / "best_model.zip").is_file()
    command = ["evaluate", "-f", str(root), "--env", "UavMec-M2-random-v0", "--heldout", "2", "--baseline", "GREEDY"]
    for n in (25, 100):
        result = CliRunner().invoke(app, [*command, "--num-ues", str(n), "--out", str(tmp_path), "--load-best"])
        assert result.exit_code == 0, result.output
        data = json.loads((tmp_path / f"heldout_UavMec-M2-random-v0-N{n}.json").read_text())
        fe = data["results"][f"MAT {root.name}/{run.name}"]["fairness_ue"]
        assert len(fe) == 2 and all(0 < v <= 1 for v in fe)
    bad = CliRunner().invoke(app, [*command[:-4], "--num-ues", "25"])
    assert bad.exit_code == 2 and "--num-ues 25 is invalid without --heldout" in bad.output


def test_run_reports_random_layout_runs_and_draws_one_on_several_layouts(anywhere, tmp_path):
    from sb3_mat.zoo.report import heldout_report

    root, _ = anywhere
    (tmp_path / "report.md").write_text("# report\n")
    heldout_report([], tmp_path, 1, 2, True, False, [2], [("MAT, RL on random layouts", root)])
    report = (tmp_path / "report.md").read_text()
    assert "| MAT, RL on random layouts (UavMec-M2-random-v0_1) |" in report and "| GREEDY |" in report
    assert "heldout/heldout_UavMec-M2-random-v0_across.png" in report
    assert "several layouts: MAT, RL on random layouts (UavMec-M2-random-v0_1)]" in report
    assert (tmp_path / "heldout" / "heldout_UavMec-M2-random-v0_across.png").is_file()
    # with runs that fly any M too, those are drawn (the anym/ checkpoints, not the any/ ones)
    (tmp_path / "report.md").write_text("# report\n")
    heldout_report([], tmp_path, 1, 2, True, False, [2], [("from GREEDY", root)], [("RL, any M", root)])
    report = (tmp_path / "report.md").read_text()
    assert "| from GREEDY (UavMec-M2-random-v0_1) |" in report and "| RL, any M (UavMec-M2-random-v0_1) |" in report
    assert "several layouts: RL, any M (UavMec-M2-random-v0_1)]" in report


def test_path_stats_by_hand():
    import importlib.util
    from pathlib import Path
    from types import SimpleNamespace

    spec = importlib.util.spec_from_file_location("path_stats", Path(__file__).parents[2] / "scripts" / "path_stats.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # one UAV flying east 10 m, back west 10 m, east again, then north 10 m: 3 turns, 2 of them reversals;
    # a second UAV hovering (its moves, 0 m, are left out of the turns)
    east, west, north = [10.0, 0.0], [-10.0, 0.0], [0.0, 10.0]
    points = np.cumsum([[0.0, 0.0], east, west, east, north], axis=0)
    trajectory = np.stack((points, np.zeros_like(points)), axis=1)  # (T + 1, M, 2)
    length, reversals = module.path_stats([SimpleNamespace(trajectory=[trajectory])])
    assert length == pytest.approx(10.0 * 4 / 8)  # four 10 m moves, four of 0 m
    assert reversals == pytest.approx(2 / 3)
    # coverage, R^max = 20 m: UAV 0 flies (10, 0), (0, 0), (10, 0), (10, 10); UAV 1 hovers at (0, 0).
    # UE a at (0, 15) is within 20 m of UAV 1 (15 m) and of UAV 0 (18.0, 15, 18.0 and 11.2 m) in every slot;
    # UE b at (30, 0) is within 20 m of UAV 0 in slots 1 and 3 (20 m; 30 and 22.4 m in slots 2 and 4), never of UAV 1.
    ues = np.array([[0.0, 15.0], [30.0, 0.0]])
    covered, twice, distance = module.coverage_stats([SimpleNamespace(trajectory=[trajectory], ue_positions=ues)], 20.0)
    assert covered == pytest.approx((2 + 1 + 2 + 1) / 4)  # a in every slot, b in slots 1 and 3
    assert twice == pytest.approx(4 / 6)  # a covered twice in all 4 slots, of 6 covered UE-slots
    # the nearest UAV: a at 15, 15, 15 and 11.2 m (UAV 0 in slot 4), b at 20 and 20 m
    assert distance == pytest.approx((15 + 15 + 15 + np.hypot(10, 5) + 20 + 20) / 6)


def test_demo_any_round_trip_on_the_random_layout_scenario(tmp_path):
    # train (GREEDY planned for every demonstration layout) -> evaluate on held-out layouts, at a tiny budget
    from typer.testing import CliRunner

    from sb3_mat.zoo.cli import app
    from sb3_mat.zoo.training import train

    tiny = {"num_envs": 1, "batch_size": 16, "buffer_size": 2000, "policy_kwargs": {"net_arch": [16], "share_actor": True,
            "n_critics": 2, "waypoint_relative": True}}  # fmt: skip
    demos = {"planner": "GREEDY", "clean_episodes": 1, "noisy_episodes": 1, "noise": 0.05, "pretrain_steps": 5,
             "pretrain_learning_rate": 1e-3, "dagger_rounds": 1, "dagger_episodes": 1, "dagger_steps": 5,
             "select_episodes": 1}  # fmt: skip
    run = train("UavMec-M2-random-v0", "demo", 2, 0, tmp_path, eval_every=1, eval_episodes=1,
                hyperparams={**tiny, "demonstrations": demos})  # fmt: skip
    outcome = (run / "UavMec-M2-random-v0" / "demonstrations.yml").read_text()
    assert "dagger_1" in outcome and (run / "best_model.zip").is_file()
    command = ["evaluate", "-f", str(tmp_path), "--env", "UavMec-M2-random-v0", "--heldout", "2", "--baseline", "GREEDY"]
    result = CliRunner().invoke(app, [*command, "--out", str(tmp_path / "out"), "--load-best"])
    assert result.exit_code == 0, result.output
    data = json.loads((tmp_path / "out" / "heldout_UavMec-M2-random-v0.json").read_text())
    assert len(data["results"][f"MAT {tmp_path.name}/{run.name}"]["fairness_ue"]) == 2
