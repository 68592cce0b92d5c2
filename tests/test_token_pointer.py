"""Token pointer actors (``policy_kwargs`` ``token_pointer``): moves toward a weighted mean of the UE tokens' offsets."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.envs.uav_mec_v0 import nearest_ue_encoder
from sb3_mat.policies import MATPolicy
from sb3_mat.policies.networks import MultiAgentActor

VIEW = {
    "obs_coverage": True, "obs_time": True, "obs_served": False, "obs_others": "probes", "action_encoding": "cartesian",
}  # fmt: skip
# three tokens of three features (offset x, offset y, a feature) at observation indices 0..8, a context at 9
ENCODER = {"tokens": [[0, 1, 2], [3, 4, 5], [6, 7, 8]], "context": [9], "hidden": [8, 4], "scale": [2.0, 2.0, 1.0]}


def _actor(shared: bool = True) -> MultiAgentActor:
    th.manual_seed(0)
    return MultiAgentActor(
        2, 10, 2, [16], th.nn.ReLU, shared, action_encoding="cartesian", set_encoder=ENCODER, token_pointer=True
    )


def test_moves_are_the_softmax_mean_of_the_scaled_offsets_with_here_at_zero():
    actor = _actor()
    with th.no_grad():
        actor.here.normal_()  # a "here" token unlike the others
    obs = th.randn(2, 6, 10)
    scores, offsets = actor.token_scores(obs)
    assert scores.shape == (2, 6, 4) and offsets.shape == (2, 6, 3, 2)
    # by hand: token k's offset is 2 * obs[3k : 3k + 2]; "here" (the 4th candidate) weighs offset 0
    expected_offsets = th.stack([2 * obs[..., 3 * k : 3 * k + 2] for k in range(3)], dim=-2)
    th.testing.assert_close(offsets, expected_offsets)
    weights = th.softmax(scores, dim=-1)
    target = sum(weights[..., k, None] * expected_offsets[..., k, :] for k in range(3))
    norm = target.norm(dim=-1, keepdim=True)
    expected = th.where(norm > 1, target / norm, target)
    th.testing.assert_close(actor.moves(obs), expected)
    th.testing.assert_close(actor(obs), expected)  # cartesian: the action is the move
    assert (actor(obs).norm(dim=-1) <= 1 + 1e-6).all()
    assert (norm > 1).any() and (norm < 1).any()  # the draw covers both branches


def test_each_score_is_one_network_on_the_candidate_and_the_whole_encoding():
    actor = _actor(shared=False)  # one network per agent
    with th.no_grad():
        actor.here.normal_()
        obs = th.randn(2, 3, 10)
        scores, _ = actor.token_scores(obs)
        embedded, encoding = actor.encoder.embed(obs)  # (M, B, K, H), (M, B, 1 + 2 H)
        candidates = th.cat((embedded, actor.here.expand(2, 3, 1, 4)), dim=-2)
        mlp = actor.mlp  # net_arch [16]: relu([encoding, candidate] W0 + b0) W1 + b1, W0 = [W_enc; W_side]
        for m in range(2):
            w0 = th.cat((mlp.weights[0][m], mlp.side_weight[m]))
            x = th.cat((encoding[m, :, None, :].expand(-1, 4, -1), candidates[m]), dim=-1)
            expected = (th.relu(x @ w0 + mlp.biases[0][m]) @ mlp.weights[1][m] + mlp.biases[1][m])[..., 0]
            th.testing.assert_close(scores[m], expected)


def test_the_move_does_not_depend_on_the_tokens_order_and_scores_follow_them():
    actor = _actor()
    obs = th.randn(2, 5, 10)
    permuted = obs.clone()
    permuted[..., :9] = obs[..., [6, 7, 8, 0, 1, 2, 3, 4, 5]]  # token 2 first, then 0, then 1
    with th.no_grad():
        th.testing.assert_close(actor(permuted), actor(obs))
        scores, _ = actor.token_scores(obs)
        shuffled, _ = actor.token_scores(permuted)
    th.testing.assert_close(shuffled, scores[..., [2, 0, 1, 3]])


def test_gradients_reach_the_scorer_the_encoder_the_here_token_and_the_offsets():
    actor = _actor(shared=False)
    obs = th.randn(2, 4, 10, requires_grad=True)
    actor(obs)[..., 0].sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in actor.parameters())
    assert obs.grad is not None and obs.grad[..., [0, 3, 6]].abs().min() > 0  # each token's x offset moves the move


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"token_pointer": True}, "allowed a set_encoder"),
        ({"token_pointer": "yes", "set_encoder": ENCODER}, "token_pointer='yes' is invalid: allowed True or False"),
        ({"token_pointer": True, "set_encoder": ENCODER, "waypoint_reach": 0.2}, "waypoint_reach=0.2"),
    ],
)
def test_bad_token_pointer_is_a_one_line_error(kwargs, message):
    box = spaces.Box(-1, 1, (10,))
    with pytest.raises(ValueError, match=message) as info:
        MATPolicy(box, spaces.Box(-1, 1, (2,)), lambda _: 1e-3, num_agents=2, **kwargs)
    assert "\n" not in str(info.value)


def test_a_token_pointer_on_the_nearest_ues_flies_among_them_learns_and_round_trips(tmp_path):
    config = MecConfig(num_uavs=3, ue_layout="random", obs_nearest_ues=8, **VIEW)
    env = make_vec_env(1, seed=0, config=config)
    kwargs = {"net_arch": [32], "share_actor": True, "actor_agent_id": False, "set_encoder": nearest_ue_encoder(config),
              "token_pointer": True, "action_encoding": "cartesian"}  # fmt: skip
    model = MAT("MlpPolicy", env, seed=0, learning_starts=20, batch_size=16, buffer_size=500, policy_kwargs=kwargs)
    before = [p.detach().clone() for p in model.policy.actor.parameters()]
    model.learn(120)
    assert all(not th.equal(b, p) for b, p in zip(before, model.policy.actor.parameters(), strict=True))
    # each move ends inside the hull of the own position and the 8 nearest UEs: the offsets of the observation,
    # here in metres from the env's own positions
    raw = uav_mec_v0.parallel_env(config=config)
    o, _ = raw.reset(seed=3)
    obs = np.stack([o[a] for a in raw.agents])
    moves = model.predict(obs, deterministic=True)[0] * config.max_flight  # cartesian: the move in units of d^max
    nearest = raw._nearest_ues().reshape(3, 8, 5)[..., :2] * config.side_length  # (M, K, 2) offsets in metres
    for m in range(3):
        lo, hi = np.minimum(nearest[m].min(0), 0), np.maximum(nearest[m].max(0), 0)
        assert (moves[m] >= lo - 1e-4).all() and (moves[m] <= hi + 1e-4).all()
    path = tmp_path / "m.zip"
    model.save(path)
    loaded = MAT.load(path, env=env)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    assert loaded.policy.token_pointer and loaded.policy.actor.token_pointer
