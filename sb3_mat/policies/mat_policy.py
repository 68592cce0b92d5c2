"""MAT's policy: decentralized actors and centralized critics (:mod:`sb3_mat.policies.networks`), batched over agents.

``M`` agents' networks of one role (actor or critic) are held as one stack of weights of
shape (G, in, out), with ``G = M`` for per-agent networks (the paper) or ``G = 1`` for a
parameter-shared network that is told agents apart by a one-hot agent id in its input.
A forward pass is then one batched matrix product per layer for all agents at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_mat.agents import AgentLayout
from sb3_mat.envs.geometry import ACTION_ENCODINGS
from sb3_mat.policies.networks import BatchedMLP, MultiAgentActor, MultiAgentCritic

DEFAULT_NET_ARCH = [256, 256]  # the paper's [400, 300, 200, 200] is in the paper preset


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
    :param pointer: None, or the actors are pointer actors over candidate moves (:class:`MultiAgentActor`): a
        mapping of ``offsets`` (K, 2), ``features`` (K, F) and ``context`` (C,) observation indices; for uav_mec_v0's
        coverage observation, :func:`sb3_mat.envs.uav_mec_v0.coverage_pointer` gives it (the ``rl-pointer`` preset).
    :param critic_layer_norm: layer norm on the critics' hidden layers (:class:`BatchedMLP`).
    :param critic_probes: None, or the critics also see what each agent's move reaches (:class:`MultiAgentCritic`'s
        ``probes``): a mapping of ``offsets`` (K, 2) in units of the longest move, ``features`` (K, F) observation
        indices and ``bandwidth``, h > 0 in the same units; the actions' ``action_encoding`` is the policy's. For
        uav_mec_v0's coverage observation, :func:`sb3_mat.envs.uav_mec_v0.coverage_probes` gives it.
    :param actor_agent_id: a shared actor sees a one-hot agent id beside the observation (True); False: it sees the
        observation alone, so one actor fits any number of agents when the observation's size does not depend on M
        (:func:`transplant_actor`).
    :param set_encoder: None, or the actors see their observation through a permutation-invariant encoder of a set of
        tokens in it (:class:`~sb3_mat.policies.networks.SetEncoder`, DeepSets): a mapping of ``tokens`` (K, F) and
        ``context`` (C,) observation indices, ``hidden`` widths of the token network (default [64, 64]) and an
        optional ``scale`` (F,) of the token features. For uav_mec_v0's ``obs_nearest_ues`` tokens,
        :func:`sb3_mat.envs.uav_mec_v0.nearest_ue_encoder` gives it. The critics see the joint state as it is.
    :param critic_reach: None, or the critics also see what each agent's move reaches among points its observation
        lists (:class:`MultiAgentCritic`'s ``reach``): a mapping of ``offsets`` (K, 2) and ``features`` (K, F)
        observation indices, and ``radius``, ``reach`` and ``softness`` > 0 in the offsets' units; optionally ``weight``
        and ``covered``, the feature columns of each point's f^e weight and of whether another agent covers it (what
        MAT's ``model_gain`` reads). For uav_mec_v0's ``obs_nearest_ues`` tokens,
        :func:`sb3_mat.envs.uav_mec_v0.nearest_ue_reach` gives it.
    :param token_pointer: the actors point at the ``set_encoder``'s tokens (:class:`MultiAgentActor`): each flies toward
        a softmax-weighted mean of the tokens' offsets (their first two scaled features, in units of the longest move)
        and of a learned "here" token, so its move lies among what it sees; needs ``set_encoder``, a 2-d action and no
        ``pointer`` or ``waypoint_reach``. The move is written in ``action_encoding``.
    :param critic_split: each critic is ``V_m(s) + A_m(a, what the moves reach)`` (:class:`MultiAgentCritic`'s
        ``split``): the joint action enters only beside what ``critic_probes`` or ``critic_reach`` (one is needed)
        read where each move ends, not beside the joint state.
    :param optimizer_class: optimizer.
    :param optimizer_kwargs: its extra arguments.
    """

    actor: MultiAgentActor
    actor_target: MultiAgentActor
    actor_average: MultiAgentActor | None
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
        pointer: dict[str, Any] | None = None,
        actor_agent_id: bool = True,
        critic_probes: dict[str, Any] | None = None,
        set_encoder: dict[str, Any] | None = None,
        critic_reach: dict[str, Any] | None = None,
        token_pointer: bool = False,
        critic_split: bool = False,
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
        self.actor_average = None  # MAT(policy_average=...)'s running average of the actor (add_average_actor)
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
        if pointer is not None:
            pointer = _check_pointer(pointer, int(observation_space.shape[0]), action_dim)
            if waypoint_reach is not None or periodic:
                raise ValueError(
                    f"pointer is invalid with waypoint_reach={waypoint_reach!r} or periodic_actions={periodic_actions!r}: "
                    "allowed a pointer actor alone"
                )
        critic_probes = _check_probes(critic_probes, int(observation_space.shape[0]), action_dim)
        set_encoder = _check_set_encoder(set_encoder, int(observation_space.shape[0]), pointer is not None)
        _check_token_pointer(token_pointer, set_encoder, action_dim, waypoint_reach, periodic_actions)
        critic_reach = _check_reach(critic_reach, int(observation_space.shape[0]), action_dim)
        if not isinstance(actor_agent_id, (bool, np.bool_)):
            raise ValueError(f"actor_agent_id={actor_agent_id!r} is invalid: allowed True or False")
        _check_split(critic_split, critic_probes is not None or critic_reach is not None)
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
        self.pointer = pointer
        self.actor_agent_id = bool(actor_agent_id)
        self.critic_probes = critic_probes
        self.set_encoder = set_encoder
        self.critic_reach = critic_reach
        self.token_pointer = bool(token_pointer)
        self.critic_split = bool(critic_split)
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
            pointer,
            self.actor_agent_id,
            set_encoder,
            self.token_pointer,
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
            None if critic_probes is None else {**critic_probes, "action_encoding": action_encoding},
            None if critic_reach is None else {**critic_reach, "action_encoding": action_encoding},
            self.critic_split,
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
            pointer=self.pointer,
            actor_agent_id=self.actor_agent_id,
            critic_probes=self.critic_probes,
            set_encoder=self.set_encoder,
            critic_reach=self.critic_reach,
            token_pointer=self.token_pointer,
            critic_split=self.critic_split,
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

    def add_average_actor(self) -> None:
        """Add ``actor_average``, a copy of the actor that MAT keeps as a running average of its weights
        (``MAT(policy_average=...)``) and that deterministic predictions use; exploration keeps the actor."""
        average = MultiAgentActor(*self._actor_args)
        average.load_state_dict(self.actor.state_dict())
        average.requires_grad_(False)
        average.train(False)
        self.actor_average = average

    def _predict(self, observation: PyTorchObs, deterministic: bool = True) -> th.Tensor:
        """Decentralized execution: each agent's actor sees only its own observation. (K * M, obs) -> (K * M, act).
        Deterministic predictions use ``actor_average`` when there is one."""
        assert isinstance(observation, th.Tensor)
        actor = self.actor_average if deterministic and self.actor_average is not None else self.actor
        actions = actor(self.agent_major(observation))  # (M, K, act)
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
]


