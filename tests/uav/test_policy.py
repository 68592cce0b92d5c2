"""The actors' action heads: the moves they make, waypoint actors."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0

SMALL = {"num_uavs": 2, "num_ues": 12, "num_slots": 5}
TINY = {"net_arch": [32, 32]}


def test_actions_to_moves_is_the_env_motion_and_inverts():
    from sb3_mat.envs import system_model as sm
    from sb3_mat.envs.geometry import moves_to_polar_t as moves_to_actions
    from sb3_mat.envs.geometry import polar_to_moves_t as actions_to_moves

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
    model = MAT("UavPolicy", env, seed=0, policy_kwargs={**TINY, "waypoint_reach": 0.2})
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
        MAT("UavPolicy", env, policy_kwargs={**TINY, "waypoint_reach": 0})


def test_a_waypoint_beyond_reach_is_what_action_reg_pulls_back():
    from sb3_mat.uav.policy import WaypointActor

    # one relative waypoint actor with no hidden layer and zero weights: its point is sigmoid(logit(position) + b)
    actor = WaypointActor(1, 2, 2, [], th.nn.ReLU, False, reach=0.2, action_encoding="cartesian", relative=True)
    with th.no_grad():
        actor.mlp.weights[0].zero_()
        actor.mlp.biases[0][...] = th.tensor([2.0, 0.0])
    position = th.tensor([[[0.5, 0.5]]])  # logit 0: the point is (sigmoid(2), 0.5), 0.381 east, 1.90 moves away
    actions, excess = actor.forward_pre_squash(position)
    far = 1 / (1 + np.exp(-2.0)) - 0.5
    np.testing.assert_allclose(actions.detach().numpy(), [[[1.0, 0.0]]], atol=1e-6)  # a full move east
    np.testing.assert_allclose(excess.detach().numpy(), [[[far / 0.2 - 1, 0.0]]], rtol=1e-5)
    # the move's length gets no gradient there; the excess does, toward the UAV
    actions[..., 0].sum().backward(retain_graph=True)
    assert float(actor.mlp.biases[0].grad.abs().max()) < 1e-6
    actor.mlp.biases[0].grad = None
    (excess**2).sum().backward()
    assert float(actor.mlp.biases[0].grad[0, 0, 0]) > 0  # descending it lowers b: the point comes back
    # within reach there is no excess
    with th.no_grad():
        actor.mlp.biases[0][...] = th.tensor([0.1, 0.0])
    assert float(actor.forward_pre_squash(position)[1].detach().abs().max()) == 0.0
