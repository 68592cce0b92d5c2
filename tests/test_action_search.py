"""MAT(action_search=K): the critic scores K actions per sample in the actor update, the actor is pulled to the best."""

import numpy as np
import pytest
import torch as th

from tests.test_mat import fill, uav_model


def test_candidates_scored_in_one_pass_match_one_by_one():
    model = uav_model(num_uavs=3, action_search=5, policy_kwargs={"net_arch": [16], "n_critics": 2})
    fill(model, 6)
    data = model.replay_buffer.sample(4)
    joint = model._actor_joint_action(data)[0].detach()
    candidates = th.rand(3, 4, 5, 6) * 2 - 1
    scored = model.critic.q1_candidates(data.observations, candidates)
    by_hand = th.stack([model.critic.q1_forward(data.observations, candidates[:, :, k])[..., 0] for k in range(5)], -1)
    th.testing.assert_close(scored, by_hand)
    assert joint.shape == (3, 4, 6)


def test_searched_action_is_the_critics_best_by_hand():
    model = uav_model(num_uavs=3, action_search=7, action_search_sigma=0.4)
    fill(model, 6)
    data = model.replay_buffer.sample(5)
    joint = model._actor_joint_action(data)[0].detach()
    th.manual_seed(3)
    best = model._searched_actions(data, joint)
    # The same draws again, scored one joint action at a time with agent m's own slot replaced.
    th.manual_seed(3)
    noise = th.randn(3, 5, 7, 2) * th.tensor([0.0, 1, 2, 3, 4, 5, 6])[:, None] * (0.4 / 6)
    view = joint.view(3, 5, 3, 2)
    for m in range(3):
        own = view[m, :, m]  # (B, 2)
        candidates = (own[:, None] + noise[m]).clamp(-1, 1)  # (B, K, 2); candidate 0 is the actor's own
        scores = []
        for k in range(7):
            trial = view.clone()
            trial[m, :, m] = candidates[:, k]
            scores.append(model.critic.q1_forward(data.observations, trial.reshape(3, 5, 6))[m, :, 0])
        scores = th.stack(scores, -1)
        index = scores.argmax(-1)
        th.testing.assert_close(best[m], candidates[th.arange(5), index])
        assert (scores.max(-1).values >= scores[:, 0]).all()
    assert (best.abs() <= 1).all()
    # The actor's loss is the squared distance to it, zero gradient where the actor's own action is the best.
    th.manual_seed(3)
    loss = model.actor_loss(data)
    by_hand = ((view[th.arange(3), :, th.arange(3)] - best) ** 2).sum(-1).mean(-1)
    th.testing.assert_close(loss, by_hand)


class TwoBumps(th.nn.Module):
    """A fixed 'critic' of agent 0's own action a: a low bump at (-0.5, 0) and a high one at (0.6, 0)."""

    def q(self, a):
        low = th.exp(-(((a - th.tensor([-0.5, 0.0])) ** 2).sum(-1)) / 0.02)
        high = 2 * th.exp(-(((a - th.tensor([0.6, 0.0])) ** 2).sum(-1)) / 0.02)
        return low + high

    def q1_forward(self, state, joint):
        return self.q(joint.view(*joint.shape[:2], -1, 2)[..., 0, :])[..., None]

    def q1_candidates(self, state, joints):
        return self.q(joints.view(*joints.shape[:3], -1, 2)[..., 0, :])


@pytest.mark.parametrize("search", [0, 32])
def test_search_leaves_a_local_maximum_that_the_gradient_keeps(search):
    """From the low bump, the gradient of Q keeps agent 0's actor there; the search finds the high bump."""
    kwargs = {"action_search": search, "action_search_sigma": 1.0} if search else {}
    model = uav_model(num_uavs=1, actor_learning_rate=3e-3, policy_kwargs={"net_arch": [32]}, **kwargs)
    fill(model, 20)
    data = model.replay_buffer.sample(16)
    obs = data.observations.view(1, 16, -1)
    # Start the actor at the low bump: regress its output onto (-0.5, 0) first.
    start = th.optim.Adam(model.actor.parameters(), lr=1e-2)
    for _ in range(300):
        start.zero_grad()
        ((model.actor(obs) - th.tensor([-0.5, 0.0])) ** 2).mean().backward()
        start.step()
    model.critic = TwoBumps()
    for _ in range(600):
        model._actor_step(model.actor_loss(data), {"actor_loss": []})
    final = model.actor(obs).detach().mean(dim=(0, 1))
    if search:
        assert th.linalg.vector_norm(final - th.tensor([0.6, 0.0])) < 0.1
    else:
        assert th.linalg.vector_norm(final - th.tensor([-0.5, 0.0])) < 0.1


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"action_search": 1}, "action_search=1"),
        ({"action_search": -2}, "action_search=-2"),
        ({"action_search": 2.5}, "action_search=2.5"),
        ({"action_search": 4, "action_search_sigma": 0.0}, "action_search_sigma=0.0"),
        ({"action_search": 4, "action_search_ascent": float("nan")}, "action_search_ascent=nan"),
        ({"action_search": 4, "action_search_ascent": -1.0}, "action_search_ascent=-1.0"),
    ],
)
def test_bad_search_settings(kwargs, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[")):
        uav_model(num_uavs=2, **kwargs)


def test_search_off_is_the_plain_actor_loss():
    plain = uav_model(num_uavs=2, seed=1)
    fill(plain, 6)
    data = plain.replay_buffer.sample(4)
    q = plain.critic.q1_forward(data.observations, plain._actor_joint_action(data)[0])
    th.testing.assert_close(plain.actor_loss(data), -q.mean(dim=(1, 2)))
    assert np.isclose(plain.action_search, 0)
