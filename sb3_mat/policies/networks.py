"""The networks of MAT's policy: decentralized actors and centralized critics, batched over agents.

``M`` agents' networks of one role (actor or critic) are held as one stack of weights of
shape (G, in, out), with ``G = M`` for per-agent networks (the paper) or ``G = 1`` for a
parameter-shared network that is told agents apart by a one-hot agent id in its input.
A forward pass is then one batched matrix product per layer for all agents at once.
"""

from __future__ import annotations

import itertools
import math

import torch as th
from torch import nn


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
    :param groups: None, or the member of each input group (length of the input's first dimension): groups that
        name one member share its weights (parameter sharing within a role, not across roles).
    """

    group_index: th.Tensor | None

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
        groups: list[int] | None = None,
    ) -> None:
        super().__init__()
        if groups is not None and sorted(set(groups)) != list(range(num_members)):
            raise ValueError(f"groups={groups!r} is invalid: allowed member indices covering 0..{num_members - 1}")
        index = None if groups is None else th.tensor(groups, dtype=th.long)
        self.register_buffer("group_index", index, persistent=False)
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

    def _affine(self, x: th.Tensor, weight: th.Tensor, bias: th.Tensor | None) -> th.Tensor:
        if self.group_index is not None:  # each group's member: (G, in, out) -> (groups, in, out)
            weight = weight.index_select(0, self.group_index)
            bias = None if bias is None else bias.index_select(0, self.group_index)
        if weight.shape[0] == x.shape[0]:
            return th.bmm(x, weight) if bias is None else th.baddbmm(bias, x, weight)
        out = th.matmul(x, weight)  # a shared (G = 1) stack broadcasts over the groups
        return out if bias is None else out + bias

    def forward(self, x: th.Tensor, side: th.Tensor | None = None) -> th.Tensor:
        """``x`` (G or any number of groups, B, in) [and ``side`` (.., B, side_dim)] -> (.., B, out)."""
        return th.tanh(self.forward_raw(x, side)) if self.squash else self.forward_raw(x, side)

    def forward_raw(self, x: th.Tensor, side: th.Tensor | None = None) -> th.Tensor:
        """The output before the squashing ``tanh`` (the output itself without ``squash``)."""
        x = self._affine(x, self.weights[0], self.biases[0])
        if self.side_dim:
            assert side is not None
            x = x + self._affine(side, self.side_weight, None)
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            if i > 0:
                x = self._affine(x, weight, bias)
            if i < last:
                if self.layer_norm:
                    x = nn.functional.layer_norm(x, x.shape[-1:])
                x = self.activation(x)
        return x


class SetEncoder(nn.Module):
    """A permutation-invariant encoder of a set of tokens in a flat observation (DeepSets, Zaheer et al. 2017).

    The observation holds ``K`` tokens of ``F`` features each at the indices ``tokens`` (K, F), and a context at the
    indices ``context`` (C,). One network ``phi`` (``hidden`` widths, the activation after every layer) embeds each
    token, scaled feature by feature by ``scale`` (F,); the embeddings are pooled by their mean and their maximum
    over the tokens, and each pooled vector is layer-normalized over its features (without learned scale or shift: its
    size stays that of the context's however large the embeddings grow, so the actor's output does not run into the
    flat tail of its squashing). The encoding is ``[context, mean, max]``, of size ``C + 2 hidden[-1]``: the same
    whatever the tokens' order, and the same weights whatever K.

    :param tokens: (K, F) observation indices, one row per token.
    :param context: (C,) observation indices passed through as they are.
    :param hidden: the widths of ``phi``'s layers (at least one).
    :param activation_fn: the activation after each of ``phi``'s layers.
    :param scale: (F,) factors of the token features (None: 1).
    """

    token_index: th.Tensor
    context_index: th.Tensor
    scale: th.Tensor

    def __init__(
        self,
        tokens: list[list[int]],
        context: list[int],
        hidden: list[int],
        activation_fn: type[nn.Module] = nn.ReLU,
        scale: list[float] | None = None,
    ) -> None:
        super().__init__()
        self.register_buffer("token_index", th.as_tensor(tokens, dtype=th.long), persistent=False)
        self.register_buffer("context_index", th.as_tensor(context, dtype=th.long).reshape(-1), persistent=False)
        features = self.token_index.shape[1]
        factors = th.ones(features) if scale is None else th.as_tensor(scale, dtype=th.float32)
        self.register_buffer("scale", factors, persistent=False)
        self.phi = BatchedMLP(1, features, list(hidden[:-1]), hidden[-1], activation_fn)
        self.activation = self.phi.activation
        self.out_dim = len(self.context_index) + 2 * hidden[-1]

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Observations (..., obs_dim) -> encodings (..., C + 2 H)."""
        lead = obs.shape[:-1]
        tokens = obs[..., self.token_index] * self.scale  # (..., K, F)
        k, f = tokens.shape[-2:]
        embedded = self.activation(self.phi(tokens.reshape(1, -1, f))).reshape(*lead, k, -1)
        pooled = [nn.functional.layer_norm(x, x.shape[-1:]) for x in (embedded.mean(dim=-2), embedded.amax(dim=-2))]
        return th.cat((obs[..., self.context_index].to(pooled[0].dtype), *pooled), dim=-1)


class MultiAgentActor(nn.Module):
    """Decentralized actors ``pi_m(o_m)``, per-agent or shared: an MLP whose output is squashed by ``tanh``.

    A subclass changes what the network's output means by overriding :meth:`forward_pre_squash` (the
    application's waypoint actors, :class:`sb3_mat.uav.policy.WaypointActor`, fly toward the point it names).

    :param num_agents: M.
    :param obs_dim: one agent's observation size.
    :param action_dim: one agent's action size.
    :param net_arch: hidden widths.
    :param activation_fn: hidden activation.
    :param shared: one network for all agents.
    :param agent_id: a shared network sees the one-hot agent id (True); False: the observation alone, so its weights
        do not depend on M.
    :param set_encoder: None, or the network sees the observation through a :class:`SetEncoder` (one for all agents):
        a mapping of ``tokens`` (K, F) and ``context`` (C,) observation indices, ``hidden`` widths and an optional
        ``scale`` (F,). Its weights do not depend on K, and the actions do not change when the tokens are listed in
        another order.
    :param out_dim: the network's output size (None: ``action_dim``).
    :param roles: with ``shared``, each agent's role index: one network per role, shared by that role's agents
        (None: one network for all).
    """

    agent_ids: th.Tensor
    optimizer: th.optim.Optimizer

    def __init__(
        self,
        num_agents: int,
        obs_dim: int,
        action_dim: int,
        net_arch: list[int],
        activation_fn: type[nn.Module],
        shared: bool,
        agent_id: bool = True,
        set_encoder: dict | None = None,
        out_dim: int | None = None,
        roles: list[int] | None = None,
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.shared = shared
        self.agent_id = shared and agent_id
        self.action_dim = action_dim
        self.encoder: SetEncoder | None = None
        if set_encoder is not None:
            self.encoder = SetEncoder(
                set_encoder["tokens"], set_encoder["context"], set_encoder["hidden"], activation_fn, set_encoder.get("scale")
            )
        in_dim = obs_dim if self.encoder is None else self.encoder.out_dim
        grouped = shared and roles is not None and len(set(roles)) > 1
        self.mlp = BatchedMLP(
            (len(set(roles)) if grouped else 1) if shared else num_agents,  # type: ignore[arg-type]
            in_dim + (num_agents if self.agent_id else 0),
            net_arch,
            action_dim if out_dim is None else out_dim,
            activation_fn,
            squash=True,
            groups=roles if grouped else None,
        )
        self.register_buffer("agent_ids", th.eye(num_agents), persistent=False)

    def features(self, obs: th.Tensor) -> th.Tensor:
        """The network's input from own observations (M, B, obs_dim): encoded, with the agent id if it sees one."""
        x = obs if self.encoder is None else self.encoder(obs)
        if self.agent_id:
            return th.cat((x, self.agent_ids[:, None, :].expand(-1, x.shape[1], -1).to(x.dtype)), dim=-1)
        return x

    def raw(self, obs: th.Tensor) -> th.Tensor:
        """The network's output before squashing, (M, B, out_dim)."""
        return self.mlp.forward_raw(self.features(obs))

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Own observations (M, B, obs_dim), agent-major -> actions (M, B, action_dim) in [-1, 1]."""
        return self.forward_pre_squash(obs)[0]

    def forward_pre_squash(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Actions (M, B, action_dim) and what a saturation penalty (MAT's ``action_reg``) acts on, here the values
        before ``tanh``."""
        pre = self.raw(obs)
        return th.tanh(pre), pre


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
    :param action_features: None, or a module ``f(state, joint_action) -> (..., F)`` whose output each critic sees
        beside the joint action (with an ``out_dim`` attribute, F): what the application knows of what an action does
        (:class:`sb3_mat.uav.policy.MoveReach`, what each UAV's move covers). It is evaluated in the same forward
        pass, so the actors' gradient flows through it.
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
        action_features: nn.Module | None = None,
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.shared = shared
        self.action_features = action_features
        in_dim = state_dim + (num_agents if shared else 0)
        side_dim = joint_action_dim + (0 if action_features is None else int(action_features.out_dim))  # type: ignore[arg-type]  # a module attribute
        groups = 1 if shared else num_agents
        self.q_networks = nn.ModuleList(
            BatchedMLP(groups, in_dim, net_arch, 1, activation_fn, side_dim=side_dim, layer_norm=layer_norm)
            for _ in range(n_critics)
        )
        self.register_buffer("agent_ids", th.eye(num_agents), persistent=False)

    def _side(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        if self.action_features is None:
            return joint_action
        extra = self.action_features(state, joint_action)
        return th.cat((joint_action, extra.to(joint_action.dtype)), dim=-1)

    def _state_input(self, state: th.Tensor) -> th.Tensor:
        if self.shared:
            ids = self.agent_ids[:, None, :].expand(-1, state.shape[1], -1)
            return th.cat((state, ids.to(state.dtype)), dim=-1)
        return state

    def forward(self, state: th.Tensor, joint_action: th.Tensor) -> tuple[th.Tensor, ...]:
        """``state`` (M, B, state_dim), ``joint_action`` (M, B, joint_action_dim) -> n_critics x (M, B, 1).

        The input of each Q_m is ``[s, a]`` (plus the one-hot id of m when shared, and the action features)."""
        x, side = self._state_input(state), self._side(state, joint_action)
        return tuple(q(x, side) for q in self.q_networks)

    def q1_forward(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        """The first critic only (for the actor update), (M, B, 1)."""
        return self.q_networks[0](self._state_input(state), self._side(state, joint_action))


__all__ = ["BatchedMLP", "MultiAgentActor", "MultiAgentCritic", "SetEncoder"]
