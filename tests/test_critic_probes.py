"""Critics that see what each agent's move reaches (``policy_kwargs`` ``critic_probes``)."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env
from sb3_mat.envs.uav_mec_v0 import coverage_pointer, coverage_probes
from sb3_mat.policies.networks import MultiAgentCritic
from sb3_mat.presets import get_preset

OFFSETS = [[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [-1.0, 0.0]]


def _critic(bandwidth=0.25, encoding="cartesian", shared=False):
    probes = {"offsets": OFFSETS, "features": [[0, 4], [1, 5], [2, 6], [3, 7]], "bandwidth": bandwidth,
              "action_encoding": encoding}  # fmt: skip
    return MultiAgentCritic(2, 2 * 9, 4, [16], th.nn.ReLU, shared=shared, n_critics=2, probes=probes)


def test_reached_features_by_hand():
    critic = _critic()
    state = th.randn(2, 3, 18)
    action = th.rand(2, 3, 4) * 2 - 1
    got = critic.reached(state, action)  # (2, 3, 2 agents * 2 features)
    s, a = state.numpy().reshape(2, 3, 2, 9), action.numpy().reshape(2, 3, 2, 2)
    offsets = np.array(OFFSETS)
    for g in range(2):
        for b in range(3):
            for agent in range(2):
                logits = -((a[g, b, agent] - offsets) ** 2).sum(-1) / (2 * 0.25**2)
                w = np.exp(logits - logits.max())
                w /= w.sum()
                features = s[g, b, agent, [[0, 4], [1, 5], [2, 6], [3, 7]]]  # (K, F)
                np.testing.assert_allclose(got[g, b, 2 * agent : 2 * agent + 2].numpy(), w @ features, rtol=1e-5)


def test_a_move_onto_a_probe_reads_that_probe():
    critic = _critic(bandwidth=0.01)
    state = th.arange(18.0).view(1, 1, 18)
    action = th.tensor([[[0.5, 0.0, -1.0, 0.0]]])  # agent 0 onto probe 1, agent 1 onto probe 3
    np.testing.assert_allclose(critic.reached(state, action)[0, 0].numpy(), [1, 5, 9 + 3, 9 + 7], atol=1e-5)


@pytest.mark.parametrize("shared", [False, True])
def test_candidates_and_gradients_with_probes(shared):
    critic = _critic(shared=shared)
    state = th.randn(2, 5, 18)
    joints = (th.rand(2, 5, 3, 4) * 2 - 1).requires_grad_(True)
    scored = critic.q1_candidates(state, joints)
    by_hand = th.stack([critic.q1_forward(state, joints[:, :, k])[..., 0] for k in range(3)], -1)
    th.testing.assert_close(scored, by_hand)
    # The reached features are smooth in the action: the gradient of Q reaches the action through them too.
    (grad,) = th.autograd.grad(critic.reached(state, joints[:, :, 0]).sum(), joints)
    assert grad[:, :, 0].abs().sum() > 0


def test_coverage_probes_are_the_points_within_one_move():
    config = MecConfig(num_uavs=3, obs_coverage=True, obs_time=True, action_encoding="cartesian")
    probes, pointer = coverage_probes(config), coverage_pointer(config)
    offsets = np.asarray(probes["offsets"])
    assert len(offsets) == 1 + 2 * config.coverage_directions  # the own point, rings 0.5 and 1 of d^max
    assert np.hypot(*offsets.T).max() == pytest.approx(1.0)
    assert probes["features"] == pointer["features"][: len(offsets)]


@pytest.mark.parametrize(
    "probes, message",
    [
        ({"offsets": OFFSETS, "features": [[0]] * 4}, "critic_probes=.* is invalid"),
        ({"offsets": [[0, 0, 0]], "features": [[0]], "bandwidth": 0.2}, r"offsets of shape \(1, 3\) are invalid"),
        ({"offsets": OFFSETS, "features": [[0]] * 3, "bandwidth": 0.2}, r"features of shape \(3, 1\) are invalid"),
        ({"offsets": OFFSETS, "features": [[99]] * 4, "bandwidth": 0.2}, r"allowed integer indices in 0..\d+"),
        ({"offsets": OFFSETS, "features": [[0]] * 4, "bandwidth": 0.0}, "bandwidth=0.0 is invalid"),
    ],
)
def test_bad_probes_are_a_one_line_error(probes, message):
    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=8)
    with pytest.raises(ValueError, match=message):
        MAT("MlpPolicy", env, policy_kwargs={"critic_probes": probes})


def test_preset_with_critic_probes_trains_saves_and_loads(tmp_path):
    spec = get_preset("rl")
    config = MecConfig(num_uavs=2, num_ues=10, **spec.env_kwargs)
    spec_kwargs = spec.mat_kwargs(config)
    spec_kwargs["policy_kwargs"]["critic_probes"] = "coverage"
    from sb3_mat.presets import Preset

    kwargs = Preset.from_dict("probe", {**spec.to_dict(), "policy_kwargs": spec_kwargs["policy_kwargs"]}).mat_kwargs(config)
    assert kwargs["policy_kwargs"]["critic_probes"] == coverage_probes(config)
    env = make_vec_env(1, seed=0, config=config)
    model = MAT("MlpPolicy", env, seed=0, **{**kwargs, "learning_starts": 20, "batch_size": 8, "buffer_size": 500})
    model.learn(80)
    obs = env.reset()
    model.save(tmp_path / "m.zip")
    loaded = MAT.load(tmp_path / "m.zip", env=env)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    assert loaded.critic.probes and loaded.policy.critic_probes == coverage_probes(config)
    for a, b in zip(model.critic.parameters(), loaded.critic.parameters(), strict=True):
        assert th.equal(a, b)
