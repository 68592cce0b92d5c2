"""An observation that does not depend on M or on the order of the UAVs (``obs_others="probes"``), a shared actor
without an agent id (``actor_agent_id=False``), and one such actor flying another number of UAVs."""

import json

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.envs import system_model as sm

VIEW = {
    "obs_coverage": True, "obs_time": True, "obs_served": False, "obs_others": "probes", "action_encoding": "cartesian",
}  # fmt: skip
SMALL = {"net_arch": [32], "share_actor": True, "actor_agent_id": False}


def test_crowding_by_hand():
    # UAV 0 at (50, 50), UAV 1 at (70, 50); R^max 20: no overlap beyond 40 m. One ring at d^max = 20 m, 4 headings:
    # probes (50, 50), (70, 50), (50, 70), (30, 50), (50, 30), at 20, 0, 28.28, 40, 28.28 m from UAV 1.
    positions = np.array([[50.0, 50.0], [70.0, 50.0]])
    got = sm.crowding(sm.coverage_points(positions, 20.0, (1.0,), 4), positions, coverage_radius=20.0)
    d = np.sqrt(800.0)
    np.testing.assert_allclose(got[0], [0.5, 1.0, 1 - d / 40, 0.0, 1 - d / 40], atol=1e-12)
    # UAV 1's probes (70, 50), (90, 50), (70, 70), (50, 50), (70, 30) lie 20, 40, 28.28, 0, 28.28 m from UAV 0
    np.testing.assert_allclose(got[1], [0.5, 0.0, 1 - d / 40, 1.0, 1 - d / 40], atol=1e-12)
    alone = sm.crowding(sm.coverage_points(positions[:1], 20.0, (1.0,), 4), positions[:1], 20.0)
    np.testing.assert_array_equal(alone, np.zeros((1, 5)))  # a UAV does not crowd itself


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_probe_view_is_the_list_view_without_its_per_uav_blocks_plus_crowding_and_the_load_weight(backend):
    m = 3
    listed = uav_mec_v0.parallel_env(backend=backend, num_uavs=m, **{**VIEW, "obs_others": "list", "obs_served": True})
    probed = uav_mec_v0.parallel_env(backend=backend, num_uavs=m, **VIEW)
    c = probed.config
    n, p = c.num_ues, 1 + len(c.coverage_rings) * c.coverage_directions
    # the list view: position (2), distances (M-1), S_n/T (N), loads (M), t/T (1), probe sums (2P), offsets (2(M-1))
    start = 2 + (m - 1) + n + m + 1
    drop = np.r_[2 : m + 1 + n + m, start + 2 * p : start + 2 * p + 2 * (m - 1)]
    o_list, _ = listed.reset(seed=3)
    o_probe, _ = probed.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(5):
        points = sm.coverage_points(probed.positions, c.max_flight, c.coverage_rings, c.coverage_directions)
        crowd = sm.crowding(points, probed.positions, c.coverage_radius)
        weight = 1.0 - probed.load * probed.load.sum() / (probed.load**2).sum() if probed.load.any() else np.ones(m)
        for k, a in enumerate(probed.agents):
            np.testing.assert_array_equal(o_probe[a][: -(p + 1)], np.delete(o_list[a], drop))
            np.testing.assert_allclose(o_probe[a][-(p + 1) : -1], crowd[k], rtol=1e-6)
            assert o_probe[a][-1] == pytest.approx(weight[k], rel=1e-6)
            assert probed.observation_space(a).contains(o_probe[a])
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in probed.agents}
        o_list, *_ = listed.step(actions)
        o_probe, *_ = probed.step(actions)
    assert probed.state().shape == (m * probed.observation_space("uav_0").shape[0],)


def test_the_observation_size_does_not_depend_on_m():
    sizes = {m: uav_mec_v0.parallel_env(num_uavs=m, **VIEW).observation_space("uav_0").shape for m in (2, 3, 4, 6)}
    assert len(set(sizes.values())) == 1, sizes
    view = {**VIEW, "obs_others": "list"}
    listed = {m: uav_mec_v0.parallel_env(num_uavs=m, **view).observation_space("uav_0").shape for m in (3, 4)}
    assert listed[3] != listed[4]


