"""What makes MAT's update cheaper without changing what it computes: target actions once per distinct next
observation (a shared sample), joint priorities, and bf16 autocast (checked against loops written out by hand)."""

import warnings

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import Logger

from sb3_mat import MAT
from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer
from sb3_mat.envs import make_vec_env
from sb3_mat.mat.mat import native_bf16

TINY = {"net_arch": [16], "n_critics": 2}


def model_with(num_uavs=3, **kwargs):
    env = make_vec_env(2, seed=0, num_uavs=num_uavs, num_ues=8)
    model = MAT("MlpPolicy", env, seed=0, learning_starts=0, batch_size=8, target_policy_noise=0.0, policy_kwargs=TINY,
                **kwargs)  # fmt: skip
    model.set_logger(Logger(None, []))
    obs = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(6):
        actions = rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32)
        next_obs, rewards, dones, infos = env.step(actions)
        model.replay_buffer.add(obs, next_obs, actions, rewards, dones, infos)
        obs = next_obs
    return model


def td_target_by_loop(model, data):
    """y_m for each agent and sample, one at a time: the target actors on each agent's own next observation."""
    m, b = model.num_agents, data.observations.shape[1]
    out = th.zeros(m, b, 1)
    with th.no_grad():
        for agent in range(m):
            for i in range(b):
                state = data.next_observations[agent, i]  # (M * obs,)
                own = state.view(m, -1)  # o'_j of this sample
                actions = model.actor_target(own[:, None, :])[:, 0]  # actor j on o'_j: (M, act)
                joint = actions.reshape(1, 1, -1).expand(m, 1, -1)
                qs = [q[agent, 0, 0] for q in model.critic_target(state.expand(m, 1, -1), joint)]
                out[agent, i, 0] = data.rewards[agent, i, 0] + (1 - data.dones[agent, i, 0]) * model.gamma * min(qs)
    return out


@pytest.mark.parametrize(
    "kwargs",
    [
        {"prioritized": False},  # uniform: a shared sample
        {"prioritized": True},  # per-agent PER: M samples
        {"prioritized": True, "replay_buffer_kwargs": {"joint": True}},  # joint PER: a shared sample
    ],
)
def test_td_target_matches_a_loop(kwargs):
    model = model_with(**kwargs)
    shared = model.replay_buffer.shared_sample
    assert shared == (not kwargs["prioritized"] or "replay_buffer_kwargs" in kwargs)
    data = model.replay_buffer.sample(8)
    if shared:  # every agent's batch is the same transitions
        assert th.equal(data.next_observations[0], data.next_observations[-1])
    th.testing.assert_close(model._td_target(data), td_target_by_loop(model, data), rtol=1e-5, atol=1e-6)


def test_joint_priorities_by_hand():
    model = model_with()  # for its spaces
    buffer = PrioritizedMultiAgentReplayBuffer(
        16, model.observation_space, model.action_space, n_envs=6, num_agents=3, alpha=0.5, epsilon=0.01, joint=True
    )
    infos = [{}] * 6
    for t in range(4):
        o = np.full((6, model.observation_space.shape[0]), t, np.float32)
        buffer.add(o, o, np.zeros((6, 2), np.float32), np.zeros(6, np.float32), np.zeros(6), infos)
    assert buffer.trees.tree.shape[0] == 1  # one tree for every agent
    data = buffer.sample(4)
    assert (data.indices == data.indices[:1]).all() and th.equal(data.weights[0], data.weights[2])
    slots = data.indices
    delta = np.array([[0.1, -2.0, 0.3, 0.0], [0.5, 0.2, -0.1, 0.0], [-0.2, 0.1, 0.9, 0.0]])
    buffer.update_priorities(slots, delta)
    want = (np.array([0.5, 2.0, 0.9, 0.0]) + 0.01) ** 0.5  # (max_m |delta_m| + epsilon)^alpha
    np.testing.assert_allclose(buffer.trees.leaves(slots[:1])[0], want)
    per_agent = PrioritizedMultiAgentReplayBuffer(16, model.observation_space, model.action_space, n_envs=6, num_agents=3)
    with pytest.raises(ValueError, match=r"holds joint priorities: this model's buffer has priorities per agent"):
        per_agent.load_state_dict(buffer.state_dict())


def test_bf16_autocast_keeps_fp32_weights_and_learns_finite():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = model_with(precision="bf16")
    slow = [w for w in caught if "without native bfloat16" in str(w.message)]
    assert bool(slow) == (not native_bf16())  # the warning says when bf16 is slower than fp32 on this CPU
    before = [p.detach().clone() for p in model.critic.parameters()]
    model.train(gradient_steps=4, batch_size=8)
    assert all(p.dtype == th.float32 for p in model.policy.parameters())  # master weights stay fp32
    assert all(th.isfinite(p).all() for p in model.policy.parameters())
    assert any(not th.equal(a, b) for a, b in zip(before, model.critic.parameters(), strict=True))
    data = model.replay_buffer.sample(8)
    fp32 = model._td_target(data)
    model.precision = "fp32"
    th.testing.assert_close(model._td_target(data), fp32, rtol=0.05, atol=0.05)  # bf16's 8 bits of mantissa
    with pytest.raises(ValueError, match=r"precision='fp16' is invalid: allowed one of \('fp32', 'bf16'\)"):
        model_with(precision="fp16")
