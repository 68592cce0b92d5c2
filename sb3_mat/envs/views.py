"""What MAT's UAV policy reads in ``uav_mec_v0``'s observation, for a scenario: where the ``obs_nearest_ues`` tokens
lie (the actors' set encoder, the critics' reach), and the known coverage model's gain of a move among them (what the
flight-time refinement, :class:`sb3_mat.uav.refine.CoverageRefined`, scores)."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from sb3_mat.envs import geometry, uav_mec_v0
from sb3_mat.envs.config import MecConfig


def _seen_index(env: uav_mec_v0.raw_env) -> dict[int, int]:
    """Each index of the kernels' full observation that the agents see -> its index in what they see."""
    visible = np.arange(env.obs_dim) if env._view is None else env._view
    return {int(full): i for i, full in enumerate(visible)}


def nearest_ue_encoder(config: MecConfig, hidden: tuple[int, ...] = (64, 64)) -> dict[str, Any]:
    """The ``set_encoder`` of MAT's actors (:class:`~sb3_mat.policies.MATPolicy`) over the ``obs_nearest_ues`` tokens:
    each of the K nearest UEs is one token of its 5 features, every other entry of the observation is the context,
    and the offsets are scaled to units of d^max; indices into the observation the scenario's view gives."""
    if not config.obs_nearest_ues:
        raise ValueError("nearest_ue_encoder needs UE tokens: obs_nearest_ues=0 is invalid: allowed an integer >= 1")
    env = uav_mec_v0.raw_env(config=config, backend="numpy")
    where = _seen_index(env)
    first = env._nearest_start
    tokens = first + np.arange(config.obs_nearest_ues * uav_mec_v0.NEAREST_FEATURES).reshape(-1, uav_mec_v0.NEAREST_FEATURES)
    reach = config.side_length / config.max_flight  # offsets / L -> offsets / d^max
    return {
        "tokens": [[where[int(i)] for i in row] for row in tokens],
        "context": [seen for full, seen in where.items() if full < first],
        "hidden": list(hidden),
        "scale": [reach, reach, 1.0, 1.0, 1.0],
    }


def nearest_ue_reach(config: MecConfig, softness: float = 2.0) -> dict[str, Any]:
    """The ``critic_reach`` of MAT's critics (:class:`~sb3_mat.policies.MATPolicy`) over the ``obs_nearest_ues``
    tokens: each token's offset, its ``S_n / T``, f^e weight and covered-by-another flag as its features, R^max and
    d^max in units of L, and the edge's ``softness`` (metres) in the same units: the critic sees how many of the K
    nearest UEs each move's end covers, and what they hold (:class:`sb3_mat.uav.policy.MoveReach`)."""
    encoder = nearest_ue_encoder(config)
    tokens = np.asarray(encoder["tokens"])
    return {
        "offsets": tokens[:, :2].tolist(),
        "features": tokens[:, 2:].tolist(),
        "radius": config.coverage_radius / config.side_length,
        "reach": config.max_flight / config.side_length,
        "softness": softness / config.side_length,
    }


@functools.lru_cache(maxsize=16)
def token_columns(config: MecConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the UE tokens' offsets (K, 2), f^e weights (K,) and covered-by-another flags (K,) lie in the observation
    the scenario's view gives: once per scenario (finding them builds an env)."""
    tokens = np.asarray(nearest_ue_encoder(config)["tokens"])  # per token: offset (2), S_n / T, w_n, covered
    columns = tokens[:, :2], tokens[:, 3], tokens[:, 4]
    for array in columns:
        array.setflags(write=False)  # shared by every caller of the cache
    return columns


def coverage_gain(
    config: MecConfig,
    obs: np.ndarray,
    actions: np.ndarray,
    fairness: float = 3.0,
    softness: float = 2.0,
    overlap: float = 0.0,
    share: np.ndarray | None = None,
) -> np.ndarray:
    """What the known coverage model says one UAV's moves gain this slot among the UEs its observation lists
    (``obs_nearest_ues`` tokens), from its observation ``obs`` alone: for each action of ``actions`` (..., 2), in the
    config's ``action_encoding``, the mean over the K tokens of ``sigma((R^max - |u_k - e|) / softness) (1 - covered_k)
    (1 + fairness w_k)``, with ``e`` the move's end, ``u_k`` the token's UE, ``covered_k`` whether another UAV covers it
    now and ``w_k`` its f^e weight: each UE the move covers and no other UAV does saves its local energy (the 1) and
    moves f^e by its weight. ``overlap`` in [0, 1] is what a UE another UAV covers now counts for instead of 0, its
    ``1 - covered_k`` becoming ``1 - (1 - overlap) covered_k``: that UAV moves too, and may leave it. ``softness`` is in
    metres; 0 is the hard edge ``|u_k - e| <= R^max``, the env's own coverage rule, for a search (a softness > 0 gives
    the edge a slope, for a gradient). ``share`` (K,), if given, is what each token counts for in place of
    ``1 - (1 - overlap) covered_k`` (e.g. 0 for a UE another UAV will cover: ``CoverageRefined(coordination="common")``).
    """
    if not config.obs_nearest_ues:
        raise ValueError("coverage_gain needs UE tokens: obs_nearest_ues=0 is invalid: allowed an integer >= 1")
    if isinstance(softness, bool) or not isinstance(softness, (int, float)) or not (np.isfinite(softness) and softness >= 0):
        raise ValueError(f"softness={softness!r} is invalid: allowed a finite number >= 0 (metres; 0: the hard edge)")
    if isinstance(overlap, bool) or not isinstance(overlap, (int, float)) or not 0 <= overlap <= 1:
        raise ValueError(f"overlap={overlap!r} is invalid: allowed a number in [0, 1]")
    offset_index, weight_index, covered_index = token_columns(config)
    obs = np.asarray(obs, dtype=np.float64)
    offsets = obs[offset_index] * config.side_length  # (K, 2), metres
    weight, other = obs[weight_index], obs[covered_index]
    ends = geometry.action_moves(actions, config.action_encoding, config.max_flight)  # (..., 2)
    gaps = np.linalg.norm(offsets - ends[..., None, :], axis=-1)  # (..., K)
    if softness == 0:
        edge = (gaps <= config.coverage_radius).astype(np.float64)
    else:  # the logistic sigmoid, written with tanh so that no exp overflows
        edge = 0.5 * (1 + np.tanh((config.coverage_radius - gaps) / (2 * softness)))
    if share is None:
        share = 1 - (1 - overlap) * other
    elif np.shape(share) != other.shape:
        raise ValueError(f"share of shape {np.shape(share)} is invalid: allowed one value per token, {other.shape}")
    return np.mean(edge * share * (1 + fairness * weight), axis=-1)


__all__ = ["coverage_gain", "nearest_ue_encoder", "nearest_ue_reach", "token_columns"]
