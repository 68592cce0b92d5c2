"""MAT's policy: decentralized actors and centralized critics (:mod:`sb3_mat.policies.networks`), batched over agents.

``M`` agents' networks of one role (actor or critic) are held as one stack of weights of
shape (G, in, out), with ``G = M`` for per-agent networks (the paper) or ``G = 1`` for a
parameter-shared network that is told agents apart by a one-hot agent id in its input.
A forward pass is then one batched matrix product per layer for all agents at once.

A subclass changes the actors or the critics by overriding :meth:`MATPolicy.make_actor` and
:meth:`MATPolicy.make_critic`, its own keyword arguments recorded by ``_get_constructor_parameters``
(as :class:`sb3_mat.uav.policy.UavPolicy` does for the UAV scenario).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_mat.common.agents import AgentLayout
from sb3_mat.policies.networks import BatchedMLP, MultiAgentActor, MultiAgentCritic, SetEncoder

DEFAULT_NET_ARCH = [256, 256]  # the paper's [400, 300, 200, 200] is in the paper preset


class MATPolicy(BasePolicy):
    """Actors, critics and their targets for MAT.

    :param observation_space: one agent's observation space (a flat Box).
    :param action_space: one agent's action space (a flat Box).
    :param lr_schedule: learning-rate schedule (the critic's; MAT sets the actor's).
    :param num_agents: M (MAT fills it in from the env).
    :param net_arch: hidden widths for both, or ``{"pi": [...], "qf": [...]}``; [256, 256] by default (the paper's
        [400, 300, 200, 200] is the ``paper`` preset's).
    :param activation_fn: hidden activation.
    :param share_actor: one parameter-shared actor per role (``actor_roles``), or for all agents where they have one
        role; ``"all"``: one actor across roles too.
    :param actor_roles: each agent's role index (MAT fills it in from the env's agent names, MPE's ``adversary_0`` /
        ``agent_0``: :func:`sb3_mat.common.evaluation.role_of`); None: one role.
    :param share_critic: one parameter-shared critic for all agents.
    :param n_critics: critics per agent (1: MADDPG, 2: MATD3).
    :param critic_layer_norm: layer norm on the critics' hidden layers (:class:`BatchedMLP`).
    :param actor_agent_id: a shared actor sees a one-hot agent id beside the observation (True); False: it sees the
        observation alone, so one actor fits any number of agents when the observation's size does not depend on M
        (:meth:`sb3_mat.MAT.with_agents`).
    :param set_encoder: None, or the actors see their observation through a permutation-invariant encoder of a set of
        tokens in it (:class:`~sb3_mat.policies.networks.SetEncoder`, DeepSets): a mapping of ``tokens`` (K, F) and
        ``context`` (C,) observation indices, ``hidden`` widths of the token network (default [64, 64]) and an
        optional ``scale`` (F,) of the token features. The critics see the joint state as it is.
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
        share_actor: bool | str = False,
        share_critic: bool = False,
        n_critics: int = 1,
        critic_layer_norm: bool = False,
        actor_agent_id: bool = True,
        set_encoder: dict[str, Any] | None = None,
        actor_roles: list[int] | None = None,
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
        if isinstance(n_critics, bool) or not isinstance(n_critics, int) or n_critics < 1:
            raise ValueError(f"n_critics={n_critics!r} is invalid: allowed an integer >= 1")
        if share_actor == "all":
            share_actor, actor_roles = True, None  # across roles, as asked
        for name, flag in (("share_actor", share_actor), ("share_critic", share_critic), ("actor_agent_id", actor_agent_id),
                           ("critic_layer_norm", critic_layer_norm)):  # fmt: skip
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"{name}={flag!r} is invalid: allowed True or False")
        self.num_agents = num_agents
        self.obs_dim = int(observation_space.shape[0])
        self.action_dim = int(action_space.shape[0])
        self.set_encoder = _check_set_encoder(set_encoder, self.obs_dim)
        if net_arch is None:
            net_arch = DEFAULT_NET_ARCH
        self.net_arch = net_arch
        self.actor_arch, self.critic_arch = _split_arch(net_arch)
        self.activation_fn = activation_fn
        self.share_actor = bool(share_actor)
        if actor_roles is not None and (
            len(actor_roles) != num_agents or sorted(set(actor_roles)) != list(range(len(set(actor_roles))))
        ):
            raise ValueError(
                f"actor_roles={actor_roles!r} is invalid: allowed one role index 0, 1, ... per agent ({num_agents})"
            )
        self.actor_roles = None if actor_roles is None or len(set(actor_roles)) < 2 else [int(r) for r in actor_roles]
        self.share_critic = bool(share_critic)
        self.n_critics = n_critics
        self.critic_layer_norm = bool(critic_layer_norm)
        self.actor_agent_id = bool(actor_agent_id)
        self._build(lr_schedule)

    def make_actor(self) -> MultiAgentActor:
        """A new actor (the actor, its target and its running average are each one of these)."""
        return MultiAgentActor(
            self.num_agents, self.obs_dim, self.action_dim, self.actor_arch, self.activation_fn, self.share_actor,
            self.actor_agent_id, self.set_encoder, roles=self.actor_roles,
        )  # fmt: skip

    def make_critic(self) -> MultiAgentCritic:
        """A new set of critics (the critics and their targets are each one of these)."""
        m = self.num_agents
        return MultiAgentCritic(
            m, m * self.obs_dim, m * self.action_dim, self.critic_arch, self.activation_fn, self.share_critic,
            self.n_critics, self.critic_layer_norm,
        )  # fmt: skip

    def _build(self, lr_schedule: Schedule) -> None:
        self.actor = self.make_actor()
        self.actor_target = self.make_actor()
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.actor.optimizer = self.optimizer_class(self.actor.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]
        self.critic = self.make_critic()
        self.critic_target = self.make_critic()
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
            critic_layer_norm=self.critic_layer_norm,
            actor_agent_id=self.actor_agent_id,
            set_encoder=self.set_encoder,
            actor_roles=self.actor_roles,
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
        average = self.make_actor()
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


def _split_arch(net_arch: Any) -> tuple[list[int], list[int]]:
    """The actors' and the critics' hidden widths from ``net_arch`` (one list for both, or ``pi`` and ``qf``)."""
    if isinstance(net_arch, dict) and set(net_arch) == {"pi", "qf"}:
        parts = [net_arch["pi"], net_arch["qf"]]
    elif isinstance(net_arch, (list, tuple)):
        parts = [net_arch, net_arch]
    else:
        raise ValueError(f"net_arch={net_arch!r} is invalid: allowed a list of widths, or {{'pi': [...], 'qf': [...]}}")
    for part in parts:
        if not (
            isinstance(part, (list, tuple)) and all(isinstance(w, int) and not isinstance(w, bool) and w >= 1 for w in part)
        ):
            raise ValueError(f"net_arch={net_arch!r} is invalid: allowed lists of widths >= 1")
    return list(parts[0]), list(parts[1])


def _check_set_encoder(encoder: Any, obs_dim: int) -> dict[str, Any] | None:
    """A set encoder's mapping as plain lists, checked (None stays None): tokens (K, F) and context (C,) indices of
    the observation, ``hidden`` widths (default [64, 64]) and an optional finite ``scale`` (F,)."""
    if encoder is None:
        return None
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


__all__ = ["BatchedMLP", "MATPolicy", "MlpPolicy", "MultiAgentActor", "MultiAgentCritic", "SetEncoder"]
