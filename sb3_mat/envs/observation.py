"""uav_mec_v0's opt-in observation blocks as functions of the state: the nearest UEs as tokens (``obs_nearest_ues``)
and the coverage probes with the other UAVs (``obs_coverage``); the layout is in :mod:`sb3_mat.envs.uav_mec_v0`."""

from __future__ import annotations

import numpy as np

from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig


def nearest_ue_tokens(c: MecConfig, positions: np.ndarray, ue_positions: np.ndarray, served: np.ndarray) -> np.ndarray:
    """The ``obs_nearest_ues`` block (M, 5 K): for each UAV its K nearest UEs, nearest first, each as its offset
    ``/ L``, ``S_n / T``, its f^e weight ``w_n`` and whether another UAV is within R^max of it (1 or 0)."""
    offsets = ue_positions[None, :, :] - positions[:, None, :]  # (M, N, 2)
    distance = np.hypot(offsets[..., 0], offsets[..., 1])
    covered = distance <= c.coverage_radius  # (M, N)
    by_others = (covered.sum(axis=0)[None, :] - covered) > 0  # another UAV covers n
    order = np.argsort(distance, axis=1, kind="stable")[:, : c.obs_nearest_ues]  # (M, K)
    weights = sm.jain_gradient_weights(served)
    rows = np.arange(c.num_uavs)[:, None]
    tokens = np.concatenate(
        (
            offsets[rows, order] / c.side_length,
            (served[order] / c.num_slots)[..., None],
            weights[order][..., None],
            by_others[rows, order][..., None],
        ),
        axis=-1,
    )  # (M, K, 5)
    return tokens.reshape(c.num_uavs, -1)


def coverage_block(
    c: MecConfig, positions: np.ndarray, ue_positions: np.ndarray, served: np.ndarray, load: np.ndarray
) -> np.ndarray:
    """The ``obs_coverage`` block (M, 2 P + 2 (M - 1)): the probe sums, then the other UAVs' relative positions;
    with ``obs_others="probes"`` then each probe's crowding by the other UAVs and the own load's f^u weight."""
    m = c.num_uavs
    points = sm.coverage_points(positions, c.max_flight, c.coverage_rings, c.coverage_directions)  # (M, P, 2)
    probes = sm.coverage_features(
        positions, ue_positions, served, c.coverage_radius, c.side_length, c.max_flight, points=points
    )
    others = (positions[None, :, :] - positions[:, None, :]) / c.side_length  # (M, M, 2): j seen from m
    parts = [probes, others[~np.eye(m, dtype=bool)].reshape(m, -1)]
    if c.obs_others == "probes":  # the same probe points
        parts.append(sm.crowding(positions, c.coverage_radius, c.max_flight, points=points))
        parts.append(sm.jain_gradient_weights(load)[:, None])
    return np.concatenate(parts, axis=1)
