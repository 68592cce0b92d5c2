"""Network resets (``reset_interval``): the actors and critics drawn anew, the replay buffer kept."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env


def _model(**kwargs) -> MAT:
    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=5)
    kwargs = {"learning_starts": 4, "batch_size": 4, "policy_kwargs": {"net_arch": [8], "n_critics": 2}, **kwargs}
    return MAT("MlpPolicy", env, seed=0, **kwargs)


def _state(module: th.nn.Module) -> dict[str, th.Tensor]:
    return {k: v.clone() for k, v in module.state_dict().items()}


def test_a_reset_draws_the_networks_as_at_construction_and_keeps_the_replay():
    model = _model()
    model.learn(30)
    buffer_pos, stored = model.replay_buffer.pos, model.replay_buffer.observations.copy()
    trained = _state(model.policy.actor)
    assert model.policy.actor.optimizer.state  # Adam holds moments after training
    th.manual_seed(123)
    model.reset_networks()
    th.manual_seed(123)  # an independent draw of the same construction
    fresh = model.policy_class(model.observation_space, model.action_space, model.lr_schedule, **model.policy_kwargs)
    for name in ("actor", "critic"):
        network, target, expected = getattr(model.policy, name), getattr(model.policy, f"{name}_target"), getattr(fresh, name)
        for key, value in expected.state_dict().items():
            th.testing.assert_close(network.state_dict()[key], value)
            th.testing.assert_close(target.state_dict()[key], value)
        assert not network.optimizer.state  # the moments are gone
    assert any(not th.equal(trained[k], v) for k, v in model.policy.actor.state_dict().items())
    assert model.replay_buffer.pos == buffer_pos
    np.testing.assert_array_equal(model.replay_buffer.observations, stored)


def test_resets_come_every_reset_interval_updates_and_training_goes_on():
    model = _model(reset_interval=5)
    resets, reset = [], model.reset_networks
    model.reset_networks = lambda: (resets.append(model._n_updates), reset())[1]  # type: ignore[method-assign]
    model.learn(60)  # 30 joint steps of 2 agents, updates from step 2 on (learning_starts counts agent steps)
    assert model._n_updates >= 10
    assert len(resets) == model._n_updates // 5
    assert resets == [5 * (k + 1) for k in range(len(resets))]  # at updates 5, 10, ...
    # the optimizers work on the reset networks' parameters (load_state_dict copies in place)
    params = {id(p) for p in model.policy.actor.parameters()}
    assert {id(p) for group in model.policy.actor.optimizer.param_groups for p in group["params"]} == params


@pytest.mark.parametrize("value", [-1, 2.5, True, "10"])
def test_bad_reset_interval_is_a_one_line_error(value):
    with pytest.raises(ValueError, match=rf"reset_interval={value!r} is invalid: allowed 0 \(never\) or an integer >= 1"):
        _model(reset_interval=value)
