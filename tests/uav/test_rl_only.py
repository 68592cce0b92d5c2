"""RL alone: the ``rl`` preset trains and evaluates end to end; RL-only and demonstration runs are reported side by
side; policy-only checkpoints load and predict as saved."""

import json

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.uav.experiments import CheckpointMismatch, evaluate_groups, physics
from sb3_mat.zoo.runs import load_env_config, read_yaml, save_env_config
from sb3_mat.zoo.training import train

TINY = {"num_envs": 1, "learning_starts": 40, "batch_size": 16, "buffer_size": 2000}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One tiny run of the mat preset and one of paper (the paper's view), both M = 2."""
    root = tmp_path_factory.mktemp("runs")
    rl = train(
        "UavMec-M2-v0", "mat", 6, 0, root / "rl", eval_every=2, eval_episodes=1,
        hyperparams={**TINY, "policy_kwargs": {"net_arch": [16], "share_actor": True, "n_critics": 2,
                                              "waypoint_reach": 0.2, "action_encoding": "cartesian"}},
    )  # fmt: skip
    fast = train(
        "UavMec-M2-v0", "paper", 6, 0, root / "demo", eval_every=0, hyperparams={**TINY, "policy_kwargs": {"net_arch": [16]}}
    )
    return root, rl, fast


def test_rl_run_records_its_scenario_view(runs):
    _, rl, fast = runs
    config = load_env_config(rl, "UavMec-M2-v0")
    assert config.obs_coverage and config.action_encoding == "cartesian"
    assert read_yaml(rl / "UavMec-M2-v0" / "config.yml")["env_kwargs"] == {
        "obs_coverage": True,
        "obs_time": True,
        "action_encoding": "cartesian",
        "reward_horizon": "episode",
        "fairness_exponent": 4.0,
        "saving_exponent": 3.0,
    }
    assert config.obs_nearest_ues == 25  # derived: round(50 pi 40^2 / 100^2)
    assert config.fairness_exponent == 4.0 and read_yaml(rl / "UavMec-M2-v0" / "config.yml")["reward_centering"] == 1e-3
    assert "demonstrations" not in read_yaml(rl / "UavMec-M2-v0" / "config.yml")
    plain = load_env_config(fast, "UavMec-M2-v0")
    assert physics(config) == physics(plain) and config != plain
    assert (rl / "best_model.zip").is_file()


def test_groups_are_evaluated_side_by_side(runs, tmp_path):
    root, _, _ = runs
    groups = [("MAT, RL only", root / "rl", [1]), ("MAT, from demonstrations", root / "demo", [1])]
    summary = evaluate_groups(groups, "UavMec-M2-v0", tmp_path, 2, 0, baselines=("GREEDY", "RANDOM"))
    names = [row["policy"] for row in summary["results"]]
    # one run per group: one row each, under its run's name
    assert names == ["MAT, RL only (UavMec-M2-v0_1)", "MAT, from demonstrations (UavMec-M2-v0_1)", "GREEDY", "RANDOM"]
    saved = json.loads((tmp_path / "results_UavMec-M2-v0.json").read_text())
    assert saved["groups"] == ["MAT, RL only", "MAT, from demonstrations"]
    assert saved["config"]["action_encoding"] == "polar" and not saved["config"]["obs_coverage"]  # the baselines' view
    assert set(saved["hyperparams"]) == {"MAT, RL only", "MAT, from demonstrations"}
    for figure in ("metrics", "trajectories", "training"):
        assert (tmp_path / f"{figure}_UavMec-M2-v0.png").stat().st_size > 10_000


def test_groups_of_another_scenario_are_refused(runs, tmp_path):
    root, _, _ = runs
    other = train(
        "UavMec-M2-v0", "fast", 2, 0, root / "other", eval_every=0, hyperparams={**TINY, "policy_kwargs": {"net_arch": [8]}}
    )
    save_env_config(other, "UavMec-M2-v0", load_env_config(other, "UavMec-M2-v0").replace(coverage_radius=25.0))
    groups = [("A", root / "rl", [1]), ("B", root / "other", [1])]
    with pytest.raises(CheckpointMismatch, match="another scenario"):
        evaluate_groups(groups, "UavMec-M2-v0", tmp_path, 1, 0, baselines=("RANDOM",))


def test_policy_only_checkpoint_predicts_as_saved(runs, tmp_path):
    _, rl, _ = runs
    config = load_env_config(rl, "UavMec-M2-v0")
    env = make_vec_env(1, seed=0, config=config)
    model = MAT.load(rl / "UavMec-M2-v0.zip", env=env)
    assert model.critics_loaded
    model.save(tmp_path / "full.zip")
    model.save(tmp_path / "policy.zip", policy_only=True)
    assert (tmp_path / "policy.zip").stat().st_size < 0.5 * (tmp_path / "full.zip").stat().st_size
    slim = MAT.load(tmp_path / "policy.zip", env=env)
    obs = env.reset()
    np.testing.assert_array_equal(slim.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    assert not slim.critics_loaded
    for a, b in zip(slim.actor.parameters(), slim.actor_target.parameters(), strict=True):
        assert np.array_equal(a.detach().numpy(), b.detach().numpy())  # the target starts as the actor
    slim.learn(40)  # trains on, with fresh critics
    slim.save(tmp_path / "again.zip")
    assert MAT.load(tmp_path / "again.zip", env=env).critics_loaded  # a later full save holds its critics


def test_runs_say_whether_they_finished_and_the_lookup_skips_the_rest(runs, tmp_path, monkeypatch):
    from sb3_mat.zoo.runs import get_model_path, run_status

    root, rl, _ = runs
    assert read_yaml(rl / "UavMec-M2-v0" / "status.yml") == {"status": "finished", "timesteps": 6 * 20 * 2, "n_timesteps": 240}

    def interrupt(self, *args, **kwargs):  # a SIGINT during learn()
        self.num_timesteps = 40
        raise KeyboardInterrupt

    monkeypatch.setattr(MAT, "learn", interrupt)
    cut = train(
        "UavMec-M2-v0", "fast", 6, 0, root / "demo", eval_every=0, hyperparams={**TINY, "policy_kwargs": {"net_arch": [8]}}
    )
    assert read_yaml(cut / "UavMec-M2-v0" / "status.yml") == {"status": "interrupted", "timesteps": 40, "n_timesteps": 240}
    assert (cut / "UavMec-M2-v0.zip").is_file() and run_status(cut) == "interrupted"
    run, _ = get_model_path(root / "demo", "UavMec-M2-v0")
    assert run.name == "UavMec-M2-v0_1"  # the latest finished run, not the interrupted _2
    assert get_model_path(root / "demo", "UavMec-M2-v0", exp_id=2)[0] == cut  # --exp-id still reaches it
    only = tmp_path / "only" / "mat" / "UavMec-M2-v0_1"
    (only / "UavMec-M2-v0").mkdir(parents=True)
    (only / "UavMec-M2-v0" / "status.yml").write_text(cut.joinpath("UavMec-M2-v0", "status.yml").read_text())
    with pytest.raises(FileNotFoundError, match=r"no finished run .*UavMec-M2-v0_1 \(interrupted\).*--exp-id"):
        get_model_path(tmp_path / "only", "UavMec-M2-v0")


def test_the_finite_guard_names_the_first_non_finite_quantity(tmp_path):
    """A reward overflow stops at the first step, by name. (MecConfig's bounds now keep the UAV env finite, so
    the overflow comes from an env whose reward blows up: the adapter guards any PettingZoo env.)"""
    from sb3_mat.common.vec_env import vec_env_from_parallel
    from tests.reach_env import ReachEnv

    class Overflowing(ReachEnv):
        def step(self, actions):
            obs, rewards, terminations, truncations, infos = super().step(actions)
            return obs, {a: (np.inf if a == "a_1" else r) for a, r in rewards.items()}, terminations, truncations, infos

    env = vec_env_from_parallel(Overflowing(), 2, seed=0)
    env.reset()
    with pytest.raises(FloatingPointError, match=r"non-finite reward = inf from agent 1 of env copy 0"):
        env.step(np.zeros((4, 2), np.float32))


def test_a_non_finite_critic_loss_stops_training_before_the_weights_change():
    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=5)
    model = MAT("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, learning_starts=10, batch_size=8, seed=0)
    model.learn(60)
    model.replay_buffer.rewards[:] = np.nan
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    with pytest.raises(FloatingPointError, match=r"non-finite critic loss of agent 0 at update \d+"):
        model.train(1, 8)
    after = model.policy.state_dict()
    assert all(np.array_equal(before[k].numpy(), after[k].numpy()) for k in before)


def test_a_failed_run_keeps_its_last_good_files(tmp_path, monkeypatch):
    def overflow(self, *args, **kwargs):
        raise FloatingPointError("non-finite critic loss of agent 0 at update 7")

    monkeypatch.setattr(MAT, "learn", overflow)
    with pytest.raises(FloatingPointError):
        train("UavMec-M2-v0", "fast", 2, 0, tmp_path, eval_every=0, hyperparams={**TINY, "policy_kwargs": {"net_arch": [8]}})
    run = tmp_path / "mat" / "UavMec-M2-v0_1"
    assert read_yaml(run / "UavMec-M2-v0" / "status.yml")["status"] == "failed"
    assert not (run / "UavMec-M2-v0.zip").exists()  # nothing saved from the non-finite model


def test_runs_without_a_model_join_the_report_as_training_curves(runs, tmp_path):
    """A run shipped with its monitor file and no model (the paper preset's): its curve and its last training
    episodes are reported, from a monitor file written here by hand."""
    import shutil

    from sb3_mat.uav.experiments import training_record, write_report

    root, _, fast = runs
    record_run = tmp_path / "paper" / "mat" / "UavMec-M2-v0_1"
    shutil.copytree(fast / "UavMec-M2-v0", record_run / "UavMec-M2-v0")  # its env config, no model
    rows = [  # 3 episodes, one row per agent (M = 2)
        (100.0, 0.40, 0.90), (102.0, 0.40, 0.90),
        (200.0, 0.60, 0.95), (204.0, 0.60, 0.95),
        (300.0, 0.80, 1.00), (306.0, 0.80, 1.00),
    ]  # fmt: skip
    lines = ['#{"t_start": 0, "env_id": "None"}', "r,l,t,fairness_ue,fairness_load"]
    lines += [f"{r},20,1.0,{fe},{fu}" for r, fe, fu in rows]
    (record_run / "0.monitor.csv").write_text("\n".join(lines) + "\n")
    record = training_record(record_run, last=2)
    assert record["episodes"] == 3 and record["last"] == 2
    assert record["fairness_ue"] == pytest.approx((0.60 + 0.80) / 2)
    assert record["fairness_load"] == pytest.approx((0.95 + 1.00) / 2)
    assert record["return"] == pytest.approx((202.0 + 303.0) / 2)  # per agent: each episode's two rows averaged

    groups = [("MAT, RL only", root / "rl", [1])]
    summary = evaluate_groups(
        groups, "UavMec-M2-v0", tmp_path / "out", 1, 0, baselines=("RANDOM",),
        curves_only=[("MAT, paper preset", tmp_path / "paper", [1])],
    )  # fmt: skip
    assert [row["policy"] for row in summary["results"]] == ["MAT, RL only (UavMec-M2-v0_1)", "RANDOM"]  # not flown
    (only,) = summary["training_only"]
    assert only["label"] == "MAT, paper preset" and only["episodes"] == 3
    assert only["fairness_ue"] == pytest.approx(0.60)  # its 3 episodes (fewer than 100)
    report = write_report([summary], tmp_path / "out", "test").read_text()
    assert "MAT, paper preset (UavMec-M2-v0_1): its training curve is in the figure below" in report
    assert "f^e at T 0.600, f^u 0.950, return per agent 202" in report
    first_table = report.index("\n|")
    for metric in ("**f^e at T**, UE fairness: Jain's index", "**f^u at T**, UAV-load fairness", "**energy / RANDOM**"):
        assert report.index(metric) < first_table  # each metric is defined before any table uses it
    assert "```" not in report and len(report.splitlines()) <= 250  # configs go to the appendix, not inline
    appendix = (tmp_path / "out" / "report_configs.md").read_text()
    assert "[report_configs.md](report_configs.md)" in report and "## UavMec-M2-v0: MAT, RL only" in appendix


def test_a_short_run_still_trains(tmp_path):
    """mat waits 2000 timesteps before learning; a 4-episode run (4 x 20 x 2 = 160 timesteps) waits a tenth of
    itself instead, and takes gradient steps."""
    from sb3_mat.zoo.runs import read_yaml

    said = []
    run = train("UavMec-M2-v0", "mat", 4, 0, tmp_path, eval_every=0, checkpoint_every=0, announce=said.append,
                hyperparams={"num_envs": 1, "policy_kwargs": {"net_arch": [8]}})  # fmt: skip
    assert read_yaml(run / "UavMec-M2-v0" / "config.yml")["learning_starts"] == 16
    assert "learning_starts 2000 -> 16: a tenth of this run's 160 timesteps" in said
    model = MAT.load(run / "UavMec-M2-v0.zip")
    assert model._n_updates > 0
