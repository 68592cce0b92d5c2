"""MAT(policy_gradient="joint"): every agent's current action in every critic's input, the gradient reaching every
actor (FACMAC's centralised policy gradient), against MADDPG's per-agent step."""

import pytest
import torch as th

from tests.test_mat import fill, uav_model


def test_joint_actions_are_every_agents_current_action():
    model = uav_model(num_uavs=3, policy_gradient="joint", policy_kwargs={"net_arch": [16], "share_actor": False})
    fill(model, 5)
    data = model.replay_buffer.sample(4)
    joint, pre_squash = model._actor_joint_action(data)
    joint = joint.view(3, 4, 3, 2)
    obs = data.observations.view(3, 4, 3, -1)
    for batch in range(3):
        for agent in range(3):
            every = obs[batch].permute(1, 0, 2)  # (M_agent, B, obs): each agent's own observations in this batch
            th.testing.assert_close(joint[batch, :, agent], model.actor(every)[agent])
    assert pre_squash.shape == (3, 4, 2)
    # Q_0's gradient now reaches every actor, not actor 0 alone.
    q = model.critic.q1_forward(data.observations, joint.reshape(3, 4, 6))[0].sum()
    q.backward()
    grad = model.actor.mlp.weights[0].grad
    assert all(grad[j].abs().sum() > 0 for j in range(3))


class Agree(th.nn.Module):
    """A fixed critic of two agents' x moves: ``-(x_0 - x_1)^2 - 0.1 (x_0 + x_1 - 1)^2 - y_0^2 - y_1^2``."""

    def q1_forward(self, state, joint):
        a = joint.view(*joint.shape[:2], 2, 2)
        x0, x1, y = a[..., 0, 0], a[..., 1, 0], a[..., 1]
        return (-((x0 - x1) ** 2) - 0.1 * (x0 + x1 - 1) ** 2 - (y**2).sum(-1))[..., None]


@pytest.mark.parametrize("gradient", ["per-agent", "joint"])
def test_joint_step_finds_the_coordinated_optimum(gradient):
    """By hand: held to the batch's x_1, agent 0's best x_0 is (1.8 x_1 + 0.2) / 2.2, so on average
    (1.8 mean(x_1) + 0.2) / 2.2, about 0.09 for the buffer's uniform moves; moving together, both go to the joint
    optimum x_0 = x_1 = 0.5."""
    model = uav_model(num_uavs=2, policy_gradient=gradient, actor_learning_rate=1e-2, policy_kwargs={"net_arch": [32]})
    fill(model, 40)
    data = model.replay_buffer.sample(32)
    model.critic = Agree()
    for _ in range(800):
        model._actor_step(model.actor_loss(data), {"actor_loss": []})
    obs = data.observations.view(2, 32, 2, -1)
    x0 = model.actor(obs[:, :, 0])[0, :, 0].detach()
    if gradient == "joint":
        assert (x0 - 0.5).abs().max() < 0.05
    else:
        batch_x1 = data.actions.view(2, 32, 2, 2)[0, :, 1, 0]  # agent 0's batch: agent 1's stored moves
        assert abs(x0.mean() - (1.8 * batch_x1.mean() + 0.2) / 2.2) < 0.05
        assert x0.mean() < 0.3


def test_bad_policy_gradient():
    with pytest.raises(ValueError, match="policy_gradient='central' is invalid"):
        uav_model(num_uavs=2, policy_gradient="central")
