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


def test_rollout_noisy_slot_model_by_hand():
    # Position errors of std 2 m: UAV 0 sits 18 m from UE 0 (1 sigma inside R^max = 20 m), UAV 1 exactly
    # 20 m from UE 1 and 22 m from UE 0; UE 2 is 50 m from both (never served).
    config = MecConfig(num_uavs=2, num_ues=3, num_slots=1, uav_starts=((10.0, 50.0), (50.0, 50.0)))
    ues = np.array([[28.0, 50.0], [70.0, 50.0], [10.0, 0.0]])
    planner = RolloutPlanner(config, ues, position_noise=2.0)
    served, load, energy = planner.slot_outcome(np.array([[[10.0, 50.0], [50.0, 50.0]]]))
    phi = {1.0: 0.8413447460685429, 0.0: 0.5, -1.0: 0.15865525393145707}  # standard normal CDF
    p0 = 1 - (1 - phi[1.0]) * (1 - phi[-1.0])  # UE 0: either UAV may cover it
    np.testing.assert_allclose(served[0], [p0, phi[0.0], 0.0], atol=1e-12)
    # UE 0 offloads to its nearest UAV (0), UE 1 to UAV 1: the loads are the probabilities.
    np.testing.assert_allclose(load[0], [p0, phi[0.0]], atol=1e-12)
    rho = 1.42e-4 * 2.2846 / 1e-12
    offload = [0.1 * 12e3 / (1e7 * np.log2(1 + rho * 0.1 / (2500 + d**2))) for d in (18.0, 20.0)]
    local = 2.28e-3
    expected = sum(p * e + (1 - p) * local for p, e in zip((p0, phi[0.0]), offload, strict=True)) + local
    assert energy[0] == pytest.approx(expected, rel=1e-9)
    # Almost no noise is the exact model.
    exact = RolloutPlanner(config, ues).slot_outcome(np.array([[[10.0, 50.0], [50.0, 50.0]]]))
    sharp = RolloutPlanner(config, ues, position_noise=1e-6).slot_outcome(np.array([[[10.0, 50.0], [50.0, 51.0]]]))
    assert exact[0].tolist() == [[True, True, False]] and sharp[0].tolist() == [[1.0, 0.0, 0.0]]


def test_rollout_objective_weights_by_hand():
    # S_n = (2, 1, 1): f^e = 16 / (3 * 6) = 8/9; C_m = (3, 1): f^u = 16 / (2 * 10) = 4/5; E = 0.5 J.
    config = MecConfig(num_uavs=2, num_ues=3, num_slots=2, uav_starts=((10.0, 50.0), (50.0, 50.0)))
    ues = np.zeros((3, 2))
    served, load, energy = np.array([[2.0, 1.0, 1.0]]), np.array([[3.0, 1.0]]), np.array([0.5])
    for w, k in ((1.0, 1.0), (2.0, 1.0), (2.0, 3.0), (0.0, 0.0)):
        planner = RolloutPlanner(config, ues, fairness_weight=w, energy_weight=k)
        expected = (8 / 9) ** w * (4 / 5) / 0.5**k
        assert planner.objective(served, load, energy)[0] == pytest.approx(expected, rel=1e-12)


def test_rollout_with_position_noise_scores_at_least_greedy(small):
    config, ue, _ = small
    planner = RolloutPlanner(config, ue, rings=2, directions=12, position_noise=1.5)
    greedy = GreedyPlanner(config, ue, rings=2, directions=12, margin=planner.margin)
    greedy_path = run_episodes(greedy, config, episodes=1, seed=0, name="GREEDY").trajectory[0]
    assert plan_value(planner, planner.waypoints()) >= plan_value(planner, greedy_path) - 1e-9
    exact = RolloutPlanner(config, ue, rings=2, directions=12)
    assert not np.array_equal(planner.waypoints(), exact.waypoints())  # a different plan, not the cached one


def test_rollout_rejects_bad_settings():
    config = MecConfig(**SMALL)
    with pytest.raises(ValueError, match=r"position_noise=-1 is invalid: allowed a finite number >= 0 \(m\)"):
        RolloutPlanner(config, layout(config), position_noise=-1)
    with pytest.raises(ValueError, match="fairness_weight=-1"):
        RolloutPlanner(config, layout(config), fairness_weight=-1)
    with pytest.raises(ValueError, match=r"energy_weight=nan is invalid: allowed a finite number >= 0"):
        RolloutPlanner(config, layout(config), energy_weight=float("nan"))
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
    with pytest.raises(
        ValueError,
        match=r"planner_kwargs=\{'position_noise': 1.5\} is invalid for GREEDY: it takes no \['position_noise'\]; "
        r"allowed \['directions', 'fairness', 'lookahead', 'margin', 'rings'\]",
    ):
        learn_from_demonstrations(model, config, {**spec, "planner_kwargs": {"position_noise": 1.5}})
    with pytest.raises(ValueError, match=r"planner_kwargs=1\.5 is invalid: allowed a mapping"):
        learn_from_demonstrations(model, config, {**spec, "planner_kwargs": 1.5})