def _check_points(name: str, mapping: Any, keys: tuple[str, ...], obs_dim: int, action_dim: int) -> tuple[np.ndarray, ...]:
    """Candidate points around an agent, checked: ``mapping`` (named ``name``) has exactly ``keys``, ``offsets``
    (K, 2) and ``features`` (K, F) indices of the observation (and ``context`` (C,) indices, if a key). Returns the
    offsets, the features and the context (empty without one) as arrays."""
    if not isinstance(mapping, dict) or set(mapping) != set(keys):
        listed = ", ".join(keys[:-1]) + f" and {keys[-1]}"
        raise ValueError(f"{name}={mapping!r} is invalid: allowed None or a mapping with {listed}")
    offsets = np.asarray(mapping["offsets"], dtype=np.float64)
    k = len(offsets)
    if action_dim != 2 or offsets.shape != (k, 2) or k < 1 or not np.isfinite(offsets).all():
        raise ValueError(f"{name} offsets of shape {offsets.shape} are invalid: allowed (K, 2), K >= 1, for a 2-d action")
    indices = {"features": np.asarray(mapping["features"]), "context": np.asarray(mapping.get("context", []), dtype=int)}
    for part, index in indices.items():
        ndim = 2 if part == "features" else 1
        ok = index.ndim == ndim and (ndim == 1 or index.shape[0] == k) and np.issubdtype(index.dtype, np.integer)
        if not ok or (index.size and not ((index >= 0) & (index < obs_dim)).all()):
            raise ValueError(
                f"{name} {part} of shape {index.shape} are invalid: allowed integer indices in 0..{obs_dim - 1}"
                + (f", one row per offset ({k})" if ndim == 2 else "")
            )
    return offsets, indices["features"], indices["context"]


