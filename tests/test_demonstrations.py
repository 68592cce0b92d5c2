"""ROLLOUT and learning from demonstrations: the planner's guarantees, the BC loss by hand, the demo store."""

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import Logger

from sb3_mat import MAT
from sb3_mat.baselines import GreedyPlanner, RolloutPlanner
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.evaluation import run_episodes
from sb3_mat.mat.mat import polar_move_error
from sb3_mat.training import learn_from_demonstrations

SMALL = {"num_uavs": 2, "num_ues": 12, "num_slots": 5}
TINY = {"net_arch": [32, 32]}


def layout(config):
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=0)
    return env.ue_positions.copy()


@pytest.fixture(scope="module")
def small():
    config = MecConfig(**SMALL)
    ue = layout(config)
    return config, ue, RolloutPlanner(config, ue, rings=2, directions=12)


def plan_value(planner, path):
    """The planner's objective (f^e)^w f^u / E of a path (T + 1, M, 2), from its own slot model."""
    c = planner.config
    served, load, energy = np.zeros((1, c.num_ues)), np.zeros((1, c.num_uavs)), np.zeros(1)
    for points in path[1:]:
        now, count, spent = planner.slot_outcome(points[None])
        served, load, energy = served + now, load + count, energy + spent
    return float(planner.objective(served, load, energy)[0])


def test_rollout_flies_its_plan_and_scores_at_least_greedy(small):
    config, ue, planner = small
    flown = run_episodes(planner, config, episodes=1, seed=0, name="ROLLOUT")
    # The env is deterministic in the positions: the flown path is the plan (float32 observations: 1e-3 m).
    np.testing.assert_allclose(flown.trajectory[0], planner.waypoints(), atol=1e-3)
    assert flown.penalties.sum() == 0
    inner = planner.waypoints()[1:]
    assert (inner >= planner.margin - 1e-9).all() and (inner <= config.side_length - planner.margin + 1e-9).all()
    # The slot model agrees with the env on who was served: f^e at T from the env's info.
    served = np.zeros(config.num_ues)
    for points in planner.waypoints()[1:]:
        served += planner.slot_outcome(points[None])[0][0]
    assert flown.fairness_ue[0, -1] == pytest.approx(served.sum() ** 2 / (config.num_ues * (served**2).sum()))
    # Rollout's cost improvement: GREEDY (same candidates, same margin) is its base policy.
    greedy = GreedyPlanner(config, ue, rings=2, directions=12, margin=planner.margin)
    greedy_path = run_episodes(greedy, config, episodes=1, seed=0, name="GREEDY").trajectory[0]
    assert plan_value(planner, planner.waypoints()) >= plan_value(planner, greedy_path) - 1e-9


def test_rollout_slot_model_by_hand():
    # One UAV right above UE 0, UE 1 38 m away (out of range): UE 0 offloads, UE 1 computes locally.
    config = MecConfig(num_uavs=1, num_ues=2, num_slots=1, uav_starts=((50.0, 50.0),))
    planner = RolloutPlanner(config, np.array([[50.0, 50.0], [50.0, 88.0]]))
    served, load, energy = planner.slot_outcome(np.array([[[50.0, 50.0]]]))
    assert served.tolist() == [[True, False]] and load.tolist() == [[1]]
    # Mean task 12 kbit and 12e3 * 1900 cycles: local k f^2 F = 1e-28 * 1e18 * 2.28e7 = 2.28e-3 J;
    # offloading at 0 m: 0.1 W * 12e3 bit / (1e7 log2(1 + 3.2441e8 * 0.1 / 2500)) = 8.781e-6 J.
    rate = 1e7 * np.log2(1 + 1.42e-4 * 2.2846 / 1e-12 * 0.1 / 2500)
    assert energy[0] == pytest.approx(2.28e-3 + 0.1 * 12e3 / rate, rel=1e-9)
    assert 0.1 * 12e3 / rate == pytest.approx(8.781e-6, rel=1e-3)


def test_rollout_rejects_bad_settings():
    config = MecConfig(**SMALL)
    with pytest.raises(ValueError, match="fairness_weight=-1"):
        RolloutPlanner(config, layout(config), fairness_weight=-1)
    with pytest.raises(ValueError, match="margin=60"):
        RolloutPlanner(config, layout(config), margin=60)


