"""Exploration noise correlated in time (``noise_correlation``): an AR(1) process of the schedule's sigma."""

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.noise import DecayingNormalNoise


def test_ar1_noise_by_hand():
    # z_0 = e_0, z_1 = rho z_0 + sqrt(1 - rho^2) e_1, ..., scaled by sigma; the same draws as np.random's
    rho, sigma = 0.8, 0.3
    noise = DecayingNormalNoise(2, sigma=sigma, decay=1.0, correlation=rho)
    np.random.seed(7)
    got = np.array([noise() for _ in range(3)])
    np.random.seed(7)
    e = np.random.normal(0.0, 1.0, (3, 2))
    z0 = e[0]
    z1 = rho * z0 + np.sqrt(1 - rho**2) * e[1]
    z2 = rho * z1 + np.sqrt(1 - rho**2) * e[2]
    np.testing.assert_allclose(got, sigma * np.stack([z0, z1, z2]), rtol=1e-6)
    noise.reset()  # a new episode starts from a fresh draw
    np.random.seed(8)
    first = noise()
    np.random.seed(8)
    np.testing.assert_allclose(first, sigma * np.random.normal(0.0, 1.0, 2), rtol=1e-6)


def test_ar1_noise_keeps_sigma_and_is_correlated_at_lag_one():
    noise = DecayingNormalNoise(1, sigma=0.5, decay=1.0, correlation=0.8)
    np.random.seed(0)
    x = np.array([noise()[0] for _ in range(20_000)])
    assert x.std() == pytest.approx(0.5, rel=0.05)  # the stationary std is sigma
    lag1 = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert lag1 == pytest.approx(0.8, abs=0.02)
    white = DecayingNormalNoise(1, sigma=0.5, decay=1.0)
    np.random.seed(0)
    y = np.array([white()[0] for _ in range(20_000)])
    assert abs(np.corrcoef(y[:-1], y[1:])[0, 1]) < 0.03  # the control: white noise is not


def test_correlated_exploration_is_reproducible_by_seed_and_resets_each_episode():
    def run(seed):
        env = make_vec_env(1, seed=seed, num_uavs=2, num_ues=5)
        model = MAT("MlpPolicy", env, seed=seed, learning_starts=0, gradient_steps=0, noise_sigma=0.4,
                    noise_correlation=0.9, policy_kwargs={"net_arch": [8]})  # fmt: skip
        model.learn(2 * 30)  # 30 VecEnv steps: one and a half episodes, no update (the policy stays as built)
        actions = model.replay_buffer.actions[:30, 0].copy()  # (steps, agents x 2)
        return model, actions

    model, a = run(3)
    _, b = run(3)
    np.testing.assert_array_equal(a, b)
    assert model.action_noise.noises[0].correlation == 0.9
    # 30 steps: the episodes of 20 slots ended once, and SB3 reset each agent's noise then; it has run 10 steps since
    assert all(n._z is not None for n in model.action_noise.noises)
    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=5)
    ended = MAT("MlpPolicy", env, seed=0, learning_starts=0, gradient_steps=0, noise_correlation=0.9,
                policy_kwargs={"net_arch": [8]})  # fmt: skip
    ended.learn(2 * 20)  # exactly one episode
    assert all(n._z is None for n in ended.action_noise.noises)  # forgotten at the episode's end
    _, c = run(4)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("rho", [-0.1, 1.0, True])
def test_bad_correlation_is_a_one_line_error(rho):
    with pytest.raises(ValueError, match=f"noise correlation={rho!r} is invalid: allowed a number in \\[0, 1\\)"):
        DecayingNormalNoise(2, correlation=rho)
