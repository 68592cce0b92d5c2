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

from sb3_mat.envs.geometry import decode_moves_t, encode_moves_t, waypoint_moves_t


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
        if self.side_dim:
            assert side is not None
            x = self._affine(x, self.weights[0], self.biases[0]) + self._affine(side, self.side_weight, None)
        else:
            x = self._affine(x, self.weights[0], self.biases[0])
        return self._after_first(x)

    def forward_sides(self, x: th.Tensor, sides: th.Tensor) -> th.Tensor:
        """The network on ``x`` (.., B, in) with each of ``K`` side inputs ``sides`` (.., B, K, side_dim) -> (.., B, K,
        out): the same as :meth:`forward` on ``x`` repeated K times, with ``x``'s share of the first layer computed once."""
        b, k = sides.shape[-3], sides.shape[-2]
        first = self._affine(x, self.weights[0], self.biases[0])  # (.., B, H)
        side = self._affine(sides.reshape(*sides.shape[:-3], b * k, sides.shape[-1]), self.side_weight, None)
        out = self._after_first((first[..., None, :] + side.view(*side.shape[:-2], b, k, -1)).flatten(-3, -2))
        return out.view(*out.shape[:-2], b, k, -1)

    def _after_first(self, x: th.Tensor) -> th.Tensor:
        """The rest of the network from the first layer's affine output."""
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            if i > 0:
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
        return self.embed(obs)[1]

    def embed(self, obs: th.Tensor, tokens: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """Observations (..., obs_dim) -> each token's embedding (..., K, H) and the encoding (..., C + 2 H); ``tokens``
        are :meth:`tokens` of ``obs`` if the caller has them already."""
        lead = obs.shape[:-1]
        tokens = self.tokens(obs) if tokens is None else tokens
        k, f = tokens.shape[-2:]
        embedded = self.activation(self.phi(tokens.reshape(1, -1, f))).reshape(*lead, k, -1)
        pooled = [nn.functional.layer_norm(x, x.shape[-1:]) for x in (embedded.mean(dim=-2), embedded.amax(dim=-2))]
        return embedded, th.cat((obs[..., self.context_index], *pooled), dim=-1)

    def tokens(self, obs: th.Tensor) -> th.Tensor:
        """The tokens' features (..., K, F), scaled."""
        return obs[..., self.token_index] * self.scale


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
    :param pointer: None, or the actor is a pointer actor over ``K`` candidate points: a mapping with ``offsets``
        (K, 2), the points relative to the agent in units of the longest move, ``features`` (K, F), for each point
        the indices of the observation that describe it, and ``context`` (C,), indices every point also sees. One
        small network (``net_arch``) scores each point from its features, its offset and the context; the agent
        flies toward the softmax-weighted mean of the offsets, at most 1 (the longest move), and the move is
        written in ``action_encoding``. The same weights score every point, so the actor ranks points by what
        they hold wherever they lie (attention over candidates, as pointer networks, Vinyals et al. 2015).
    :param agent_id: a shared network sees the one-hot agent id (True); False: the observation alone, so its weights
        do not depend on M.
    :param set_encoder: None, or the network sees the observation through a :class:`SetEncoder` (one for all agents):
        a mapping of ``tokens`` (K, F) and ``context`` (C,) observation indices, ``hidden`` widths and an optional
        ``scale`` (F,). Its weights do not depend on K, and the actions do not change when the tokens are listed in
        another order.
    :param token_pointer: the actor points at the ``set_encoder``'s tokens, whose first two (scaled) features are
        each token's offset from the agent in units of the longest move: one network (``net_arch``) scores each token
        from its embedding and the whole encoding, and a learned "here" token of offset 0; the agent flies toward the
        softmax-weighted mean of the offsets, at most 1 (the longest move), written in ``action_encoding``. Where
        ``pointer``'s candidates are fixed points, these move with what the agent sees (for uav_mec_v0, its nearest
        UEs), so a weighted mean can put the UAV over any group of them.
    """

    agent_ids: th.Tensor
    periodic_mask: th.Tensor
    offsets: th.Tensor
    feature_index: th.Tensor
    context_index: th.Tensor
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
        pointer: dict | None = None,
        agent_id: bool = True,
        set_encoder: dict | None = None,
        token_pointer: bool = False,
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.encoder: SetEncoder | None = None
        if set_encoder is not None:
            self.encoder = SetEncoder(
                set_encoder["tokens"], set_encoder["context"], set_encoder["hidden"], activation_fn, set_encoder.get("scale")
            )
        self.token_pointer = bool(token_pointer)
        side_dim = 0
        if self.token_pointer and (self.encoder is None or pointer is not None or waypoint_reach is not None or periodic):
            raise ValueError("token_pointer needs a set_encoder, and no pointer, waypoint_reach or periodic actions")
        self.agent_id = shared and agent_id
        self.action_encoding = action_encoding
        self.waypoint_relative = waypoint_relative
        self.shared = shared
        self.periodic = tuple(periodic)
        self.waypoint_reach = waypoint_reach
        self.pointer = pointer is not None
        if pointer is not None:
            self.register_buffer("offsets", th.as_tensor(pointer["offsets"], dtype=th.float32), persistent=False)
            self.register_buffer("feature_index", th.as_tensor(pointer["features"], dtype=th.long), persistent=False)
            self.register_buffer("context_index", th.as_tensor(pointer["context"], dtype=th.long), persistent=False)
            in_dim = self.feature_index.shape[1] + 2 + len(self.context_index)
            out_dim = 1
        elif self.token_pointer:
            assert self.encoder is not None
            width = int(set_encoder["hidden"][-1])  # type: ignore[index]
            self.here = nn.Parameter(th.zeros(width))  # the "here" token's embedding: offset 0, a hover
            in_dim, out_dim, side_dim = self.encoder.out_dim, 1, width  # each candidate is a side input
        else:
            in_dim, out_dim = (obs_dim if self.encoder is None else self.encoder.out_dim), action_dim
        self.mlp = BatchedMLP(
            1 if shared else num_agents,
            in_dim + (num_agents if self.agent_id else 0),
            net_arch,
            out_dim,
            activation_fn,
            squash=not self.periodic and waypoint_reach is None and pointer is None and not self.token_pointer,
            side_dim=side_dim,
        )
        self.register_buffer("agent_ids", th.eye(num_agents), persistent=False)
        mask = th.zeros(action_dim, dtype=th.bool)
        mask[list(self.periodic)] = True
        self.register_buffer("periodic_mask", mask, persistent=False)

    def _inputs(self, obs: th.Tensor) -> th.Tensor:
        return self._inputs_of(obs if self.encoder is None else self.encoder(obs))

    def _inputs_of(self, obs: th.Tensor) -> th.Tensor:
        """The network's input from the (encoded) observations: with the agent id, if it sees one."""
        if self.agent_id:
            return th.cat((obs, self.agent_ids[:, None, :].expand(-1, obs.shape[1], -1)), dim=-1)
        return obs

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Own observations (M, B, obs_dim), agent-major -> actions (M, B, action_dim) in [-1, 1]."""
        if self.waypoint_reach is not None and not self.pointer:  # its excess beyond one move is for action_reg only
            return encode_moves_t(self._waypoint_moves(obs)[0], self.action_encoding)
        return self.forward_pre_squash(obs)[0]

    def forward_pre_squash(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Actions and their values before tanh, both (M, B, action_dim); the periodic components' values
        are 0 in the second (they saturate nowhere). A waypoint actor's second output is how far its point lies beyond
        one move, ``max(0, |point - position| / reach - 1)`` (then 0): there the move is a full one whatever the
        point's distance, so its length gets no gradient, and ``action_reg`` pulls the point back within reach (where
        the move is the same)."""
        if self.pointer or self.token_pointer:
            moves = self._pointer_moves(obs)
            return encode_moves_t(moves, self.action_encoding), th.zeros_like(moves)
        if self.waypoint_reach is not None:
            moves, out = self._waypoint_moves(obs)
            actions = encode_moves_t(moves, self.action_encoding)
            delta = th.sigmoid(out) - obs[..., :2]
            excess = th.relu(th.sqrt((delta * delta).sum(dim=-1, keepdim=True) + 1e-12) / self.waypoint_reach - 1.0)
            return actions, th.cat((excess, th.zeros_like(excess)), dim=-1)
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

    def candidate_scores(self, obs: th.Tensor) -> th.Tensor:
        """A pointer actor's score of each candidate, (M, B, K), from own observations (M, B, obs_dim)."""
        m, b, k = obs.shape[0], obs.shape[1], self.offsets.shape[0]
        parts = [
            obs[..., self.feature_index],  # (M, B, K, F)
            self.offsets.expand(m, b, k, 2),
            obs[..., self.context_index][:, :, None, :].expand(m, b, k, -1),
        ]
        if self.agent_id:
            parts.append(self.agent_ids[:, None, None, :].expand(m, b, k, -1))
        x = th.cat(parts, dim=-1)
        return self.mlp(x.reshape(1 if self.shared else m, -1, x.shape[-1])).reshape(m, b, k)

    def token_scores(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """A token pointer's scores (M, B, K + 1), the K tokens' then the "here" token's, and the tokens' offsets
        (M, B, K, 2), from own observations (M, B, obs_dim)."""
        assert self.encoder is not None
        tokens = self.encoder.tokens(obs)  # (M, B, K, F), the offsets first
        embedded, encoding = self.encoder.embed(obs, tokens)  # (M, B, K, H), (M, B, D)
        m, b, k, h = embedded.shape
        candidates = th.cat((embedded, self.here.expand(m, b, 1, h)), dim=-2)
        x = self._inputs_of(encoding)
        groups = 1 if self.shared else m  # the encoding's share of the first layer is computed once per agent
        scores = self.mlp.forward_sides(x.reshape(groups, -1, x.shape[-1]), candidates.reshape(groups, -1, k + 1, h))
        return scores.reshape(m, b, k + 1), tokens[..., :2]

    def _pointer_moves(self, obs: th.Tensor) -> th.Tensor:
        """A pointer actor's moves (M, B, 2): toward the offsets weighted by the softmax of the points' scores, at
        most 1 long."""
        if self.token_pointer:
            scores, offsets = self.token_scores(obs)
            target = (th.softmax(scores, dim=-1)[..., :-1, None] * offsets).sum(dim=-2)  # "here" adds offset 0
        else:
            target = th.softmax(self.candidate_scores(obs), dim=-1) @ self.offsets
        length = th.linalg.vector_norm(target, dim=-1, keepdim=True)
        return target / length.clamp_min(1.0)

    def moves(self, obs: th.Tensor) -> th.Tensor:
        """The moves (M, B, 2) the actions make, in units of d^max (uav_mec_v0's ``d (cos alpha, sin alpha)``).

        A waypoint actor's are computed without its headings, so a loss on them has no seam or pole."""
        if self.pointer or self.token_pointer:
            return self._pointer_moves(obs)
        if self.waypoint_reach is not None:
            return self._waypoint_moves(obs)[0]
        return decode_moves_t(self(obs), self.action_encoding)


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
    :param probes: None, or the critics also see what each agent's move reaches: a mapping of ``offsets`` (K, 2),
        points around an agent in units of its longest move, ``features`` (K, F), for each point the indices of the
        agent's observation that describe it, ``bandwidth`` h, and ``action_encoding``, how actions write moves. For
        each agent's move ``d`` the critic gets the points' features weighted by ``softmax_k(-|offset_k - d|^2 / 2 h^2)``:
        what lies where the move ends, read off the observation and smooth in the action, beside the joint action.
    :param reach: None, or the critics also see what each agent's move reaches among points listed in its observation
        (tokens): a mapping of ``offsets`` (K, 2), the observation indices of each point's offset from the agent,
        ``features`` (K, F) indices of what each point holds, ``radius`` (how far a move's end reaches, in the
        offsets' units), ``reach`` (the longest move in the offsets' units) and ``softness`` (in the same units), and
        ``action_encoding``. For each agent's move ``d`` the critic gets ``sum_k sigma((radius - |offset_k - reach d|)
        / softness) [1, features_k]``: how many points the move's end covers and what they hold, exact where the
        probes interpolate, and smooth in the action.
    :param split: each critic is the sum of two networks, ``Q_m(s, a) = V_m(s) + A_m(a, what the moves reach)``:
        ``V_m`` sees the joint state and no action, ``A_m`` the joint action with what ``probes`` and ``reach`` read
        where each move ends, and nothing else of the state (with ``shared``, the one-hot id of m too). The moves
        are then ranked by egocentric features whatever the layout, and the state's value cannot swamp them
        (the split of dueling networks, Wang et al. 2016, with the action's stream restricted to what moves reach).
    """

    agent_ids: th.Tensor
    offsets: th.Tensor
    feature_index: th.Tensor
    reach_offsets: th.Tensor
    reach_features: th.Tensor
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
        probes: dict | None = None,
        reach: dict | None = None,
        split: bool = False,
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.shared = shared
        self.split = bool(split)
        # how actions write moves, for probes and reach (both carry the policy's action_encoding)
        self.action_encoding = (probes or reach or {}).get("action_encoding", "polar")
        in_dim = state_dim + (num_agents if shared else 0)
        groups = 1 if shared else num_agents
        side_dim = joint_action_dim
        self.probes = probes is not None
        if probes is not None:
            self.register_buffer("offsets", th.as_tensor(probes["offsets"], dtype=th.float32), persistent=False)
            self.register_buffer("feature_index", th.as_tensor(probes["features"], dtype=th.long), persistent=False)
            self.bandwidth = float(probes["bandwidth"])
            side_dim += num_agents * self.feature_index.shape[1]
        self.reach = reach is not None
        if reach is not None:
            self.register_buffer("reach_offsets", th.as_tensor(reach["offsets"], dtype=th.long), persistent=False)
            self.register_buffer("reach_features", th.as_tensor(reach["features"], dtype=th.long), persistent=False)
            self.reach_radius, self.reach_scale = float(reach["radius"]), float(reach["reach"])
            self.reach_softness = float(reach["softness"])
            self.reach_weight, self.reach_covered = reach.get("weight"), reach.get("covered")
            side_dim += num_agents * (1 + self.reach_features.shape[1])
        if self.split:  # V_m(s) in q_networks, A_m(side) in a_networks
            if not (self.probes or self.reach):
                raise ValueError("split=True is invalid without probes or reach: allowed with what the moves reach")
            self.q_networks = nn.ModuleList(
                BatchedMLP(groups, in_dim, net_arch, 1, activation_fn, layer_norm=layer_norm) for _ in range(n_critics)
            )
            a_dim = side_dim + (num_agents if shared else 0)
            self.a_networks = nn.ModuleList(
                BatchedMLP(groups, a_dim, net_arch, 1, activation_fn, layer_norm=layer_norm) for _ in range(n_critics)
            )
        else:
            self.q_networks = nn.ModuleList(
                BatchedMLP(groups, in_dim, net_arch, 1, activation_fn, side_dim=side_dim, layer_norm=layer_norm)
                for _ in range(n_critics)
            )
        self.register_buffer("agent_ids", th.eye(num_agents), persistent=False)

    def reached(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        """With ``probes``: the features (..., M * F) where each agent's move ends, from the joint state (..., M * obs)
        and the joint action (..., M * act); the leading dimensions broadcast."""
        obs, moves = self._per_agent(state, joint_action)
        features = obs[..., self.feature_index]  # (..., M, K, F)
        dist2 = ((moves[..., None, :] - self.offsets) ** 2).sum(dim=-1)  # (..., M, K)
        weights = th.softmax(-dist2 / (2 * self.bandwidth**2), dim=-1)
        return (weights[..., None] * features).sum(dim=-2).flatten(-2)

    def _per_agent(self, state: th.Tensor, joint_action: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Each agent's observation (..., M, obs) and move (..., M, 2) from the joint state and the joint action."""
        m = self.num_agents
        moves = decode_moves_t(joint_action.view(*joint_action.shape[:-1], m, -1), self.action_encoding)
        return state.view(*state.shape[:-1], m, -1), moves

    def reached_points(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        """With ``reach``: for each agent, the points its move's end covers, counted and summed over their features,
        (..., M * (1 + F)), from the joint state (..., M * obs) and the joint action (..., M * act)."""
        obs, moves = self._per_agent(state, joint_action)
        offsets = obs[..., self.reach_offsets]  # (..., M, K, 2)
        features = obs[..., self.reach_features]  # (..., M, K, F)
        gap = th.linalg.vector_norm(offsets - self.reach_scale * moves[..., None, :], dim=-1)  # (..., M, K)
        covered = th.sigmoid((self.reach_radius - gap) / self.reach_softness)[..., None]
        return th.cat((covered.sum(dim=-2), (covered * features).sum(dim=-2)), dim=-1).flatten(-2)

    def reach_gain(self, obs: th.Tensor, moves: th.Tensor, fairness: float) -> th.Tensor:
        """With ``reach`` naming its ``weight`` and ``covered`` columns: what one agent's move gains this slot among the
        points it lists, by the known coverage model rather than a learned value. ``obs`` (..., obs) is the agent's own
        observation, ``moves`` (..., 2) its move in units of the longest; the gain (...) is the mean over the K points
        of ``sigma((radius - |offset_k - reach d|) / softness) (1 - covered_k) (1 + fairness w_k)``: each point the
        move's end covers and no other agent does saves its local energy (the 1) and moves f^e by its weight w_k."""
        if not self.reach or self.reach_weight is None or self.reach_covered is None:
            raise ValueError("reach_gain needs critic_reach with its weight and covered columns")
        offsets = obs[..., self.reach_offsets]  # (..., K, 2)
        features = obs[..., self.reach_features]  # (..., K, F)
        gap = th.linalg.vector_norm(offsets - self.reach_scale * moves[..., None, :], dim=-1)  # (..., K)
        covered = th.sigmoid((self.reach_radius - gap) / self.reach_softness)
        value = (1.0 - features[..., self.reach_covered]) * (1.0 + fairness * features[..., self.reach_weight])
        return (covered * value).mean(dim=-1)

    def _side(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        extra = [self.reached(state, joint_action)] if self.probes else []
        if self.reach:
            extra.append(self.reached_points(state, joint_action))
        if not extra:
            return joint_action
        return th.cat([joint_action, *(p.expand(*joint_action.shape[:-1], -1) for p in extra)], dim=-1)

    def _state_input(self, state: th.Tensor) -> th.Tensor:
        if self.shared:
            return th.cat((state, self.agent_ids[:, None, :].expand(-1, state.shape[1], -1)), dim=-1)
        return state

    def _advantage(self, i: int, side: th.Tensor) -> th.Tensor:
        """With ``split``: critic ``i``'s ``A_m`` on ``side`` (M, B, side_dim) -> (M, B, 1)."""
        if self.shared:
            side = th.cat((side, self.agent_ids[:, None, :].expand(-1, side.shape[1], -1)), dim=-1)
        return self.a_networks[i](side)

    def _q(self, i: int, state: th.Tensor, side: th.Tensor) -> th.Tensor:
        x = self._state_input(state)
        if self.split:
            return self.q_networks[i](x) + self._advantage(i, side)
        return self.q_networks[i](x, side)

    def forward(self, state: th.Tensor, joint_action: th.Tensor) -> tuple[th.Tensor, ...]:
        """``state`` (M, B, state_dim), ``joint_action`` (M, B, joint_action_dim) -> n_critics x (M, B, 1).

        The input of each Q_m is ``[s, a]`` (plus the one-hot id of m when shared); with ``split``, ``s`` goes to
        ``V_m`` and ``a`` with what the moves reach to ``A_m``.
        """
        side = self._side(state, joint_action)
        return tuple(self._q(i, state, side) for i in range(len(self.q_networks)))

    def q1_forward(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        """The first critic only (for the actor update), (M, B, 1)."""
        return self._q(0, state, self._side(state, joint_action))

    def q1_candidates(self, state: th.Tensor, joint_actions: th.Tensor) -> th.Tensor:
        """The first critic on each of ``K`` joint actions per state: ``state`` (M, B, state_dim), ``joint_actions``
        (M, B, K, joint_action_dim) -> (M, B, K); the state's share of the first layer is computed once."""
        side = self._side(state[:, :, None], joint_actions)
        if self.split:
            m, b, k = side.shape[:3]
            advantage = self._advantage(0, side.reshape(m, b * k, -1)).view(m, b, k)
            return self.q_networks[0](self._state_input(state)) + advantage
        first: BatchedMLP = self.q_networks[0]  # type: ignore[assignment]  # ModuleList items are Modules
        return first.forward_sides(self._state_input(state), side)[..., 0]


__all__ = ["BatchedMLP", "MultiAgentActor", "MultiAgentCritic", "SetEncoder"]