def test_polar_move_error_by_hand():
    actions = th.tensor([[-1.0, 1.0], [0.0, 1.0], [0.5, -1.0], [0.9, -1.0], [-0.9, 0.0], [0.95, 1.0]])
    targets = th.tensor([[1.0, 1.0], [-1.0, 1.0], [0.5, 1.0], [0.3, -1.0], [-0.8, 0.0], [-0.95, 1.0]])
    error = polar_move_error(actions, targets)
    # east = east; west against east: half a turn at full distance; same heading, distance -1 vs 1;
    # a hover target ignores the heading; 0.1 half-turn at half distance: (0.5 * 0.1)^2; and across
    # the seam: 0.95 and -0.95 are 0.1 half-turns apart, not 1.9.
    np.testing.assert_allclose(error.numpy(), [0.0, 1.0, 4.0, 0.0, 0.0025, 0.01], atol=1e-6)


class Constant:
    """A demonstrator that always asks for the same action."""

    def __init__(self, action):
        self.action = np.asarray(action, dtype=np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.tile(self.action, (len(observation), 1)), state


def small_model(**kwargs):
    env = make_vec_env(2, seed=0, **SMALL)
    model = MAT("MlpPolicy", env, seed=0, learning_starts=0, batch_size=16, policy_kwargs=TINY, **kwargs)
    model.set_logger(Logger(None, []))
    return model


def test_add_demonstrations_stores_flown_transitions_and_clean_labels():
    model = small_model()
    steps = model.add_demonstrations(Constant([0.2, -0.4]), episodes=3, noise=0.3, seed=0)
    assert steps == 2 * 3 * SMALL["num_slots"]  # 2 copies x 3 episodes x T joint steps
    assert model.demo_observations.shape == (2, steps, model.observation_space.shape[0])
    assert th.all(model.demo_actions == th.tensor([0.2, -0.4]))
    assert model.replay_buffer.num_slots == steps
    flown = model.replay_buffer.actions[: steps // 2].reshape(-1, 2)
    assert not np.allclose(flown, [0.2, -0.4]) and (flown - [0.2, -0.4]).std() == pytest.approx(0.3, rel=0.3)
    assert model.replay_buffer.dones[: steps // 2].sum() == 2 * 3  # the last slot of each episode is terminal
    # With an executor the executor flies and the demonstrator only labels.
    model.add_demonstrations(Constant([0.2, -0.4]), episodes=1, seed=1, executor=Constant([-0.5, 0.5]))
    assert np.allclose(model.replay_buffer.actions[steps // 2 : steps // 2 + 5].reshape(-1, 2), [-0.5, 0.5])
    assert th.all(model.demo_actions[:, steps:] == th.tensor([0.2, -0.4]))


def test_pretrain_clones_a_constant_demonstrator():
    model = small_model(actor_learning_rate=1e-3)
    model.add_demonstrations(Constant([0.3, 0.6]), episodes=4, noise=0.1, seed=0)
    before = model.actor(model.demo_observations).detach()
    losses = model.pretrain(400)
    after = model.actor(model.demo_observations).detach()
    assert len(losses) == 400 and losses[-1] < 0.05 * losses[0]
    assert th.abs(after - th.tensor([0.3, 0.6])).max() < 0.05 < th.abs(before - th.tensor([0.3, 0.6])).max()


def test_demo_coef_keeps_the_actor_near_the_demonstrations():
    model = small_model(demo_coef=1.0)
    model.add_demonstrations(Constant([0.3, 0.6]), episodes=4, seed=0)
    model.pretrain(300)
    model.learn(200)
    assert "train/demo_loss" in model.logger.name_to_value
    assert model._demo_loss().shape == (SMALL["num_uavs"],)


def test_demonstration_errors():
    model = small_model()
    with pytest.raises(ValueError, match="pretrain needs demonstrations"):
        model.pretrain(10)
    with pytest.raises(ValueError, match="episodes=0"):
        model.add_demonstrations(Constant([0, 0]), episodes=0)
    with pytest.raises(ValueError, match="noise=-1"):
        model.add_demonstrations(Constant([0, 0]), episodes=1, noise=-1)
    with pytest.raises(ValueError, match="demo_coef=-1"):
        small_model(demo_coef=-1)
    with pytest.raises(ValueError, match="demo_loss='huber'"):
        small_model(demo_loss="huber")


def test_save_without_optimizers_is_smaller_and_predicts_the_same(tmp_path):
    model = small_model()
    model.learn(50)  # Adam keeps two moments per weight once it has stepped
    model.save(tmp_path / "full.zip")
    model.save(tmp_path / "slim.zip", optimizers=False)
    assert (tmp_path / "slim.zip").stat().st_size < 0.75 * (tmp_path / "full.zip").stat().st_size
    loaded = MAT.load(tmp_path / "slim.zip", env=model.env)
    obs = model.env.reset()
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    loaded.set_logger(Logger(None, []))
    loaded.learn(50)  # trains on with fresh optimizer states
    loaded.save(tmp_path / "again.zip")  # and saves whole again
    assert (tmp_path / "again.zip").stat().st_size > (tmp_path / "slim.zip").stat().st_size


def tiny_recipe(**changes):
    """A ``demonstrations`` spec of a few updates, GREEDY demonstrating."""
    spec = {
        "planner": "GREEDY", "clean_episodes": 1, "noisy_episodes": 1, "noise": 0.05, "pretrain_steps": 20,
        "pretrain_learning_rate": 1e-3, "dagger_rounds": 2, "dagger_episodes": 1, "dagger_steps": 10, "select_episodes": 0,
    }  # fmt: skip
    return {**spec, **changes}


def test_learn_from_demonstrations_runs_its_stages():
    model = small_model()
    config = MecConfig(**SMALL)
    spec = tiny_recipe()
    stages = []
    outcome = learn_from_demonstrations(model, config, spec, seed=0, callback=lambda stage, m: stages.append(stage))
    assert stages == ["pretrain", "dagger_1", "dagger_2"]
    assert outcome["demonstration_episodes"] == 2 * 4
    assert sorted(outcome["demo_losses"]) == ["dagger_1", "dagger_2", "pretrain"]
    assert outcome["kept"] == "dagger_2" and outcome["validation"] == {}  # no selection: the last stage
    assert model.demo_observations.shape[1] == 2 * 4 * SMALL["num_slots"]
    with pytest.raises(ValueError, match="missing keys"):
        learn_from_demonstrations(model, config, {"planner": "GREEDY"})
    with pytest.raises(ValueError, match="select_episodes=-1 is invalid"):
        learn_from_demonstrations(model, config, {**spec, "select_episodes": -1})


def test_learn_from_demonstrations_keeps_the_best_validated_stage():
    model = small_model()
    config = MecConfig(**SMALL)
    spec = tiny_recipe(noise=0.3, pretrain_steps=5, pretrain_learning_rate=5e-2, dagger_rounds=3, select_episodes=2)
    returns = {}

    def validate(stage, m):  # what the stage scored, measured independently of the function's bookkeeping
        returns[stage] = run_episodes(m, config, 2, seed=10_000).reward.sum(axis=1).mean()

    outcome = learn_from_demonstrations(model, config, spec, seed=0, callback=validate)
    assert {k: v["return"] for k, v in outcome["validation"].items()} == pytest.approx(returns)
    best = max(returns, key=returns.get)
    assert outcome["kept"] == best and best != "dagger_3"  # an earlier stage: its weights were restored
    assert run_episodes(model, config, 2, seed=10_000).reward.sum(axis=1).mean() == pytest.approx(returns[best])


def test_paper_level_line():
    from sb3_mat.reporting import paper_level_line

    row = {"policy": "MAT", "fairness_ue": 0.86, "fairness_load": 0.99, "energy_ratio_to_random": 0.74}
    assert paper_level_line(row, 3) == (
        "MAT at the paper's level? f^e 0.860 >= 0.85: yes; f^u 0.990 >= 0.98: yes; energy / RANDOM 0.740 <= 0.70: no."
    )
    assert "f^e 0.860 >= 0.90: no" in paper_level_line(row, 4)