def _check_pointer(pointer: Any, obs_dim: int, action_dim: int) -> dict[str, Any]:
    """A pointer actor's geometry as plain lists, checked: offsets (K, 2), features (K, F) and context (C,)
    indices of the observation."""
    offsets, features, context = _check_points("pointer", pointer, ("offsets", "features", "context"), obs_dim, action_dim)
    return {"offsets": offsets.tolist(), "features": features.tolist(), "context": context.tolist()}


def _check_split(split: Any, reaches: bool) -> None:
    """``critic_split`` needs what the moves reach (``critic_probes`` or ``critic_reach``) for its action stream."""
    if not isinstance(split, (bool, np.bool_)) or (split and not reaches):
        raise ValueError(f"critic_split={split!r} is invalid: allowed False, or True with critic_probes or critic_reach")


def _check_token_pointer(
    token_pointer: Any, set_encoder: dict | None, action_dim: int, waypoint_reach: float | None, periodic: Any
) -> None:
    """``token_pointer`` is a bool, and True only with a set encoder, a 2-d action, no waypoint head nor periodic
    actions."""
    if not isinstance(token_pointer, (bool, np.bool_)):
        raise ValueError(f"token_pointer={token_pointer!r} is invalid: allowed True or False")
    if token_pointer and (set_encoder is None or action_dim != 2 or waypoint_reach is not None or periodic):
        raise ValueError(
            f"token_pointer=True is invalid with set_encoder={'None' if set_encoder is None else 'set'}, an action "
            f"of size {action_dim}, waypoint_reach={waypoint_reach!r} and periodic_actions={periodic!r}: "
            "allowed a set_encoder (the tokens it points at), a 2-d action, no waypoint_reach or periodic actions"
        )


def _check_set_encoder(encoder: Any, obs_dim: int, pointer: bool = False) -> dict[str, Any] | None:
    """A set encoder's mapping as plain lists, checked (None stays None): tokens (K, F) and context (C,) indices of
    the observation, ``hidden`` widths (default [64, 64]) and an optional finite ``scale`` (F,); not with a pointer
    actor."""
    if encoder is None:
        return None
    if pointer:
        raise ValueError("set_encoder is invalid with a pointer actor (pointer): allowed one of the two")
    allowed = {"tokens", "context", "hidden", "scale"}
    if not isinstance(encoder, dict) or not {"tokens", "context"} <= set(encoder) <= allowed:
        raise ValueError(
            f"set_encoder={encoder!r} is invalid: allowed None or a mapping with tokens and context (and hidden, scale)"
        )
    tokens = np.asarray(encoder["tokens"])
    context = np.asarray(encoder["context"], dtype=int).reshape(-1) if len(encoder["context"]) else np.zeros(0, int)
    for part, index, ndim in (("tokens", tokens, 2), ("context", context, 1)):
        ok = index.ndim == ndim and index.shape[0] >= (1 if ndim == 2 else 0) and np.issubdtype(index.dtype, np.integer)
        if not ok or (index.size and not ((index >= 0) & (index < obs_dim)).all()):
            shape = "(K, F), K >= 1," if ndim == 2 else "(C,)"
            raise ValueError(
                f"set_encoder {part} of shape {index.shape} are invalid: allowed {shape} integer indices in 0..{obs_dim - 1}"
            )
    hidden = encoder.get("hidden", [64, 64])
    widths = isinstance(hidden, (list, tuple)) and all(isinstance(h, int) and not isinstance(h, bool) for h in hidden)
    if not (widths and hidden and min(hidden) >= 1):
        raise ValueError(f"set_encoder hidden={hidden!r} is invalid: allowed a non-empty list of widths >= 1")
    checked: dict[str, Any] = {"tokens": tokens.tolist(), "context": context.tolist(), "hidden": list(hidden)}
    if encoder.get("scale") is not None:
        scale = np.asarray(encoder["scale"], dtype=np.float64)
        if scale.shape != (tokens.shape[1],) or not np.isfinite(scale).all():
            raise ValueError(
                f"set_encoder scale of shape {scale.shape} is invalid: allowed {tokens.shape[1]} finite numbers (F)"
            )
        checked["scale"] = scale.tolist()
    return checked


