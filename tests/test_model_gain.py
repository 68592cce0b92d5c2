"""The known model's gain of a slot in the actors' objective (MAT's ``model_gain``): what one UAV's move covers among
the UEs it sees, smooth in the move, checked against the env's own state and against learning."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.envs.geometry import decode_moves_t

VIEW = {
    "obs_coverage": True, "obs_time": True, "obs_served": False, "obs_others": "probes", "action_encoding": "cartesian",
}  # fmt: skip
CONFIG = MecConfig(num_uavs=3, num_ues=12, obs_nearest_ues=5, **VIEW)


def _gain_by_hand(env, k: int, move: np.ndarray, kappa: float, softness: float = 2.0) -> float:
    """The gain from the env's state, in metres: the K nearest UEs of UAV k, each covered by the move's end
    ``p_k + d^max move`` with a sigmoid edge of ``softness`` metres, counted where no other UAV covers it now, weighted
    ``1 + kappa w_n`` with Jain's gradient weight ``w_n = 1 - S_n sum(S) / sum(S^2)`` written out."""
    c = env.config
    ues, positions, served = env.ue_positions, env.positions, env.served.astype(float)
    weights = 1 - served * served.sum() / (served**2).sum() if (served**2).sum() > 0 else np.ones(c.num_ues)
    total = 0.0
    nearest = np.argsort(np.hypot(*(ues - positions[k]).T), kind="stable")[: c.obs_nearest_ues]
    end = positions[k] + c.max_flight * move
    for n in nearest:
        others = [j for j in range(c.num_uavs) if j != k]
        by_other = any(np.hypot(*(ues[n] - positions[j])) <= c.coverage_radius for j in others)
        edge = 1 / (1 + np.exp(-(c.coverage_radius - np.hypot(*(ues[n] - end))) / softness))
        total += edge * (0.0 if by_other else 1.0) * (1 + kappa * weights[n])
    return total / c.obs_nearest_ues


def test_the_gain_is_the_coverage_model_on_the_env_state():
    env = uav_mec_v0.parallel_env(backend="numpy", config=CONFIG)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(4):  # some UEs served, so the weights differ
        obs, *_ = env.step({a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
    assert env.served.sum() > 0 and len(set(env.served.tolist())) > 1
    vec = make_vec_env(1, seed=0, config=CONFIG)
    kwargs = {"critic_reach": uav_mec_v0.nearest_ue_reach(CONFIG), "net_arch": [8], "action_encoding": "cartesian"}
    critic = MAT("MlpPolicy", vec, policy_kwargs=kwargs).critic
    for k, agent in enumerate(env.agents):
        for move in ([0.0, 0.0], [0.6, -0.3], [-0.2, 0.9]):
            d = np.array(move)
            moves = decode_moves_t(th.as_tensor(d, dtype=th.float32), "cartesian")
            got = critic.reach_gain(th.as_tensor(obs[agent]), moves, 3.0)
            assert float(got) == pytest.approx(_gain_by_hand(env, k, d, 3.0), rel=1e-4, abs=1e-6)


def test_the_gain_needs_its_columns_and_a_valid_weight():
    env = make_vec_env(1, seed=0, config=CONFIG)
    reach = uav_mec_v0.nearest_ue_reach(CONFIG)
    bare = {k: v for k, v in reach.items() if k not in ("weight", "covered")}
    with pytest.raises(ValueError, match=r"model_gain=-1\.0 is invalid: allowed a finite number >= 0"):
        MAT("MlpPolicy", env, model_gain=-1.0, policy_kwargs={"critic_reach": reach})
    with pytest.raises(ValueError, match=r"model_gain_fairness=nan is invalid: allowed a finite number >= 0"):
        MAT("MlpPolicy", env, model_gain=1.0, model_gain_fairness=float("nan"), policy_kwargs={"critic_reach": reach})
    for kwargs in ({}, {"policy_kwargs": {"critic_reach": bare}}):
        with pytest.raises(ValueError, match=r"model_gain=1\.0 is invalid here: allowed 0, or > 0 with policy_kwargs"):
            MAT("MlpPolicy", env, model_gain=1.0, **kwargs)
    columns = r"critic_reach weight=7 is invalid: allowed a column of features, an integer in 0\.\.2$"
    with pytest.raises(ValueError, match=columns):
        MAT("MlpPolicy", env, policy_kwargs={"critic_reach": {**reach, "weight": 7}})


def test_actor_steps_climb_the_gain(tmp_path):
    env = make_vec_env(2, seed=0, config=CONFIG)
    kwargs = {"critic_reach": uav_mec_v0.nearest_ue_reach(CONFIG), "net_arch": [32, 32], "action_encoding": "cartesian"}
    model = MAT("MlpPolicy", env, seed=0, learning_starts=400, batch_size=64, buffer_size=1000, model_gain=100.0,
                learning_rate=1e-3, policy_kwargs=kwargs)  # fmt: skip
    model.learn(400)  # the replay filled with random moves, no update yet
    data = model.replay_buffer.sample(64)

    def mean_gain() -> float:
        with th.no_grad():
            joint, _ = model._actor_joint_action(data)
            moves = decode_moves_t(model._own_blocks(joint), "cartesian")
            return float(model.critic.reach_gain(model._own_blocks(data.observations), moves, 3.0).mean())

    before = mean_gain()
    logs: dict = {"actor_loss": []}
    for _ in range(60):
        model._actor_step(model.actor_loss(data), logs)
    assert mean_gain() > before + 0.05
    model.save(tmp_path / "m.zip")
    assert MAT.load(tmp_path / "m.zip", env=env).model_gain == 100.0


@pytest.mark.parametrize("gain", [1e6, 1e-9])
def test_a_search_scores_the_models_gain_beside_the_critic(gain):
    """With ``action_search`` the gain joins the search's score: weighted far above the critic, the searched action
    gains at least what the actor's own does (its own is candidate 0) on every sample; weighted far below, the
    untrained critic picks, and on some samples the searched action gains less."""
    env = make_vec_env(1, seed=0, config=CONFIG)
    kwargs = {"critic_reach": uav_mec_v0.nearest_ue_reach(CONFIG), "net_arch": [16], "action_encoding": "cartesian"}
    model = MAT("MlpPolicy", env, seed=0, learning_starts=200, batch_size=128, buffer_size=500, model_gain=gain,
                action_search=8, action_search_sigma=1.0, policy_kwargs=kwargs)  # fmt: skip
    model.learn(200)
    data = model.replay_buffer.sample(128)
    own_obs = model._own_blocks(data.observations)
    with th.no_grad():
        joint, _ = model._actor_joint_action(data)
        best = model._searched_actions(data, joint)
        gains = [
            model.critic.reach_gain(own_obs, decode_moves_t(a, "cartesian"), 3.0) for a in (model._own_blocks(joint), best)
        ]
    if gain > 1:
        assert bool((gains[1] >= gains[0] - 1e-6).all()) and float((gains[1] > gains[0]).float().mean()) > 0.5
    else:
        assert bool((gains[1] < gains[0] - 1e-6).any())
