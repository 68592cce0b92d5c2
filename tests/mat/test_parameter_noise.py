"""Parameter space noise (``parameter_noise``): each env copy flies a perturbed copy of the actor."""

import numpy as np
import pytest
import torch as th
from torch import nn

from sb3_mat import MAT
from sb3_mat.common.noise import ParameterNoise
from sb3_mat.envs import make_vec_env


def _actor():
    actor = nn.Sequential(nn.Linear(3, 4), nn.LayerNorm(4), nn.Tanh(), nn.Linear(4, 2))
    actor.optimizer = th.optim.Adam(actor.parameters())  # as MAT's actors carry one
    return actor


def test_perturbation_by_hand_leaves_layer_norms_and_the_actor_alone():
    th.manual_seed(0)
    actor, noise = _actor(), ParameterNoise(std=0.3)
    before = {k: v.clone() for k, v in actor.state_dict().items()}
    th.manual_seed(5)
    perturbed = noise.perturb(actor, 0)
    # the same draws by hand: torch's generator, the non-LayerNorm parameters in module order
    th.manual_seed(5)
    expected = {}
    for name in ("0.weight", "0.bias", "3.weight", "3.bias"):
        expected[name] = before[name] + th.randn_like(before[name]) * 0.3
    got = perturbed.state_dict()
    for name, value in expected.items():
        th.testing.assert_close(got[name], value)
    for name in ("1.weight", "1.bias"):  # the layer norm's gain and bias are not perturbed
        th.testing.assert_close(got[name], before[name])
    for name, value in actor.state_dict().items():  # the actor itself is untouched
        th.testing.assert_close(value, before[name])
    assert not hasattr(perturbed, "optimizer") and not any(p.requires_grad for p in perturbed.parameters())
    # a second copy is another draw, and a redraw starts again from the actor's weights
    other = noise.perturb(actor, 1)
    assert not th.equal(other[0].weight, perturbed[0].weight)
    with th.no_grad():
        actor[0].weight.add_(1.0)
    again = noise.perturb(actor, 0)
    assert again is perturbed
    assert (again[0].weight - actor[0].weight).abs().max() < 5 * 0.3


def test_adaption_moves_std_toward_the_target_distance():
    noise = ParameterNoise(std=0.1, adaption=1.01)
    noise.adapt(0.5, target=0.3)  # strayed too far: smaller
    assert noise.std == pytest.approx(0.1 / 1.01)
    noise.adapt(0.2, target=0.3)  # too close: larger
    assert noise.std == pytest.approx(0.1)
    assert noise.distance == 0.2
    # repeated against a fixed actor the measured distance settles at the target
    th.manual_seed(1)
    actor, obs = _actor(), th.randn(256, 3)
    noise = ParameterNoise(std=0.01, adaption=1.05)
    for _ in range(400):
        with th.no_grad():
            distance = th.sqrt(th.mean((noise.perturb(actor, 0)(obs) - actor(obs)) ** 2))
        noise.adapt(float(distance), target=0.2)
    assert noise.distance == pytest.approx(0.2, rel=0.5)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"std": 0.0}, "parameter noise std=0.0 is invalid"), ({"adaption": 1.0}, "parameter noise adaption=1.0 is invalid")],
)
def test_bad_parameter_noise_settings_are_one_line_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ParameterNoise(**kwargs)


def _run(seed, copies=2, steps=30, **kwargs):
    env = make_vec_env(copies, seed=seed, num_uavs=2, num_ues=5)
    model = MAT("MlpPolicy", env, seed=seed, learning_starts=0, gradient_steps=0, noise_sigma=0.4, parameter_noise=True,
                policy_kwargs={"net_arch": [8]}, **kwargs)  # fmt: skip
    model.learn(copies * 2 * steps)  # ``steps`` VecEnv steps, no update: the actor stays as built
    return model


def test_a_copy_is_due_for_a_draw_first_and_after_each_episode_end():
    noise, actor = ParameterNoise(), nn.Linear(2, 2)
    assert noise.due(3) == [0, 1, 2]
    for k in range(3):
        noise.perturb(actor, k)
    assert noise.due(3) == []
    noise.episode_ended(1)
    noise.episode_ended(2)
    assert noise.due(3) == [1, 2]
    noise.perturb(actor, 2)
    assert noise.due(3) == [1]


def test_parameter_noise_flies_each_copys_perturbed_actor_without_action_noise():
    model = _run(3, steps=10)
    noise = model._parameter_noise
    assert sorted(noise.actors) == [0, 1]
    # the last transition's actions are exactly the perturbed actors' on its observations (no action noise on top)
    pos = (model.replay_buffer.pos - 1) % model.replay_buffer.buffer_size
    obs = model.replay_buffer.observations[pos]  # (copies, agents, obs)
    actions = model.replay_buffer.actions[pos]  # (copies, agents * act) or (copies, agents, act)
    for k in range(2):
        o = th.as_tensor(obs[k]).reshape(2, 1, -1)
        expected = noise.actors[k](o)[:, 0].detach().numpy().clip(-1, 1)
        np.testing.assert_allclose(np.asarray(actions[k]).reshape(2, -1), expected, rtol=1e-5, atol=1e-6)
        with th.no_grad():
            own = model.policy.actor(o)[:, 0].numpy()
        assert not np.allclose(own, expected)  # they differ from the actor's own
    # the two copies fly different perturbations
    first = [next(iter(noise.actors[k].parameters())) for k in range(2)]
    assert not th.equal(first[0], first[1])
    assert noise.distance is not None and noise.std != 0.1  # it adapted once per draw


def test_parameter_noise_is_reproducible_by_seed_and_redrawn_at_episode_ends():
    a, b, c = _run(5), _run(5), _run(6)
    np.testing.assert_array_equal(a.replay_buffer.actions[:30], b.replay_buffer.actions[:30])
    assert not np.array_equal(a.replay_buffer.actions[:30], c.replay_buffer.actions[:30])
    # 30 steps of 20-slot episodes: each copy drew once at the start and once after its episode ended, and each draw
    # adapted std once: 4 steps of 1.01 from 0.1
    exponent = round(np.log(a._parameter_noise.std / 0.1) / np.log(1.01))
    assert abs(exponent) <= 4 and (exponent % 2) == 0
    assert a._parameter_noise.std == pytest.approx(0.1 * 1.01**exponent)


def test_parameter_noise_saves_and_loads_without_its_copies(tmp_path):
    model = _run(0, steps=5)
    model.save(tmp_path / "m.zip")
    loaded = MAT.load(tmp_path / "m.zip", env=make_vec_env(2, seed=0, num_uavs=2, num_ues=5))
    assert loaded.parameter_noise and loaded._parameter_noise is not None and not loaded._parameter_noise.actors
    obs = np.zeros((4, loaded.observation_space.shape[0]), dtype=np.float32)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])


def test_parameter_noise_needs_the_default_noise_and_a_bool():
    from stable_baselines3.common.noise import NormalActionNoise

    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=5)
    with pytest.raises(ValueError, match="parameter_noise=True is invalid with action_noise=NormalActionNoise"):
        MAT("MlpPolicy", env, parameter_noise=True, action_noise=NormalActionNoise(np.zeros(2), np.ones(2)))
    with pytest.raises(ValueError, match="parameter_noise='yes' is invalid: allowed True or False"):
        MAT("MlpPolicy", env, parameter_noise="yes")
