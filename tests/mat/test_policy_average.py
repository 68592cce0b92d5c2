"""A running average of the actors' weights (``MAT(policy_average=eta)``): updated after each actor update by
``w_avg <- (1 - eta) w_avg + eta w``, flown by deterministic predictions; exploration flies the actors."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env

VIEW = {"obs_coverage": True, "obs_served": False, "obs_others": "probes", "action_encoding": "cartesian"}  # M-free


def _model(num_envs=1, **kwargs) -> MAT:
    env = make_vec_env(num_envs, seed=0, num_uavs=2, num_ues=5, **VIEW)
    kwargs = {"learning_starts": 4, "batch_size": 4, "policy_kwargs": {"net_arch": [8]}, **kwargs}
    return MAT("MlpPolicy", env, seed=0, **kwargs)


def _weights(module: th.nn.Module) -> list[th.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


def test_the_average_follows_each_actor_update_by_hand():
    model = _model(policy_average=0.25)
    average = model.policy.actor_average
    assert average is not None and not any(p.requires_grad for p in average.parameters())
    for a, b in zip(_weights(average), _weights(model.policy.actor), strict=True):
        th.testing.assert_close(a, b)  # it starts as the actor
    model.learn(40)
    updates, before, seen = [], None, []
    step = model._actor_step

    def record(loss, logs):  # the average just before each actor update, and the actor just after it
        nonlocal before
        before = _weights(model.policy.actor_average)
        step(loss, logs)
        updates.append((before, _weights(model.policy.actor)))

    update_targets = model._update_targets

    def check():
        update_targets()
        old, actor = updates[-1]
        seen.append(True)
        for avg, w0, w in zip(_weights(model.policy.actor_average), old, actor, strict=True):
            th.testing.assert_close(avg, 0.75 * w0 + 0.25 * w)

    model._actor_step = record  # type: ignore[method-assign]
    model._update_targets = check  # type: ignore[method-assign]
    model.learn(20, reset_num_timesteps=False)
    assert len(seen) >= 5
    moved = [not th.equal(a, b) for a, b in zip(updates[-1][0], updates[-1][1], strict=True)]
    assert any(moved)  # the average lags the actor: the check above weighs two different tensors


def test_deterministic_predictions_fly_the_average_and_exploration_the_actor():
    model = _model(policy_average=0.5)
    with th.no_grad():
        for p in model.policy.actor_average.parameters():
            p.add_(0.5)  # an average unlike the actor
    obs = model.env.reset()
    flat = th.as_tensor(obs, dtype=th.float32)
    with th.no_grad():
        by_average = model.policy.actor_average(model.policy.agent_major(flat)).transpose(0, 1).reshape(len(obs), -1)
        by_actor = model.policy.actor(model.policy.agent_major(flat)).transpose(0, 1).reshape(len(obs), -1)
    assert not th.allclose(by_average, by_actor)
    low, high = model.action_space.low, model.action_space.high
    unscale = lambda a: low + (a + 1.0) * 0.5 * (high - low)  # noqa: E731  # SB3's unscale_action
    np.testing.assert_allclose(model.predict(obs, deterministic=True)[0], unscale(by_average.numpy()), rtol=1e-5)
    model._last_obs = obs
    model.num_timesteps = 100  # past learning_starts: the policy's action, no noise passed
    explored, _ = model._sample_action(learning_starts=4, action_noise=None, n_envs=model.n_envs)
    np.testing.assert_allclose(explored, unscale(by_actor.numpy()), rtol=1e-5)


def test_the_average_is_saved_loaded_and_carried_to_other_m(tmp_path):
    model = _model(policy_average=0.1, policy_kwargs={"net_arch": [8], "share_actor": True, "actor_agent_id": False})
    model.learn(40)
    model.save(tmp_path / "m.zip")
    loaded = MAT.load(tmp_path / "m.zip")
    for a, b in zip(_weights(model.policy.actor_average), _weights(loaded.policy.actor_average), strict=True):
        th.testing.assert_close(a, b)
    assert loaded.policy_average == 0.1
    model.save(tmp_path / "policy.zip", policy_only=True)  # ships the flown actors: the average
    shipped = MAT.load(tmp_path / "policy.zip")
    obs = np.random.default_rng(0).uniform(0, 1, (4, model.observation_space.shape[0])).astype(np.float32)
    np.testing.assert_allclose(shipped.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    assert not np.allclose(model.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=False)[0])
    other = model.with_agents(make_vec_env(1, seed=0, num_uavs=3, num_ues=5, **VIEW))
    for a, b in zip(_weights(model.policy.actor_average), _weights(other.policy.actor_average), strict=True):
        th.testing.assert_close(a, b)
    assert _model().policy.actor_average is None  # off by default


@pytest.mark.parametrize("value", [-0.1, 1.5, True, "0.01"])
def test_bad_policy_average_is_a_one_line_error(value):
    with pytest.raises(ValueError, match=rf"policy_average={value!r} is invalid: allowed a rate in \[0, 1\] \(0: off\)"):
        _model(policy_average=value)