def test_learn_from_demonstrations_passes_planner_kwargs():
    model = small_model()
    config = MecConfig(**SMALL)
    spec = tiny_recipe(planner="ROLLOUT", planner_kwargs={"position_noise": 1.5, "rings": 1, "directions": 8}, dagger_rounds=0)
    learn_from_demonstrations(model, config, spec, seed=0)
    # The clean episodes' labels are the actions of that planner (its cached plan), not of the default one.
    planner = RolloutPlanner(config, layout(config), position_noise=1.5, rings=1, directions=8)
    first = model.demo_observations[:, 0].numpy()  # the agents' first observations in env copy 0
    start = np.ones(SMALL["num_uavs"], dtype=bool)
    actions, _ = planner.predict(first, episode_start=start)
    np.testing.assert_allclose(model.demo_actions[:, 0].numpy(), actions, atol=1e-6)
    default, _ = RolloutPlanner(config, layout(config)).predict(first, episode_start=start)
    assert np.abs(default - actions).max() > 0.01  # the default planner would have labelled them otherwise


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
    assert "energy / RANDOM 0.740 <= 0.62: no" in paper_level_line(row, 4)  # the paper's ~0.59 for M = 4


def clone_heading(periodic, start, target, steps=400):
    """Fit one actor's bias to ``target`` from an output of ``start`` by the polar cloning loss; the
    heading reached."""
    from sb3_mat.policies.mat_policy import MultiAgentActor

    actor = MultiAgentActor(1, 1, 2, [], th.nn.ReLU, False, (0,) if periodic else ())
    with th.no_grad():
        actor.mlp.weights[0].zero_()
        actor.mlp.biases[0][...] = th.tensor([start if periodic else np.arctanh(start), 0.0])
    optimizer = th.optim.Adam(actor.parameters(), lr=0.01)
    obs, goal = th.zeros(1, 1, 1), th.tensor([[[target, 1.0]]])
    for _ in range(steps):
        optimizer.zero_grad()
        polar_move_error(actor(obs), goal).sum().backward()
        optimizer.step()
    return float(actor(obs)[0, 0, 0].detach())


def test_periodic_heading_turns_past_the_seam():
    # From heading 0.95 (0.05 half-turns short of the seam at +-1, both east) to -0.83:
    # the shorter way is up through +1 (0.22 half-turns), the other way down through 0 (1.78).
    # tanh cannot pass +1, so cloning stalls at the seam, 0.17 half-turns (31 degrees) off;
    # the wrapped output passes it and reaches the target.
    stuck = clone_heading(periodic=False, start=0.95, target=-0.83)
    assert stuck > 0.99  # pressed against the seam
    turned = clone_heading(periodic=True, start=0.95, target=-0.83)
    assert abs(turned - -0.83) < 0.01
    assert abs(clone_heading(periodic=True, start=0.5, target=0.2) - 0.2) < 0.01  # away from the seam as before


def test_periodic_actions_wrap_and_round_trip(tmp_path):
    env = make_vec_env(1, **SMALL)
    model = MAT("MlpPolicy", env, seed=0, policy_kwargs={**TINY, "periodic_actions": [0]})
    actor = model.actor
    with th.no_grad():
        actor.mlp.weights[-1].zero_()
        actor.mlp.biases[-1][...] = th.tensor([1.17, 0.5])  # heading 1.17 half-turns = -0.83; distance tanh(0.5)
    out = actor(th.zeros(2, 3, actor.mlp.in_dim))
    np.testing.assert_allclose(out[..., 0].detach().numpy(), -0.83, atol=1e-6)
    np.testing.assert_allclose(out[..., 1].detach().numpy(), np.tanh(0.5), atol=1e-6)
    obs = env.reset()
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model")
    loaded = MAT.load(tmp_path / "model", env=env)
    assert loaded.policy.periodic_actions == [0]
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], expected)
    with pytest.raises(ValueError, match=r"periodic_actions=\[2\] is invalid: allowed indices of the action in 0..1"):
        MAT("MlpPolicy", env, policy_kwargs={**TINY, "periodic_actions": [2]})


