"""An independent minimal MADDPG (Lowe et al., 2017): one plain PyTorch network per agent and role, updated agent by
agent. It shares no code with sb3_mat: the equivalence test copies a MAT model's weights into it
(:meth:`MinimalMADDPG.from_mat`), and ``scripts/bench_mpe.py`` trains it from scratch beside MAT."""

from __future__ import annotations

import copy

import torch as th
from torch import nn


def mlp(in_dim: int, hidden: list[int], out_dim: int, squash: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(in_dim, width), nn.ReLU()]
        in_dim = width
    layers.append(nn.Linear(in_dim, out_dim))
    if squash:
        layers.append(nn.Tanh())
    return nn.Sequential(*layers)


class MinimalMADDPG:
    """Actors ``pi_j(o_j)`` in [-1, 1]^act, critics ``Q_j(s, a)`` on the joint state and action, with targets.

    :meth:`update` takes a batch per agent: ``observations`` (M, B, M * obs), ``actions`` (M, B, M * act),
    ``next_observations``, ``rewards`` (M, B, 1) and ``dones`` (M, B, 1).
    """

    def __init__(self, actors: list[nn.Sequential], critics: list[nn.Sequential], gamma: float, tau: float, lr: float):
        self.m, self.gamma, self.tau = len(actors), gamma, tau
        self.actors, self.critics = actors, critics
        self.actor_targets = [copy.deepcopy(n) for n in actors]
        self.critic_targets = [copy.deepcopy(n) for n in critics]
        self.actor_opts = [th.optim.Adam(n.parameters(), lr=lr) for n in actors]
        self.critic_opts = [th.optim.Adam(n.parameters(), lr=lr) for n in critics]

    @classmethod
    def fresh(cls, m: int, obs_dim: int, act_dim: int, hidden: list[int], gamma: float, tau: float, lr: float):
        actors = [mlp(obs_dim, hidden, act_dim, squash=True) for _ in range(m)]
        critics = [mlp(m * (obs_dim + act_dim), hidden, 1, squash=False) for _ in range(m)]
        return cls(actors, critics, gamma, tau, lr)

    @classmethod
    def from_mat(cls, model, gamma: float, tau: float, lr: float):
        """The same networks as a MAT model (per-agent actors, one critic per agent), weights copied."""

        def sequential(weights, biases, member, first=None, squash=False):
            layers: list[nn.Module] = []
            for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
                w = w[member].detach().clone()
                if i == 0 and first is not None:
                    w = th.cat((w, first[member].detach().clone()))  # [state, joint action] in one layer
                linear = nn.Linear(w.shape[0], w.shape[1])
                linear.weight.data.copy_(w.T)
                linear.bias.data.copy_(b[member, 0].detach())
                layers += [linear, nn.ReLU()]
            layers = layers[:-1] + ([nn.Tanh()] if squash else [])
            return nn.Sequential(*layers)

        a, q = model.actor.mlp, model.critic.q_networks[0]
        m = model.num_agents
        actors = [sequential(a.weights, a.biases, j, squash=True) for j in range(m)]
        critics = [sequential(q.weights, q.biases, j, first=q.side_weight) for j in range(m)]
        return cls(actors, critics, gamma, tau, lr)

    def act(self, observations: th.Tensor) -> th.Tensor:
        """Each agent's action for its own observation: (M, B, obs) -> (M, B, act)."""
        with th.no_grad():
            return th.stack([self.actors[j](observations[j]) for j in range(self.m)])

    def update(self, data) -> None:
        m = self.m
        o = data.observations.shape[-1] // m  # one agent's observation size
        act = data.actions.shape[-1] // m
        for i in range(m):  # agent i's critic, on agent i's batch
            s, a, s2 = data.observations[i], data.actions[i], data.next_observations[i]
            with th.no_grad():
                a2 = th.cat([self.actor_targets[j](s2[:, j * o : (j + 1) * o]) for j in range(m)], dim=-1)
                y = data.rewards[i] + self.gamma * (1 - data.dones[i]) * self.critic_targets[i](th.cat((s2, a2), -1))
            loss = ((y - self.critics[i](th.cat((s, a), -1))) ** 2).mean()
            self.critic_opts[i].zero_grad()
            loss.backward()
            self.critic_opts[i].step()
        for i in range(m):  # agent i's actor: its own action from its policy, the others' from the batch
            s, a = data.observations[i], data.actions[i]
            own = self.actors[i](s[:, i * o : (i + 1) * o])
            joint = th.cat((a[:, : i * act], own, a[:, (i + 1) * act :]), dim=-1)
            loss = -self.critics[i](th.cat((s, joint), -1)).mean()
            self.actor_opts[i].zero_grad()
            loss.backward()
            self.actor_opts[i].step()
        with th.no_grad():
            for nets, targets in ((self.actors, self.actor_targets), (self.critics, self.critic_targets)):
                for net, target in zip(nets, targets, strict=True):
                    for p, tp in zip(net.parameters(), target.parameters(), strict=True):
                        tp.mul_(1 - self.tau).add_(self.tau * p)
