"""uav_mec_v0's observation: its layout (which block sits where, its bounds, what the view hides), and the opt-in
blocks as functions of the state: the nearest UEs as tokens (``obs_nearest_ues``) and the coverage probes with the
other UAVs (``obs_coverage``). The blocks are listed in :mod:`sb3_mat.envs.uav_mec_v0`'s docstring."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig

NEAREST_FEATURES = 5  # per token of obs_nearest_ues: offset (2), S_n / T, f^e weight, covered by another UAV


@dataclass(frozen=True)
class Layout:
    """Where the blocks of a full observation row start, its bounds and the view (None: every entry is seen)."""

    obs_dim: int  # the full row, as the kernels write it
    coverage_start: int
    nearest_start: int
    low: np.ndarray  # of the view
    high: np.ndarray
    view: np.ndarray | None  # the seen entries of a full row


def layout(c: MecConfig) -> Layout:
    """The observation layout of a config: the paper's blocks, then the opt-in ones in the docstring's order."""
    m, n = c.num_uavs, c.num_ues
    base = 2 + (m - 1) + n + m + int(c.obs_time) + 2 * n * int(c.obs_ue_positions)
    start = base + 2 * n * int(c.obs_relative_ues)
    probes = 1 + len(c.coverage_rings) * c.coverage_directions
    crowd = probes + 1 if c.obs_others == "probes" else 0  # crowding per probe, then the own load's f^u weight
    nearest_start = start + (2 * probes + 2 * (m - 1) + crowd) * int(c.obs_coverage)
    obs_dim = nearest_start + NEAREST_FEATURES * c.obs_nearest_ues + int(c.obs_uav_load)
    low = np.zeros(obs_dim, np.float32)
    high = np.ones(obs_dim, np.float32)
    low[base:] = -1.0  # relative UE and UAV positions
    # coverage sums: counts in [0, N / disk mean], Jain weights can be negative; crowding and the load weight too
    for first, size in ((start, 2 * probes), (start + 2 * probes + 2 * (m - 1), crowd)):
        low[first : first + size], high[first : first + size] = -np.inf, np.inf
    if c.obs_uav_load:
        low[-1] = 0.0  # the own load, in [0, 1)
    tokens = nearest_start + NEAREST_FEATURES * np.arange(c.obs_nearest_ues)
    low[tokens + 2] = 0.0  # S_n / T
    low[tokens + 3], high[tokens + 3] = -np.inf, np.inf  # the f^e weight w_n
    low[tokens + 4] = 0.0  # covered by another UAV
    # The kernels write every block; the view leaves out what the config hides: the S_n / T block
    # (obs_served=False), and with obs_others="probes" each block of one entry per UAV.
    hidden = np.zeros(obs_dim, bool)
    hidden[m + 1 : m + 1 + n] = not c.obs_served
    if crowd:
        hidden[2 : m + 1] = hidden[m + 1 + n : m + 1 + n + m] = True  # distances, loads
        hidden[start + 2 * probes : start + 2 * probes + 2 * (m - 1)] = True  # the other UAVs' offsets
    view = np.flatnonzero(~hidden) if hidden.any() else None
    if view is not None:
        low, high = low[view], high[view]
    return Layout(obs_dim, start, nearest_start, low, high, view)


def observe(
    c: MecConfig, lay: Layout, positions: np.ndarray, ue_positions: np.ndarray, served: np.ndarray, load: np.ndarray, t: int
) -> np.ndarray:
    """The full observation rows (M, obs_dim) of a state, block by block in the docstring's order (numpy)."""
    m, n = c.num_uavs, c.num_ues
    obs = np.empty((m, lay.obs_dim), np.float32)
    obs[:, :2] = positions / c.side_length
    offdiag = ~np.eye(m, dtype=bool)
    obs[:, 2 : m + 1] = sm.pairwise_distance(positions)[offdiag].reshape(m, m - 1) / (np.sqrt(2.0) * c.side_length)
    k = m + 1
    obs[:, k : k + n] = served / c.num_slots
    k += n
    obs[:, k : k + m] = load / c.num_slots
    k += m
    if c.obs_time:
        obs[:, k] = t / c.num_slots
        k += 1
    if c.obs_ue_positions:
        obs[:, k : k + 2 * n] = (ue_positions / c.side_length).reshape(-1)
        k += 2 * n
    if c.obs_relative_ues:
        relative = (ue_positions[None, :, :] - positions[:, None, :]) / c.side_length  # (M, N, 2)
        obs[:, k : k + 2 * n] = relative.reshape(m, -1)
    if c.obs_coverage:
        obs[:, lay.coverage_start : lay.nearest_start] = coverage_block(c, positions, ue_positions, served, load)
    if c.obs_nearest_ues:
        obs[:, lay.nearest_start : lay.nearest_start + NEAREST_FEATURES * c.obs_nearest_ues] = nearest_ue_tokens(
            c, positions, ue_positions, served
        )
    return obs


def uav_load(asked: np.ndarray, capacity: np.ndarray) -> np.ndarray:
    """The ``obs_uav_load`` entry of each UAV: ``a / (a + F^max)``, ``a`` the Hz its UEs asked of it (0.5: exactly
    its capacity; 0 before the first slot)."""
    return asked / (asked + capacity)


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
    probes = sm.coverage_features(points, ue_positions, served, c.coverage_radius, c.side_length)
    others = (positions[None, :, :] - positions[:, None, :]) / c.side_length  # (M, M, 2): j seen from m
    parts = [probes, others[~np.eye(m, dtype=bool)].reshape(m, -1)]
    if c.obs_others == "probes":  # the same probe points
        parts.append(sm.crowding(points, positions, c.coverage_radius))
        parts.append(sm.jain_gradient_weights(load)[:, None])
    return np.concatenate(parts, axis=1)
