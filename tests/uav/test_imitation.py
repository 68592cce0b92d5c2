"""Learning from demonstrations (sb3_mat.uav.imitation): the cloning losses by hand, the demonstration store,
pretraining, the cloning term, and the recipe's stages."""

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import Logger

from sb3_mat.envs import MecConfig, make_vec_env
from sb3_mat.envs.geometry import polar_move_error
from sb3_mat.envs.registration import layout_of
from sb3_mat.uav.baselines import RolloutPlanner
from sb3_mat.uav.demonstrations import learn_from_demonstrations
from sb3_mat.uav.episodes import run_episodes
from sb3_mat.uav.imitation import MATfD
from tests.mat.test_mat import constant_critics

SMALL = {"num_uavs": 2, "num_ues": 12, "num_slots": 5}
TINY = {"net_arch": [32, 32]}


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
    model = MATfD("MlpPolicy", env, seed=0, learning_starts=0, batch_size=16, policy_kwargs=TINY, **kwargs)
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
    assert model.cloning_loss().shape == (SMALL["num_uavs"],)


def test_demo_coef_adds_its_multiple_of_the_cloning_gradient():
    """With the critics made constant (zero weights, output 2), -Q / mean|Q| has no gradient, so the actors' gradient
    is demo_coef times that of the cloning loss sum_m |pi_m(o) - a*_m|^2 (demo_loss="action", one demonstrated
    observation per agent, whatever batch of it is drawn): 2 * demo_coef * (pi_m(o) - a*_m) through the actor."""
    model = small_model(demo_coef=2.5, demo_loss="action")
    model.add_demonstrations(Constant([0.3, 0.6]), episodes=1, seed=0)
    constant_critics(model.critic, 2.0)
    obs = model.demo_observations[:, :1].expand(-1, 40, -1).contiguous()  # one observation per agent, repeated
    target = th.tensor([[0.3, 0.6], [-0.5, 0.1]])  # (M, 2): a different label per agent
    model.demo_observations, model.demo_actions = obs, target[:, None, :].expand(-1, 40, -1).contiguous()
    data = model.replay_buffer.sample(16)
    model.actor.optimizer.zero_grad()
    model.actor_loss(data).sum().backward()
    applied = [p.grad.clone() for p in model.actor.parameters()]
    model.actor.optimizer.zero_grad()
    predicted = model.actor(obs[:, :1])[:, 0]  # (M, 2)
    (2.5 * ((predicted - target) ** 2).sum()).backward()
    assert any(g.abs().max() > 1e-4 for g in applied)
    for got, expected in zip(applied, (p.grad for p in model.actor.parameters()), strict=True):
        th.testing.assert_close(got, expected, rtol=1e-4, atol=1e-7)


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


def test_no_pretraining_only_fills_the_replay():
    model = small_model()
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    outcome = learn_from_demonstrations(model, MecConfig(**SMALL), tiny_recipe(pretrain_steps=0, dagger_rounds=0), seed=0)
    assert outcome["demo_losses"] == {} and outcome["kept"] == "pretrain" and outcome["demonstration_episodes"] == 4
    assert model.replay_buffer.size() == 2 * SMALL["num_slots"]  # 2 episodes of 5 slots, the 2 copies side by side
    assert all(th.equal(before[k], v) for k, v in model.policy.state_dict().items())  # nothing learned, nothing cloned
    with pytest.raises(ValueError, match="pretrain_steps=-1 is invalid: allowed an integer >= 0"):
        learn_from_demonstrations(model, MecConfig(**SMALL), tiny_recipe(pretrain_steps=-1))


def test_learn_from_demonstrations_passes_planner_kwargs():
    model = small_model()
    config = MecConfig(**SMALL)
    spec = tiny_recipe(planner="ROLLOUT", planner_kwargs={"position_noise": 1.5, "rings": 1, "directions": 8}, dagger_rounds=0)
    learn_from_demonstrations(model, config, spec, seed=0)
    # The clean episodes' labels are the actions of that planner (its cached plan), not of the default one.
    planner = RolloutPlanner(config, layout_of(config), position_noise=1.5, rings=1, directions=8)
    first = model.demo_observations[:, 0].numpy()  # the agents' first observations in env copy 0
    start = np.ones(SMALL["num_uavs"], dtype=bool)
    actions, _ = planner.predict(first, episode_start=start)
    np.testing.assert_allclose(model.demo_actions[:, 0].numpy(), actions, atol=1e-6)
    default, _ = RolloutPlanner(config, layout_of(config)).predict(first, episode_start=start)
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