def test_swapping_two_other_uavs_changes_nothing_a_uav_sees_or_does():
    env = make_vec_env(1, seed=0, num_uavs=3, **VIEW)
    model = MAT("MlpPolicy", env, seed=0, learning_starts=10, buffer_size=100, policy_kwargs=SMALL)
    starts = [(10.0, 10.0), (60.0, 30.0), (30.0, 80.0)]
    envs = {}
    for name, order in (("order", starts), ("swapped", [starts[0], starts[2], starts[1]])):
        envs[name] = uav_mec_v0.parallel_env(num_uavs=3, uav_starts=order, **VIEW)
        envs[name].reset(seed=1)
    swap = [0, 2, 1]  # agent k of "swapped" is agent swap[k] of "order"
    obs = {name: np.stack([e._visible()[k] for k in range(3)]) for name, e in envs.items()}
    for _ in range(6):
        np.testing.assert_allclose(obs["swapped"], obs["order"][swap], rtol=1e-5, atol=1e-6)
        acts = {name: model.predict(o, deterministic=True)[0] for name, o in obs.items()}
        np.testing.assert_allclose(acts["swapped"], acts["order"][swap], atol=1e-5)
        for name, e in envs.items():
            out = e.step({f"uav_{k}": acts[name][k] for k in range(3)})[0]
            obs[name] = np.stack([out[f"uav_{k}"] for k in range(3)])


def test_a_shared_actor_without_agent_id_flies_another_number_of_uavs():
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, num_uavs=3, **VIEW), seed=0, learning_starts=10, policy_kwargs=SMALL)
    assert model.policy.actor.mlp.weights[0].shape[1] == model.observation_space.shape[0]  # no agent id in its input
    four = model.with_agents(make_vec_env(1, seed=1, num_uavs=4, **VIEW))
    assert four.num_agents == 4 and four.policy.actor.num_agents == 4
    rows = np.random.default_rng(0).uniform(0, 1, (4, model.observation_space.shape[0])).astype(np.float32)
    rows[:, :2] = [[0.2, 0.3], [0.5, 0.5], [0.8, 0.1], [0.4, 0.9]]
    three_actions = model.predict(rows[:3], deterministic=True)[0]
    four_actions = four.predict(rows, deterministic=True)[0]
    np.testing.assert_allclose(four_actions[:3], three_actions, atol=1e-6)  # the same actor, row by row


def test_with_agents_refuses_what_cannot_fly_another_m():
    with_id = MAT("MlpPolicy", make_vec_env(1, seed=0, num_uavs=3, **VIEW), learning_starts=10,
                  policy_kwargs={**SMALL, "actor_agent_id": True})  # fmt: skip
    with pytest.raises(ValueError, match="actor_agent_id=True is invalid: allowed share_actor=True, actor_agent_id=False"):
        with_id.with_agents(make_vec_env(1, seed=0, num_uavs=4, **VIEW))
    listed = {**VIEW, "obs_others": "list"}
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, num_uavs=3, **listed), learning_starts=10, policy_kwargs=SMALL)
    message = r"observation_space of shape \(82,\) is invalid for this model: allowed shape \(78,\)"
    with pytest.raises(ValueError, match=message):
        model.with_agents(make_vec_env(1, seed=0, num_uavs=4, **listed))


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match=r"MecConfig.obs_others='grid' is invalid: allowed one of \('list', 'probes'\)"):
        MecConfig(obs_others="grid")
    with pytest.raises(ValueError, match=r"MecConfig.obs_others='probes' is invalid: allowed 'list' when obs_coverage=False"):
        MecConfig(obs_others="probes")
    with pytest.raises(ValueError, match="actor_agent_id='no' is invalid: allowed True or False"):
        MAT("MlpPolicy", make_vec_env(1, seed=0, num_uavs=2), policy_kwargs={"actor_agent_id": "no"})


