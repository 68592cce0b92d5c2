"""Reward centering (``MAT(reward_centering=beta)``): r_bar by hand, the centered TD target, n-step rewards, the
invariance to a constant shift of the rewards, the errors, and r_bar kept by save/load."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.mat.loading import load_mat
from tests.mat.test_mat import constant_critics, fill, uav_model


def constant_target_critics(model, c):
    """Every target critic outputs ``c`` whatever its input."""
    constant_critics(model.critic_target, c)


def test_reward_average_and_centered_target_by_hand():
    model = uav_model(num_uavs=2, gamma=0.95, reward_centering=0.25, prioritized=False)
    fill(model, 21)
    constant_target_critics(model, 3.0)
    first = model.replay_buffer._get_samples(np.tile(np.arange(10), (2, 1)))
    second = model.replay_buffer._get_samples(np.tile(np.arange(10, 21), (2, 1)))
    r1, r2 = first.rewards.numpy()[..., 0], second.rewards.numpy()[..., 0]  # (M, B)
    assert model.reward_average is None  # nothing learned yet: the target is the plain one
    np.testing.assert_allclose(model._td_target(first).numpy()[..., 0], r1 + 0.95 * 3.0, rtol=1e-6)

    model._update_reward_average(first)  # the first batch sets r_bar to its mean, per agent
    r_bar = [r1[m].sum() / 10 for m in range(2)]
    assert model.reward_average == pytest.approx(r_bar, rel=1e-6)
    model._update_reward_average(second)  # then r_bar += beta (mean - r_bar)
    r_bar = [r_bar[m] + 0.25 * (r2[m].sum() / 11 - r_bar[m]) for m in range(2)]
    assert model.reward_average == pytest.approx(r_bar, rel=1e-6)

    y = model._td_target(second).numpy()[..., 0]
    done = second.dones.numpy()[..., 0]
    assert done.sum() == 2 and done[:, 9].all()  # slot 19 (row 19, index 9 of this batch) is terminal
    for m in range(2):
        expected = [r2[m, i] - r_bar[m] + (0.0 if done[m, i] else 0.95 * 3.0) for i in range(11)]
        np.testing.assert_allclose(y[m], expected, rtol=1e-5, atol=1e-5)


def _trained_actor(centering, shift, updates=6):
    model = uav_model(num_uavs=2, gamma=0.99, reward_centering=centering, policy_delay=1)
    fill(model, 25)
    model.replay_buffer.rewards += shift  # every stored reward moved by the same constant
    np.random.seed(0)
    th.manual_seed(0)
    model.train(gradient_steps=updates, batch_size=8)
    return th.cat([p.detach().flatten() for p in model.actor.parameters()])


def test_centered_training_ignores_a_constant_reward_shift():
    """Naik et al.'s robustness claim, exactly: the centered targets are the same, so the updates are too."""
    base = _trained_actor(0.1, 0.0)
    np.testing.assert_allclose(_trained_actor(0.1, 50.0).numpy(), base.numpy(), atol=2e-5)
    # Without centering the same shift changes the training (the check above can fail).
    plain = _trained_actor(0.0, 0.0)
    assert not np.allclose(_trained_actor(0.0, 50.0).numpy(), plain.numpy(), atol=2e-5)


@pytest.mark.parametrize("value", [-0.1, 1.5, True, "0.1"])
def test_reward_centering_errors(value):
    with pytest.raises(ValueError, match=r"reward_centering=.* is invalid: allowed a rate in \[0, 1\]"):
        uav_model(num_uavs=2, reward_centering=value)


def test_reward_average_is_saved_and_loaded(tmp_path):
    model = uav_model(num_uavs=2, reward_centering=0.1)
    fill(model, 12)
    model.train(gradient_steps=3, batch_size=8)
    assert model.reward_average is not None and len(model.reward_average) == 2
    model.save(tmp_path / "model.zip")
    loaded = load_mat(tmp_path / "model.zip", model.env)
    assert isinstance(loaded, MAT)
    assert loaded.reward_centering == 0.1
    assert loaded.reward_average == pytest.approx(model.reward_average)