def test_move_loss_by_hand():
    # One demonstration: the label flies north at full reach (heading -0.5, distance 1: move (0, 1) d^max).
    # A waypoint actor at (0.5, 0.5) L whose point is 0.1 L east (half of reach 0.2 L) moves (0.5, 0) d^max:
    # the error is 0.5^2 + 1^2 = 1.25 (in d^max^2).
    env = make_vec_env(1, num_uavs=1, num_ues=4, num_slots=3, uav_starts=((50.0, 50.0),))
    model = MATfD("MlpPolicy", env, seed=0, demo_loss="move", policy_kwargs={**TINY, "waypoint_reach": 0.2})
    with th.no_grad():
        model.actor.mlp.weights[-1].zero_()
        model.actor.mlp.biases[-1][...] = th.logit(th.tensor([0.6, 0.5]))
    obs = th.zeros(1, 1, model.policy.obs_dim)
    obs[..., :2] = 0.5
    model.demo_observations, model.demo_actions = obs, th.tensor([[[-0.5, 1.0]]])
    assert float(model.cloning_loss().detach()[0]) == pytest.approx(1.25, abs=1e-5)


def test_train_rejects_a_waypoint_reach_that_does_not_fit(tmp_path):
    from sb3_mat.zoo.training import train

    with pytest.raises(
        ValueError, match=r"waypoint_reach=0.3 does not fit the scenario: allowed d\^max / L = 0.2 \(UavMec-M2-v0\)"
    ):
        train("UavMec-M2-v0", "demo", episodes=1, folder=tmp_path, hyperparams={"policy_kwargs": {"waypoint_reach": 0.3}})
    assert not any(tmp_path.iterdir())  # nothing written


def test_learn_from_demonstrations_plans_each_layout_of_a_random_layout_scenario():
    from sb3_mat.uav.baselines import GreedyPlanner
    from sb3_mat.uav.episodes import layout_for_seed

    config = MecConfig(**SMALL, ue_layout="random", obs_served=False, obs_coverage=True, action_encoding="cartesian")
    env = make_vec_env(2, seed=0, config=config)
    model = MATfD("MlpPolicy", env, seed=0, learning_starts=0, batch_size=16, policy_kwargs=TINY)
    model.set_logger(Logger(None, []))
    learn_from_demonstrations(model, config, tiny_recipe(planner="GREEDY", dagger_rounds=0), seed=7)
    # The first label of copy k is GREEDY's first move on the layout of reset seed 7 + 1000 + k (the clean episodes'
    # seed), from the starts with nothing served yet.
    starts = config.start_positions
    for k in range(2):
        greedy = GreedyPlanner(config, layout_for_seed(config, 1007 + k))
        expected = greedy.to_actions(starts[None], greedy.plan(starts, np.zeros(config.num_ues))[None])
        np.testing.assert_allclose(model.demo_actions[:, k].numpy(), expected, atol=1e-6)
    assert np.abs(model.demo_actions[:, 0] - model.demo_actions[:, 1]).max() > 1e-3  # the two layouts differ


def test_move_loss_reads_the_demonstrations_in_the_actors_encoding():
    # A Cartesian waypoint actor cloning its own actions has nothing to learn: the move loss is 0 (read as polar
    # actions, the same labels would be other moves).
    config = MecConfig(**SMALL, action_encoding="cartesian")
    env = make_vec_env(2, seed=0, config=config)
    policy_kwargs = {**TINY, "waypoint_reach": config.max_flight / config.side_length, "action_encoding": "cartesian"}
    model = MATfD("MlpPolicy", env, seed=0, demo_loss="move", batch_size=16, policy_kwargs=policy_kwargs)
    obs = th.as_tensor(np.random.default_rng(0).uniform(0, 1, (SMALL["num_uavs"], 40, env.observation_space.shape[0])),
                       dtype=th.float32)  # fmt: skip
    with th.no_grad():
        model.demo_observations, model.demo_actions = obs, model.actor(obs)
        assert model.cloning_loss().abs().max() < 1e-10
        moves = model.actor.moves(obs)
    np.testing.assert_allclose(moves.numpy(), model.demo_actions.numpy(), atol=1e-6)  # a Cartesian action is its move
    with pytest.raises(ValueError, match="demo_loss='polar' is invalid for actors of action_encoding='cartesian'"):
        MATfD("MlpPolicy", env, seed=0, demo_loss="polar", policy_kwargs=policy_kwargs)