def test_a_run_on_three_uavs_flies_four_on_held_out_layouts(tmp_path):
    from sb3_mat.uav.heldout import evaluate_heldout
    from sb3_mat.zoo.training import train

    run = train("UavMec-M3-random-v0", "mat-any", episodes=8, folder=tmp_path, eval_every=1, eval_episodes=1,
                threads=1, checkpoint_every=0, hyperparams={"learning_starts": 20})  # fmt: skip
    summary = evaluate_heldout([run], tmp_path / "held", layouts=1, baselines=("GREEDY",), num_uavs=4, figures=1)
    assert summary["env"] == "UavMec-M4-random-v0"
    from sb3_mat.uav.episodes import HELDOUT_LAYOUT_SEEDS

    data = json.loads((tmp_path / "held" / "heldout_UavMec-M4-random-v0.json").read_text())
    flown = data["results"][f"MAT {tmp_path.name}/{run.name}, trained with M = 3"]
    from sb3_mat import MAT
    from sb3_mat.envs import make_vec_env
    from sb3_mat.zoo.runs import load_env_config
    from tests.own_flight import own_fairness

    flying = load_env_config(run, "UavMec-M3-random-v0").as_evaluated().replace(num_uavs=4, uav_starts=None)
    model = MAT.load(run / "best_model.zip").with_agents(make_vec_env(1, seed=0, config=flying))
    assert len(flown["fairness_ue"]) == 1  # the same flight by the tests' own loop and Jain's formula:
    assert flown["fairness_ue"][0] == pytest.approx(own_fairness(model, flying, HELDOUT_LAYOUT_SEEDS[0]), abs=1e-12)
    # GREEDY flies the 4-UAV scenario: the same figure as planning it from scratch
    from sb3_mat.uav.baselines import GreedyPlanner
    from sb3_mat.uav.episodes import HELDOUT_LAYOUT_SEEDS, layout_for_seed, run_episodes

    config = MecConfig(num_uavs=4, ue_layout="random")
    layout = layout_for_seed(config, HELDOUT_LAYOUT_SEEDS[0])
    own = run_episodes(GreedyPlanner(config, layout, seed=0), config, 1, seed=HELDOUT_LAYOUT_SEEDS[0])
    greedy = data["results"]["GREEDY"]
    assert greedy["fairness_ue"][0] == pytest.approx(own.fairness_ue[0, -1])
    # who is served, from GREEDY's own S_n: its mean and least, and f^e at T is Jain's index 1 / (1 + cv^2)
    assert greedy["served_per_ue"][0] == pytest.approx(own.served[0].mean())
    assert greedy["least_served"][0] == own.served[0].min()
    assert greedy["fairness_ue"][0] == pytest.approx(1 / (1 + greedy["served_cv"][0] ** 2))
    assert "Who is served" in summary["table"]
    # a run whose view lists the UAVs cannot: a clear error
    from sb3_mat.uav.experiments import CheckpointMismatch

    listed = train("UavMec-M3-random-v0", "mat", episodes=4, folder=tmp_path / "l",
                   eval_every=0, threads=1, checkpoint_every=0, hyperparams={"learning_starts": 20})  # fmt: skip
    with pytest.raises(CheckpointMismatch, match="cannot fly M=4 UAVs"):
        evaluate_heldout([listed], tmp_path / "held2", layouts=1, baselines=("GREEDY",), num_uavs=4, load_best=False)


def test_num_uavs_needs_heldout_on_the_command_line(tmp_path):
    from typer.testing import CliRunner

    from sb3_mat.zoo.cli import app

    result = CliRunner().invoke(app, ["evaluate", "-f", str(tmp_path), "--num-uavs", "4"])
    assert result.exit_code == 2
    assert "--num-uavs 4 is invalid without --heldout: allowed only with --heldout N" in result.output


def test_run_flies_any_m_runs_on_the_scenarios_they_were_not_trained_for(tmp_path):
    from sb3_mat.zoo.report import heldout_report
    from sb3_mat.zoo.training import train

    root = tmp_path / "anym"
    train("UavMec-M2-random-v0", "mat-any", episodes=8, folder=root, eval_every=1, eval_episodes=1, threads=1,
          checkpoint_every=0, hyperparams={"learning_starts": 20})  # fmt: skip
    (tmp_path / "report.md").write_text("# report\n")
    heldout_report([], tmp_path, 1, 1, True, False, [2, 3], any_m=[("MAT, any M", root)])
    report = (tmp_path / "report.md").read_text()
    assert "## Layouts never seen: UavMec-M2-random-v0" in report and "| MAT, any M (UavMec-M2-random-v0_1) |" in report
    # the M = 3 section: the same run, flying 3 UAVs
    assert "## Layouts never seen: UavMec-M3-random-v0" in report
    assert "| MAT, any M (UavMec-M2-random-v0_1), trained with M = 2 |" in report


def test_served_summary_by_hand():
    from sb3_mat.uav.heldout import served_summary

    out = served_summary(np.array([[0, 2, 4, 6], [3, 3, 3, 3], [0, 0, 0, 0]]))
    # layout 0: mean 3, least 0, one of four never served, population std sqrt(5): cv sqrt(5) / 3
    assert out["served_per_ue"].tolist() == [3, 3, 0] and out["least_served"].tolist() == [0, 3, 0]
    assert out["never_served"].tolist() == [0.25, 0, 1]
    assert out["served_cv"] == pytest.approx([np.sqrt(5) / 3, 0, 0])  # nobody served: no spread, not a division by 0