def test_actions_to_moves_is_the_env_motion_and_inverts():
    from sb3_mat.envs import system_model as sm
    from sb3_mat.policies.mat_policy import actions_to_moves, moves_to_actions

    actions = np.random.default_rng(0).uniform(-1, 1, (500, 2)).astype(np.float32)
    alpha, distance = sm.action_to_motion(actions, 20.0)  # the env's own decoding, d^max 20 m
    env_moves = distance[:, None] * np.stack((np.cos(alpha), np.sin(alpha)), axis=-1)
    moves = actions_to_moves(th.as_tensor(actions))
    np.testing.assert_allclose(20.0 * moves.numpy(), env_moves, atol=1e-4)
    np.testing.assert_allclose(actions_to_moves(moves_to_actions(moves)).numpy(), moves.numpy(), atol=1e-5)
    # By hand: north at half reach is heading -0.5 (alpha = pi/2), distance 0; west at full reach is 0, 1;
    # south-east 0.75 of reach is 0.75 (alpha = 7 pi/4), 0.5; east (alpha = 0) is -1, and so is a hover.
    root = np.sqrt(0.5)
    by_hand = th.tensor([[0.0, 0.5], [-1.0, 0.0], [0.75 * root, -0.75 * root], [0.3, 0.0], [0.0, 0.0]])
    expected = [[-0.5, 0.0], [0.0, 1.0], [0.75, 0.5], [-1.0, -0.4], [-1.0, -1.0]]
    np.testing.assert_allclose(moves_to_actions(by_hand).numpy(), expected, atol=1e-5)


def test_waypoint_actor_flies_to_its_point(tmp_path):
    # The actor's point is sigmoid(bias) * L: (30, 50) m. From (10, 50), 20 m away, the UAV lands on it;
    # from (90, 90), 72.1 m away, it flies d^max = 20 m toward it and lands 20 m along that line.
    config = MecConfig(num_uavs=2, num_ues=12, num_slots=5, uav_starts=((10.0, 50.0), (90.0, 90.0)))
    env = make_vec_env(1, config=config)
    model = MAT("MlpPolicy", env, seed=0, demo_loss="move", policy_kwargs={**TINY, "waypoint_reach": 0.2})
    with th.no_grad():
        model.actor.mlp.weights[-1].zero_()
        model.actor.mlp.biases[-1][...] = th.logit(th.tensor([0.3, 0.5]))
    par = uav_mec_v0.parallel_env(config=config)
    obs, _ = par.reset(seed=0)
    actions, _ = model.predict(np.stack([obs[a] for a in par.possible_agents]), deterministic=True)
    par.step(dict(zip(par.possible_agents, actions, strict=True)))
    far = np.array([90.0, 90.0]) + 20.0 * np.array([-60.0, -40.0]) / np.hypot(60.0, 40.0)
    np.testing.assert_allclose(par.trajectory[-1], [[30.0, 50.0], far], atol=1e-3)
    model.save(tmp_path / "model")
    assert MAT.load(tmp_path / "model", env=env).policy.waypoint_reach == 0.2
    with pytest.raises(ValueError, match=r"waypoint_reach=0 is invalid: allowed None or a number in \(0, 2\]"):
        MAT("MlpPolicy", env, policy_kwargs={**TINY, "waypoint_reach": 0})
    with pytest.raises(ValueError, match=r"waypoint_reach=0.2 needs uav_mec_v0's 2-d action .* periodic_actions=\[0\]"):
        MAT("MlpPolicy", env, policy_kwargs={**TINY, "waypoint_reach": 0.2, "periodic_actions": [0]})


def test_move_loss_by_hand():
    # One demonstration: the label flies north at full reach (heading -0.5, distance 1: move (0, 1) d^max).
    # A waypoint actor at (0.5, 0.5) L whose point is 0.1 L east (half of reach 0.2 L) moves (0.5, 0) d^max:
    # the error is 0.5^2 + 1^2 = 1.25 (in d^max^2).
    env = make_vec_env(1, num_uavs=1, num_ues=4, num_slots=3, uav_starts=((50.0, 50.0),))
    model = MAT("MlpPolicy", env, seed=0, demo_loss="move", policy_kwargs={**TINY, "waypoint_reach": 0.2})
    with th.no_grad():
        model.actor.mlp.weights[-1].zero_()
        model.actor.mlp.biases[-1][...] = th.logit(th.tensor([0.6, 0.5]))
    obs = th.zeros(1, 1, model.policy.obs_dim)
    obs[..., :2] = 0.5
    model.demo_observations, model.demo_actions = obs, th.tensor([[[-0.5, 1.0]]])
    assert float(model._demo_loss().detach()[0]) == pytest.approx(1.25, abs=1e-5)


def test_train_rejects_a_waypoint_reach_that_does_not_fit(tmp_path):
    from sb3_mat.training import train

    with pytest.raises(ValueError, match=r"waypoint_reach=0.3 does not fit UavMec-M2-v0: allowed d\^max / L = 0.2"):
        train("UavMec-M2-v0", "waypoint", episodes=1, folder=tmp_path, overrides={"policy_kwargs": {"waypoint_reach": 0.3}})
    assert not any(tmp_path.iterdir())  # nothing written
