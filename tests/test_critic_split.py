"""Split critics (``policy_kwargs`` ``critic_split``): ``Q_m(s, a) = V_m(s) + A_m(a, what the moves reach)``, so how a
critic ranks two joint actions does not depend on the state beyond what the moves reach."""

import numpy as np
import pytest
import torch as th
from torch import nn

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.policies.networks import MultiAgentCritic

# two agents whose observations (6 numbers each) list one point: its offset (indices 2, 3) and one feature (4);
# indices 0, 1 and 5 are read by no move
REACH = {"offsets": [[2, 3]], "features": [[4]], "radius": 0.2, "reach": 0.2, "softness": 0.05,
         "action_encoding": "cartesian"}  # fmt: skip


def _critic(split: bool, shared: bool = False) -> MultiAgentCritic:
    th.manual_seed(0)
    return MultiAgentCritic(2, 12, 4, [16], nn.ReLU, shared=shared, n_critics=2, reach=REACH, split=split)


@pytest.mark.parametrize("shared", [False, True])
def test_the_ranking_of_two_actions_ignores_what_no_move_reaches(shared):
    one = th.tensor([0.3, 0.1, 0.05, -0.1, 2.0, 0.7, 0.6, 0.5, 0.0, 0.15, 1.0, -0.4])
    other = one.clone()
    other[[0, 1, 5, 6, 7, 11]] = th.tensor([0.9, 0.8, -2.0, 0.1, 0.2, 3.0])  # what the moves do not read
    states = th.stack([one, other])[None].expand(2, -1, -1)  # (M, B, state)
    first, second = th.tensor([0.2, -0.4, 0.0, 0.6]), th.tensor([-0.5, 0.1, 0.3, 0.3])
    for split in (True, False):
        critic = _critic(split, shared)
        for q in critic(states, first.expand(2, 2, -1)), critic(states, second.expand(2, 2, -1)):
            assert q[0].shape == (2, 2, 1)
        gaps = [
            (a - b)[:, :, 0]
            for a, b in zip(critic(states, first.expand(2, 2, -1)), critic(states, second.expand(2, 2, -1)), strict=True)
        ]
        for gap in gaps:  # per critic: the gap of the first state against that of the second, for each agent
            if split:
                th.testing.assert_close(gap[:, 0], gap[:, 1])
                assert float(gap.detach().abs().min()) > 0  # the actions are told apart
            else:
                assert not th.allclose(gap[:, 0], gap[:, 1])  # the plain critic reads the whole state


def test_split_candidates_are_the_critic_on_each():
    critic = _critic(True)
    g = th.Generator().manual_seed(1)
    state = th.rand(2, 3, 12, generator=g)
    joints = th.rand(2, 3, 5, 4, generator=g) * 2 - 1
    got = critic.q1_candidates(state, joints)
    for k in range(5):
        th.testing.assert_close(got[:, :, k], critic.q1_forward(state, joints[:, :, k])[..., 0])


def test_split_needs_what_the_moves_reach():
    with pytest.raises(ValueError, match="split=True is invalid without probes or reach"):
        MultiAgentCritic(2, 12, 4, [16], nn.ReLU, shared=False, split=True)
    env = make_vec_env(1, seed=0, num_uavs=2)
    with pytest.raises(ValueError, match="critic_split=True is invalid: allowed False, or True with critic_probes or"):
        MAT("MlpPolicy", env, policy_kwargs={"critic_split": True})


def test_a_split_critic_learns_and_round_trips(tmp_path):
    config = MecConfig(num_uavs=2, num_ues=10, obs_nearest_ues=4, obs_coverage=True, action_encoding="cartesian")
    env = make_vec_env(1, seed=0, config=config)
    kwargs = {"critic_reach": uav_mec_v0.nearest_ue_reach(config), "critic_split": True, "net_arch": [16]}
    model = MAT("MlpPolicy", env, seed=0, learning_starts=20, batch_size=16, buffer_size=500, policy_kwargs=kwargs)
    before = [p.detach().clone() for p in model.critic.a_networks.parameters()]
    model.learn(80)
    assert any(not th.equal(a, b) for a, b in zip(before, model.critic.a_networks.parameters(), strict=True))
    model.save(tmp_path / "m.zip")
    loaded = MAT.load(tmp_path / "m.zip", env=env)
    assert loaded.policy.critic_split and loaded.critic.split
    obs = env.reset()
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    state = th.as_tensor(obs, dtype=th.float32).reshape(1, 1, -1).expand(2, -1, -1)
    joint = th.zeros(2, 1, 4)
    th.testing.assert_close(model.critic.q1_forward(state, joint), loaded.critic.q1_forward(state, joint))
