"""Policies for MAT: decentralized actors and centralized critics, batched over agents.

``M`` agents' networks of one role (actor or critic) are held as one stack of weights of
shape (G, in, out), with ``G = M`` for per-agent networks (the paper) or ``G = 1`` for a
parameter-shared network that is told agents apart by a one-hot agent id in its input.
A forward pass is then one batched matrix product per layer for all agents at once.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_mat.agents import AgentLayout
from sb3_mat.envs.geometry import ACTION_ENCODINGS, encode_moves_t, moves_to_polar_t, polar_to_moves_t, waypoint_moves_t

DEFAULT_NET_ARCH = [256, 256]  # the paper's [400, 300, 200, 200] is in the paper preset


class BatchedMLP(nn.Module):
    """``G`` independent MLPs evaluated together.

    The first layer may take a second input ``side`` (the critic's joint action): it computes
    ``x W_x + side W_side + b``, the same as one layer on ``[x, side]`` (and initialised the same),
    but a gradient asked of ``side`` alone costs only ``side``'s columns.

    :param num_members: G, the number of MLPs.
    :param in_dim: input features of ``x``.
    :param hidden: hidden layer widths.
    :param out_dim: output features.
    :param activation_fn: the hidden activation (in place where it supports it).
    :param squash: apply ``tanh`` to the output.
    :param side_dim: features of the second input of the first layer (0: none).
    :param layer_norm: normalize each hidden layer's pre-activations over its features (layer norm without
        learned scale or shift; Ba et al. 2016), as off-policy critics often are (Ball et al. 2023).
    """

    def __init__(
        self,
        num_members: int,
        in_dim: int,
        hidden: list[int],
        out_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        squash: bool = False,
        side_dim: int = 0,
        layer_norm: bool = False,
    ) -> None:
        super().__init__()
        dims = [in_dim, *hidden, out_dim]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for i, (fan_in, fan_out) in enumerate(itertools.pairwise(dims)):
            # The default init of nn.Linear: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weights and biases,
            # fan_in counting the side input in the first layer.
            bound = 1.0 / math.sqrt(fan_in + (side_dim if i == 0 else 0))
            self.weights.append(nn.Parameter(th.empty(num_members, fan_in, fan_out).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(th.empty(num_members, 1, fan_out).uniform_(-bound, bound)))
            if i == 0 and side_dim:
                self.side_weight = nn.Parameter(th.empty(num_members, side_dim, fan_out).uniform_(-bound, bound))
        self.in_dim = in_dim
        self.side_dim = side_dim
        try:
            self.activation = activation_fn(inplace=True)  # type: ignore[call-arg]
        except TypeError:
            self.activation = activation_fn()
        self.squash = squash
        self.num_members = num_members
        self.layer_norm = layer_norm

    @staticmethod
    def _affine(x: th.Tensor, weight: th.Tensor, bias: th.Tensor | None) -> th.Tensor:
        if weight.shape[0] == x.shape[0]:
            return th.bmm(x, weight) if bias is None else th.baddbmm(bias, x, weight)
        out = th.matmul(x, weight)  # a shared (G = 1) stack broadcasts over the groups
        return out if bias is None else out + bias

    def forward(self, x: th.Tensor, side: th.Tensor | None = None) -> th.Tensor:
        """``x`` (G or any number of groups, B, in) [and ``side`` (.., B, side_dim)] -> (.., B, out)."""
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            if i == 0 and self.side_dim:
                assert side is not None
                x = self._affine(x, weight, bias) + self._affine(side, self.side_weight, None)
            else:
                x = self._affine(x, weight, bias)
            if i < last:
                if self.layer_norm:
                    x = nn.functional.layer_norm(x, x.shape[-1:])
                x = self.activation(x)
        return th.tanh(x) if self.squash else x

    def forward_pre_squash(self, x: th.Tensor, side: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """``(output, output before tanh)``; the second is what a saturation penalty acts on."""
        squash, self.squash = self.squash, False
        try:
            pre = self.forward(x, side)
        finally:
            self.squash = squash
        return (th.tanh(pre) if squash else pre), pre


class MultiAgentActor(nn.Module):
    """Decentralized actors ``pi_m(o_m)``, per-agent or shared.

    :param num_agents: M.
    :param obs_dim: one agent's observation size.
    :param action_dim: one agent's action size.
    :param net_arch: hidden widths.
    :param activation_fn: hidden activation.
    :param shared: one network for all agents, with a one-hot agent id appended to its input.
    :param periodic: the action components that are periodic over [-1, 1] (a heading ``pi (a + 1)``, whose
        -1 and +1 are the same): they are the network's output wrapped into [-1, 1) instead of
        squashed by tanh, so the output can turn past the seam at +-1 (through tanh it cannot, and an
        imitation loss on the wrapped heading error stalls there with the heading up to 30 degrees off).
    :param waypoint_reach: None, or the actor is a waypoint actor for uav_mec_v0: the network outputs the
        point to fly to, ``sigmoid(output)`` in the area's coordinates ``/ L``, and the action is the move
        toward it (at most ``waypoint_reach`` = d^max / L) in the env's encoding, from the agent's own
        position, the observation's first two features (``X / L, Y / L``). A policy that holds its point
        needs no change of output when the UAV is off its path, so imitation errors do not compound.
    :param action_encoding: the env's encoding a waypoint actor emits: ``"polar"`` or ``"cartesian"`` (the move).
    :param waypoint_relative: a waypoint actor's point is ``sigmoid(logit(X / L, Y / L) + output)`` instead of
        ``sigmoid(output)``: an output of 0 hovers, the output says where to go from here (suits egocentric
        observations), and the point stays inside the area with a gradient that never vanishes at a wall.
    """

    agent_ids: th.Tensor
    periodic_mask: th.Tensor
    optimizer: th.optim.Optimizer

    def __init__(
        self,
        num_agents: int,
        obs_dim: int,
        action_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module],
        shared: bool,
        periodic: tuple[int, ...] = (),
        waypoint_reach: float | None = None,
        action_encoding: str = "polar",
        waypoint_relative: bool = False,
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.action_encoding = action_encoding
        self.waypoint_relative = waypoint_relative
        self.shared = shared
        self.periodic = tuple(periodic)
        self.waypoint_reach = waypoint_reach
        self.mlp = BatchedMLP(
            1 if shared else num_agents,
            obs_dim + (num_agents if shared else 0),
            net_arch,
            action_dim,
            activation_fn,
            squash=not self.periodic and waypoint_reach is None,
        )
        self.register_buffer("agent_ids", th.eye(num_agents), persistent=False)
        mask = th.zeros(action_dim, dtype=th.bool)
        mask[list(self.periodic)] = True
        self.register_buffer("periodic_mask", mask, persistent=False)

    def _inputs(self, obs: th.Tensor) -> th.Tensor:
        if self.shared:
            return th.cat((obs, self.agent_ids[:, None, :].expand(-1, obs.shape[1], -1)), dim=-1)
        return obs

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Own observations (M, B, obs_dim), agent-major -> actions (M, B, action_dim) in [-1, 1]."""
        return self.forward_pre_squash(obs)[0]

    def forward_pre_squash(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Actions and their values before tanh, both (M, B, action_dim); the periodic components' values
        are 0 in the second (they saturate nowhere), as are a waypoint actor's."""
        if self.waypoint_reach is not None:
            moves, out = self._waypoint_moves(obs)
            actions = encode_moves_t(moves, self.action_encoding)
            return actions, th.zeros_like(out)
        if not self.periodic:
            return self.mlp.forward_pre_squash(self._inputs(obs))
        out = self.mlp(self._inputs(obs))
        wrapped = th.remainder(out + 1.0, 2.0) - 1.0
        return th.where(self.periodic_mask, wrapped, th.tanh(out)), out.masked_fill(self.periodic_mask, 0.0)

    def _waypoint_moves(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """A waypoint actor's moves (M, B, 2) in units of d^max (at most 1 long) and its raw output."""
        assert self.waypoint_reach is not None
        out = self.mlp(self._inputs(obs))
        position = obs[..., :2]
        if self.waypoint_relative:  # the output shifts the own position in logit space: 0 hovers
            out = out + th.logit(position.clamp(1e-4, 1.0 - 1e-4))
        return waypoint_moves_t(th.sigmoid(out), position, self.waypoint_reach), out

    def moves(self, obs: th.Tensor) -> th.Tensor:
        """The moves (M, B, 2) the actions make, in units of d^max (uav_mec_v0's ``d (cos alpha, sin alpha)``).

        A waypoint actor's are computed without its headings, so a loss on them has no seam or pole."""
        if self.waypoint_reach is not None:
            return self._waypoint_moves(obs)[0]
        return polar_to_moves_t(self(obs))


# the env's torch geometry under the names this module had (sb3_mat.envs.geometry is their home)
actions_to_moves = polar_to_moves_t
moves_to_actions = moves_to_polar_t


class MultiAgentCritic(nn.Module):
    """Centralized critics ``Q_m(s, a)`` on the joint state and joint action, ``n_critics`` per agent.

    :param num_agents: M.
    :param state_dim: the joint state size (M * obs_dim).
    :param joint_action_dim: the joint action size (M * action_dim).
    :param net_arch: hidden widths.
    :param activation_fn: hidden activation.
    :param shared: one network for all agents, with a one-hot agent id appended to its input.
    :param n_critics: critics per agent (2 for the TD3 variant).
    :param layer_norm: layer norm on the hidden layers (:class:`BatchedMLP`).
    """

    agent_ids: th.Tensor
    optimizer: th.optim.Optimizer

    def __init__(
        self,
        num_agents: int,
        state_dim: int,
        joint_action_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module],
        shared: bool,
        n_critics: int = 1,
        layer_norm: bool = False,
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.shared = shared
        in_dim = state_dim + (num_agents if shared else 0)
        groups = 1 if shared else num_agents
        self.q_networks = nn.ModuleList(
            BatchedMLP(groups, in_dim, net_arch, 1, activation_fn, side_dim=joint_action_dim, layer_norm=layer_norm)
            for _ in range(n_critics)
        )
        self.register_buffer("agent_ids", th.eye(num_agents), persistent=False)

    def _state_input(self, state: th.Tensor) -> th.Tensor:
        if self.shared:
            return th.cat((state, self.agent_ids[:, None, :].expand(-1, state.shape[1], -1)), dim=-1)
        return state

    def forward(self, state: th.Tensor, joint_action: th.Tensor) -> tuple[th.Tensor, ...]:
        """``state`` (M, B, state_dim), ``joint_action`` (M, B, joint_action_dim) -> n_critics x (M, B, 1).

        The input of each Q_m is ``[s, a]`` (plus the one-hot id of m when shared).
        """
        x = self._state_input(state)
        return tuple(q(x, joint_action) for q in self.q_networks)

    def q1_forward(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        """The first critic only (for the actor update), (M, B, 1)."""
        return self.q_networks[0](self._state_input(state), joint_action)


class MATPolicy(BasePolicy):
    """Actors, critics and their targets for MAT.

    :param observation_space: one agent's observation space.
    :param action_space: one agent's action space.
    :param lr_schedule: learning-rate schedule (the critic's; MAT sets the actor's).
    :param num_agents: M (MAT fills it in from the env).
    :param net_arch: hidden widths for both, or ``{"pi": [...], "qf": [...]}``; [256, 256] by default (the paper's
        [400, 300, 200, 200] is the ``paper`` preset's).
    :param activation_fn: hidden activation.
    :param share_actor: one parameter-shared actor for all agents.
    :param share_critic: one parameter-shared critic for all agents.
    :param n_critics: critics per agent (1: MADDPG, 2: MATD3).
    :param periodic_actions: indices of the action components that are periodic over [-1, 1] (in
        uav_mec_v0, 0: the heading); the actors wrap them instead of squashing them with tanh. None: all
        squashed (the paper).
    :param waypoint_reach: None (the paper), or the actors are waypoint actors (:class:`MultiAgentActor`)
        that fly toward a point they output, at most ``waypoint_reach`` = d^max / L (0.2 in the paper's
        scenario) a step; the own position is the observation's first two features, as in uav_mec_v0.
    :param action_encoding: the env's ``action_encoding`` that waypoint actors emit their moves in:
        ``"polar"`` (heading, distance) or ``"cartesian"`` (the move itself, in units of d^max).
    :param waypoint_relative: waypoint actors output where to go from the own position (in logit space,
        0 hovers) instead of an absolute point (:class:`MultiAgentActor`).
    :param critic_layer_norm: layer norm on the critics' hidden layers (:class:`BatchedMLP`).
    :param optimizer_class: optimizer.
    :param optimizer_kwargs: its extra arguments.
    """

    actor: MultiAgentActor
    actor_target: MultiAgentActor
    critic: MultiAgentCritic
    critic_target: MultiAgentCritic

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        num_agents: int = 1,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        share_actor: bool = False,
        share_critic: bool = False,
        n_critics: int = 1,
        periodic_actions: list[int] | None = None,
        waypoint_reach: float | None = None,
        action_encoding: str = "polar",
        waypoint_relative: bool = False,
        critic_layer_norm: bool = False,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if optimizer_class is th.optim.Adam and optimizer_kwargs is None:
            optimizer_kwargs = {"fused": True}  # one kernel per step instead of one per tensor op
        super().__init__(
            observation_space,
            action_space,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            squash_output=True,
            normalize_images=False,
        )
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(f"observation_space={observation_space} is not supported by MATPolicy: allowed a flat Box")
        if isinstance(num_agents, bool) or not isinstance(num_agents, int) or num_agents < 1:
            raise ValueError(f"num_agents={num_agents!r} is invalid: allowed an integer >= 1")
        if n_critics < 1:
            raise ValueError(f"n_critics={n_critics!r} is invalid: allowed an integer >= 1")
        action_dim = int(action_space.shape[0])
        periodic = sorted(set(periodic_actions or []))
        if any(isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < action_dim for i in periodic):
            raise ValueError(
                f"periodic_actions={periodic_actions!r} is invalid: allowed indices of the action in 0..{action_dim - 1}"
            )
        if waypoint_reach is not None:
            if isinstance(waypoint_reach, bool) or not isinstance(waypoint_reach, (int, float)) or not 0 < waypoint_reach <= 2:
                raise ValueError(
                    f"waypoint_reach={waypoint_reach!r} is invalid: allowed None or a number in (0, 2] (d^max / L)"
                )
            if action_dim != 2 or periodic:
                raise ValueError(
                    f"waypoint_reach={waypoint_reach!r} needs uav_mec_v0's 2-d action (heading, distance) and no "
                    f"periodic_actions; got an action of size {action_dim} and periodic_actions={periodic_actions!r}"
                )
            waypoint_reach = float(waypoint_reach)
        if action_encoding not in ACTION_ENCODINGS:
            raise ValueError(f"action_encoding={action_encoding!r} is invalid: allowed one of {ACTION_ENCODINGS}")
        if net_arch is None:
            net_arch = DEFAULT_NET_ARCH
        if isinstance(net_arch, dict):
            actor_arch, critic_arch = list(net_arch["pi"]), list(net_arch["qf"])
        else:
            actor_arch = critic_arch = list(net_arch)
        self.num_agents = num_agents
        self.obs_dim = int(observation_space.shape[0])
        self.action_dim = action_dim
        self.net_arch = net_arch
        self.activation_fn = activation_fn
        self.share_actor = share_actor
        self.share_critic = share_critic
        self.n_critics = n_critics
        self.periodic_actions = periodic
        self.waypoint_reach = waypoint_reach
        self.action_encoding = action_encoding
        self.waypoint_relative = bool(waypoint_relative)
        self.critic_layer_norm = bool(critic_layer_norm)
        self._actor_args = (
            num_agents,
            self.obs_dim,
            self.action_dim,
            actor_arch,
            activation_fn,
            share_actor,
            tuple(periodic),
            waypoint_reach,
            action_encoding,
            waypoint_relative,
        )
        self._critic_args = (
            num_agents,
            num_agents * self.obs_dim,
            num_agents * self.action_dim,
            critic_arch,
            activation_fn,
            share_critic,
            n_critics,
            bool(critic_layer_norm),
        )
        self._build(lr_schedule)

    def _build(self, lr_schedule: Schedule) -> None:
        self.actor = MultiAgentActor(*self._actor_args)
        self.actor_target = MultiAgentActor(*self._actor_args)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.actor.optimizer = self.optimizer_class(self.actor.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]
        self.critic = MultiAgentCritic(*self._critic_args)
        self.critic_target = MultiAgentCritic(*self._critic_args)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic.optimizer = self.optimizer_class(self.critic.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]
        self.actor_target.train(False)
        self.critic_target.train(False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            num_agents=self.num_agents,
            net_arch=self.net_arch,
            activation_fn=self.activation_fn,
            share_actor=self.share_actor,
            share_critic=self.share_critic,
            n_critics=self.n_critics,
            periodic_actions=self.periodic_actions,
            waypoint_reach=self.waypoint_reach,
            action_encoding=self.action_encoding,
            waypoint_relative=self.waypoint_relative,
            critic_layer_norm=self.critic_layer_norm,
            optimizer_class=self.optimizer_class,
            optimizer_kwargs=self.optimizer_kwargs,
        )
        return data

    def agent_major(self, obs: th.Tensor) -> th.Tensor:
        """Per-sub-env rows (K * M, d), copy-major as the VecEnv gives them -> (M, K, d)."""
        what = "MAT expects the VecEnv's per-agent observations: the batch has"
        return AgentLayout.of(obs.shape[0], self.num_agents, what=what).agent_major(obs)

    def forward(self, obs: th.Tensor, deterministic: bool = True) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        """Decentralized execution: each agent's actor sees only its own observation. (K * M, obs) -> (K * M, act)."""
        assert isinstance(observation, th.Tensor)
        actions = self.actor(self.agent_major(observation))  # (M, K, act)
        return actions.transpose(0, 1).reshape(-1, self.action_dim)  # back to per-sub-env rows

    def set_training_mode(self, mode: bool) -> None:
        self.actor.train(mode)
        self.critic.train(mode)
        self.training = mode


MlpPolicy = MATPolicy

__all__ = [
    "BatchedMLP",
    "MATPolicy",
    "MlpPolicy",
    "MultiAgentActor",
    "MultiAgentCritic",
    "actions_to_moves",
    "moves_to_actions",
]
