"""``normalize_reward``: sampled rewards divided by a running std of each agent's discounted return (VecNormalize's
rule, checked against the returns and their standard deviation computed here by hand)."""

import numpy as np
import pytest
from gymnasium import spaces

from sb3_mat import MAT
from sb3_mat.common.buffers import MultiAgentReplayBuffer
from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer

OBS = spaces.Box(0, 1, (3,), np.float32)
ACT = spaces.Box(-1, 1, (2,), np.float32)
GAMMA = 0.5


def make(cls=MultiAgentReplayBuffer, **kw):
    return cls(64, OBS, ACT, device="cpu", n_envs=2, num_agents=2, gamma=GAMMA, **kw)  # 1 copy, 2 agents


def fill(buffer, rewards, ends):
    """One VecEnv step per row of ``rewards`` (T, 2); ``ends``: the steps after which the episode ends."""
    for t, r in enumerate(rewards):
        obs = np.full((2, 3), t / 10, np.float32)
        done = np.full(2, t in ends)
        buffer.add(obs, obs, np.zeros((2, 2)), np.asarray(r, np.float32), done, [{}, {}])


def returns_by_hand(rewards, ends):
    """The discounted return so far after each step, per agent, restarting after an end."""
    out, ret = [], np.zeros(2)
    for t, r in enumerate(rewards):
        ret = ret * GAMMA + np.asarray(r, float)
        out.append(ret.copy())
        if t in ends:
            ret = np.zeros(2)
    return np.array(out)


REWARDS = np.array([[1.0, 10.0], [2.0, 0.0], [4.0, 30.0], [1.0, 5.0], [3.0, 0.0], [0.5, 20.0]])
ENDS = {2}


def test_the_std_is_that_of_the_discounted_returns():
    buffer = make(normalize_reward=True)
    fill(buffer, REWARDS, ENDS)
    returns = returns_by_hand(REWARDS, ENDS)
    # by hand: 1, 0.5 + 2, 1.25 + 4; after the end at step 2 the return restarts, so step 3's is the reward alone
    assert returns[3].tolist() == [1.0, 5.0] and returns[2].tolist() == [5.25, 32.5]
    # RunningMeanStd starts from (mean 0, var 1) weighted 1e-4: negligible against 6 samples
    np.testing.assert_allclose(buffer.reward_std(), returns.std(axis=0), rtol=1e-3)
    data = buffer._get_samples(np.array([[0, 2, 5], [0, 2, 5]]))
    expected = REWARDS[[0, 2, 5]].T / returns.std(axis=0)[:, None]
    np.testing.assert_allclose(data.rewards[..., 0].numpy(), expected, rtol=1e-3)


def test_reward_scale_cancels_out():
    a, b = make(normalize_reward=True), make(normalize_reward=True, reward_scale=250.0)
    fill(a, REWARDS, ENDS)
    fill(b, REWARDS, ENDS)
    slots = np.array([[1, 3, 4], [1, 3, 4]])
    np.testing.assert_allclose(a._get_samples(slots).rewards.numpy(), b._get_samples(slots).rewards.numpy(), rtol=1e-5)
    plain = make(reward_scale=250.0)
    fill(plain, REWARDS, ENDS)
    assert plain.reward_std().tolist() == [1.0, 1.0]
    np.testing.assert_allclose(plain._get_samples(slots).rewards[..., 0].numpy(), 250 * REWARDS[[1, 3, 4]].T)


def test_state_round_trip_and_mismatch():
    buffer = make(PrioritizedMultiAgentReplayBuffer, normalize_reward=True)
    fill(buffer, REWARDS, ENDS)
    state = {k: np.array(v) for k, v in buffer.state_dict().items()}
    restored = make(PrioritizedMultiAgentReplayBuffer, normalize_reward=True)
    restored.load_state_dict(state)
    np.testing.assert_array_equal(restored.reward_std(), buffer.reward_std())
    np.testing.assert_array_equal(restored.running_returns, buffer.running_returns)
    assert restored.return_rms.count == buffer.return_rms.count
    with pytest.raises(ValueError, match="normalize_reward=True: this model's normalize_reward is False"):
        make(PrioritizedMultiAgentReplayBuffer).load_state_dict(state)


def test_bad_flag():
    with pytest.raises(ValueError, match="normalize_reward='yes' is invalid: allowed True or False"):
        make(normalize_reward="yes")


def test_mat_learns_with_normalized_rewards(tmp_path):
    from sb3_mat.envs import make_vec_env

    env = make_vec_env(num_envs=1, seed=0)
    model = MAT(
        "MlpPolicy",
        env,
        learning_starts=40,
        batch_size=16,
        buffer_size=500,
        seed=0,
        replay_buffer_kwargs={"normalize_reward": True},
    )
    model.learn(120)
    assert model.replay_buffer.gamma == model.gamma
    std = model.replay_buffer.reward_std()
    assert std.shape == (model.replay_buffer.num_agents,) and np.all(std != 1.0) and np.all(np.isfinite(std))
    model.save(tmp_path / "m.zip")
    loaded = MAT.load(tmp_path / "m.zip")
    assert loaded.replay_buffer_kwargs["normalize_reward"] is True
