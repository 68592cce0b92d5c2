"""MAT's policy for the UAV scenario: waypoint actors, and critics that see what each UAV's move covers.

:class:`UavPolicy` is :class:`~sb3_mat.policies.MATPolicy` with two pieces that know the scenario's geometry:

* :class:`WaypointActor`: the actor outputs the point to fly to, and the action is the move toward it (at most
  d^max), written in the env's ``action_encoding``; so every point it picks lies in the area, and no move is refused
  at a wall.
* :class:`MoveReach`: each critic also sees, for every agent's move, how many of the UEs its observation lists
  (``obs_nearest_ues`` tokens) the move's end covers and what they hold, smooth in the action.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.type_aliases import Schedule

from sb3_mat.envs.geometry import ACTION_ENCODINGS, decode_moves_t, encode_moves_t, waypoint_moves_t
from sb3_mat.mat.loading import register_policy
from sb3_mat.policies.mat_policy import MATPolicy
from sb3_mat.policies.networks import MultiAgentActor, MultiAgentCritic


class WaypointActor(MultiAgentActor):
    """Waypoint actors for uav_mec_v0: the network outputs the point to fly to, ``sigmoid(output)`` in the area's
    coordinates ``/ L``, and the action is the move toward it, at most ``reach`` = d^max / L a step, in the env's
    encoding, from the agent's own position (the observation's first two features, ``X / L, Y / L``). A policy that
    holds its point needs no change of output when the UAV is off its path, so imitation errors do not compound.

    :param reach: d^max / L.
    :param action_encoding: the env's ``"polar"`` or ``"cartesian"`` encoding of moves.
    :param relative: the point is ``sigmoid(logit(X / L, Y / L) + output)``: an output of 0 hovers, the output says
        where to go from here, and the point stays inside the area with a gradient that never vanishes at a wall.
    See :class:`~sb3_mat.policies.networks.MultiAgentActor` for the other parameters.
    """

    def __init__(self, *args: Any, reach: float, action_encoding: str, relative: bool, **kwargs: Any) -> None:
        kwargs["out_dim"] = 2  # the point to fly to
        super().__init__(*args, **kwargs)
        self.mlp.squash = False
        self.reach, self.action_encoding, self.relative = float(reach), action_encoding, bool(relative)

    def _point_logits(self, obs: th.Tensor) -> th.Tensor:
        out = self.raw(obs).float()
        if self.relative:  # the output shifts the own position in logit space: 0 hovers
            out = out + th.logit(obs[..., :2].float().clamp(1e-4, 1.0 - 1e-4))
        return out

    def moves(self, obs: th.Tensor) -> th.Tensor:
        """The moves (M, B, 2) the actions make, in units of d^max (at most 1 long), computed without headings, so a
        loss on them has no seam or pole."""
        return waypoint_moves_t(th.sigmoid(self._point_logits(obs)), obs[..., :2].float(), self.reach)

    def forward_pre_squash(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """The actions, and how far the point lies beyond one move, ``max(0, |point - position| / reach - 1)`` (then
        0): there the move is a full one whatever the point's distance, so its length gets no gradient, and
        ``action_reg`` pulls the point back within reach (where the move is the same)."""
        point = th.sigmoid(self._point_logits(obs))
        position = obs[..., :2].float()
        actions = encode_moves_t(waypoint_moves_t(point, position, self.reach), self.action_encoding)
        delta = point - position
        excess = th.relu(th.sqrt((delta * delta).sum(dim=-1, keepdim=True) + 1e-12) / self.reach - 1.0)
        return actions, th.cat((excess, th.zeros_like(excess)), dim=-1)


class MoveReach(th.nn.Module):
    """What each agent's move reaches among points its observation lists: for the move ``d`` (in units of d^max),
    ``sum_k sigma((radius - |offset_k - reach d|) / softness) [1, features_k]``, how many points the move's end covers
    and what they hold, smooth in the action; for all M agents, (..., M * (1 + F)).

    :param num_agents: M.
    :param offsets: (K, 2) observation indices of each point's offset from the agent.
    :param features: (K, F) observation indices of what each point holds.
    :param radius: how far a move's end reaches (R^max), in the offsets' units.
    :param reach: the longest move (d^max) in the offsets' units.
    :param softness: the edge's width in the same units.
    :param action_encoding: how the actions write moves.
    """

    reach_offsets: th.Tensor
    reach_features: th.Tensor

    def __init__(
        self, num_agents: int, offsets: Any, features: Any, radius: float, reach: float, softness: float, action_encoding: str
    ) -> None:
        super().__init__()
        self.num_agents = num_agents
        self.register_buffer("reach_offsets", th.as_tensor(offsets, dtype=th.long), persistent=False)
        self.register_buffer("reach_features", th.as_tensor(features, dtype=th.long), persistent=False)
        self.radius, self.reach, self.softness = float(radius), float(reach), float(softness)
        self.action_encoding = action_encoding
        self.out_dim = num_agents * (1 + self.reach_features.shape[1])

    def forward(self, state: th.Tensor, joint_action: th.Tensor) -> th.Tensor:
        """The joint state (..., M * obs) and joint action (..., M * act) -> (..., M * (1 + F))."""
        m = self.num_agents
        obs = state.view(*state.shape[:-1], m, -1)
        moves = decode_moves_t(joint_action.view(*joint_action.shape[:-1], m, -1).float(), self.action_encoding)
        offsets = obs[..., self.reach_offsets].float()  # (..., M, K, 2)
        gap = th.linalg.vector_norm(offsets - self.reach * moves[..., None, :], dim=-1)  # (..., M, K)
        covered = th.sigmoid((self.radius - gap) / self.softness)[..., None]
        features = obs[..., self.reach_features].float()  # (..., M, K, F)
        return th.cat((covered.sum(dim=-2), (covered * features).sum(dim=-2)), dim=-1).flatten(-2)


class UavPolicy(MATPolicy):
    """:class:`~sb3_mat.policies.MATPolicy` for uav_mec_v0 (module docstring). Every argument of MATPolicy, and:

    :param waypoint_reach: None (tanh actors, as the paper), or the actors are :class:`WaypointActor` flying at most
        this far a step, d^max / L (:func:`waypoint_kwargs` gives it for a scenario).
    :param action_encoding: the env's ``action_encoding`` that waypoint actors and the critics' reach read moves in.
    :param waypoint_relative: waypoint actors output where to go from the own position (:class:`WaypointActor`).
    :param critic_reach: None, or the critics also see what each agent's move reaches (:class:`MoveReach`): a mapping
        of ``offsets`` (K, 2) and ``features`` (K, F) observation indices, and ``radius``, ``reach`` and ``softness``
        > 0 in the offsets' units; :func:`sb3_mat.envs.views.nearest_ue_reach` gives it for the ``obs_nearest_ues``
        tokens.
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        *args: Any,
        waypoint_reach: float | None = None,
        action_encoding: str = "polar",
        waypoint_relative: bool = False,
        critic_reach: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        obs_dim, action_dim = int(observation_space.shape[0]), int(action_space.shape[0])
        if waypoint_reach is not None:
            if isinstance(waypoint_reach, bool) or not isinstance(waypoint_reach, (int, float)) or not 0 < waypoint_reach <= 2:
                raise ValueError(
                    f"waypoint_reach={waypoint_reach!r} is invalid: allowed None or a number in (0, 2] (d^max / L)"
                )
            if action_dim != 2:
                raise ValueError(
                    f"waypoint_reach={waypoint_reach!r} needs uav_mec_v0's 2-d action: the action has size {action_dim}"
                )
            waypoint_reach = float(waypoint_reach)
        if action_encoding not in ACTION_ENCODINGS:
            raise ValueError(f"action_encoding={action_encoding!r} is invalid: allowed one of {ACTION_ENCODINGS}")
        self.waypoint_reach, self.action_encoding = waypoint_reach, action_encoding
        self.waypoint_relative = bool(waypoint_relative)
        self.critic_reach = _check_reach(critic_reach, obs_dim, action_dim)
        super().__init__(observation_space, action_space, lr_schedule, *args, **kwargs)

    def make_actor(self) -> MultiAgentActor:
        if self.waypoint_reach is None:
            return super().make_actor()
        return WaypointActor(
            self.num_agents, self.obs_dim, self.action_dim, self.actor_arch, self.activation_fn, self.share_actor,
            self.actor_agent_id, self.set_encoder, reach=self.waypoint_reach, action_encoding=self.action_encoding,
            relative=self.waypoint_relative,
        )  # fmt: skip

    def make_critic(self) -> MultiAgentCritic:
        reach = self.critic_reach
        features = None if reach is None else MoveReach(self.num_agents, action_encoding=self.action_encoding, **reach)
        m = self.num_agents
        return MultiAgentCritic(
            m, m * self.obs_dim, m * self.action_dim, self.critic_arch, self.activation_fn, self.share_critic,
            self.n_critics, self.critic_layer_norm, action_features=features,
        )  # fmt: skip

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            waypoint_reach=self.waypoint_reach,
            action_encoding=self.action_encoding,
            waypoint_relative=self.waypoint_relative,
            critic_reach=self.critic_reach,
        )
        return data