def _check_reach(reach: Any, obs_dim: int, action_dim: int) -> dict[str, Any] | None:
    """The critics' reach over listed points as plain lists, checked (None stays None): offsets (K, 2) and features
    (K, F) indices of the observation, and radius, reach and softness > 0."""
    if reach is None:
        return None
    keys = ("offsets", "features", "radius", "reach", "softness")
    optional = ("weight", "covered")
    if not isinstance(reach, dict) or not set(keys) <= set(reach) <= set(keys + optional):
        raise ValueError(
            f"critic_reach={reach!r} is invalid: allowed None or a mapping with {', '.join(keys)} (and optionally "
            f"{', '.join(optional)})"
        )
    if action_dim != 2:
        raise ValueError(f"critic_reach needs a 2-d action (a move): the action has size {action_dim}")
    offsets, features = np.asarray(reach["offsets"]), np.asarray(reach["features"])
    k = offsets.shape[0] if offsets.ndim == 2 else 0
    for part, index, width in (("offsets", offsets, 2), ("features", features, None)):
        ok = index.ndim == 2 and index.shape[0] == k >= 1 and (width is None or index.shape[1] == width)
        ok = ok and np.issubdtype(index.dtype, np.integer) and bool(((index >= 0) & (index < obs_dim)).all())
        if not ok:
            raise ValueError(
                f"critic_reach {part} of shape {index.shape} are invalid: allowed (K, {width or 'F'}) integer indices in "
                f"0..{obs_dim - 1}, one row per point"
            )
    columns = {}
    for name in optional:
        if name in reach:
            column = reach[name]
            if isinstance(column, bool) or not isinstance(column, (int, np.integer)) or not 0 <= column < features.shape[1]:
                raise ValueError(
                    f"critic_reach {name}={column!r} is invalid: allowed a column of features, an integer in "
                    f"0..{features.shape[1] - 1}"
                )
            columns[name] = int(column)
    return {
        "offsets": offsets.tolist(),
        "features": features.tolist(),
        **{name: _positive(f"critic_reach {name}", reach[name]) for name in keys[2:]},
        **columns,
    }


def _positive(name: str, value: Any) -> float:
    """``value`` as a float, checked finite and > 0 (a one-line error naming ``name`` otherwise)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} is invalid: allowed a finite number > 0")
    return float(value)


def _check_probes(probes: Any, obs_dim: int, action_dim: int) -> dict[str, Any] | None:
    """The critics' probe geometry as plain lists, checked (None stays None): offsets (K, 2), features (K, F) indices
    of the observation, and a bandwidth > 0."""
    if probes is None:
        return None
    offsets, features, _ = _check_points("critic_probes", probes, ("offsets", "features", "bandwidth"), obs_dim, action_dim)
    bandwidth = _positive("critic_probes bandwidth", probes["bandwidth"])
    return {"offsets": offsets.tolist(), "features": features.tolist(), "bandwidth": bandwidth}