register_policy(UavPolicy)


def _check_reach(reach: Any, obs_dim: int, action_dim: int) -> dict[str, Any] | None:
    """The critics' reach over listed points as plain lists, checked (None stays None): offsets (K, 2) and features
    (K, F) indices of the observation, and radius, reach and softness > 0."""
    if reach is None:
        return None
    keys = ("offsets", "features", "radius", "reach", "softness")
    if isinstance(reach, dict) and set(reach) == {*keys, "weight", "covered"}:
        # sb3_mat 0.8's critics also weighted the reached points (the shipped anym/ runs, policy-only): their actors
        # load as they are, and fresh critics read the features unweighted
        reach = {key: reach[key] for key in keys}
    if not isinstance(reach, dict) or set(reach) != set(keys):
        raise ValueError(f"critic_reach={reach!r} is invalid: allowed None or a mapping with {', '.join(keys)}")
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
    checked: dict[str, Any] = {"offsets": offsets.tolist(), "features": features.tolist()}
    for name in keys[2:]:
        value = reach[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and value > 0):
            raise ValueError(f"critic_reach {name}={value!r} is invalid: allowed a finite number > 0")
        checked[name] = float(value)
    return checked


def waypoint_kwargs(config: Any) -> dict[str, Any]:
    """The ``policy_kwargs`` of a waypoint actor for a scenario (a :class:`~sb3_mat.envs.MecConfig`): its reach
    d^max / L and the env's encoding."""
    return {"waypoint_reach": config.max_flight / config.side_length, "action_encoding": config.action_encoding}


__all__ = ["MoveReach", "UavPolicy", "WaypointActor", "waypoint_kwargs"]
