"""The paper's system model as pure, vectorized numpy functions (docs/MODEL.md, paper Section II).

Names follow the paper's symbols. Shapes: ``N`` UEs, ``M`` UAVs. No function loops over
UEs; the env (:mod:`sb3_mat.envs.uav_mec_v0`) is a thin layer over this module.

Units: positions and distances in m, data in bits, work in CPU cycles, rates in bit/s,
times in s, powers in W, energies in J.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_mat.envs.geometry import (  # the action geometry's home; re-exported here for the system model's users
    ACTION_ENCODINGS,
    action_to_motion,
    decode_actions,
    encode_moves,
    moves_to_polar,
    polar_to_moves,
)

LOCAL = 0  # z_n = 0: the UE executes its task itself; z_n = m + 1: offloaded to uav_m


def noise_power_w(noise_dbm: float) -> float:
    """sigma^2 in W from dBm: ``10^(dBm / 10) / 1000``."""
    return 10.0 ** (noise_dbm / 10.0) / 1000.0


def snr_coefficient(g0: float, G0: float, noise_dbm: float) -> float:
    """rho = g_0 G_0 / sigma^2, in 1/W (times m^2 through the path loss)."""
    return g0 * G0 / noise_power_w(noise_dbm)


def coverage_points(positions: np.ndarray, max_flight: float, rings: tuple[float, ...], directions: int) -> np.ndarray:
    """The probe points (M, P, 2) of each UAV: its position, then ``directions`` headings (east first,
    counter-clockwise) on each ring of radius ``r d^max`` for ``r`` in ``rings``."""
    angles = 2.0 * np.pi * np.arange(directions) / directions
    unit = np.stack((np.cos(angles), np.sin(angles)), axis=-1)  # (H, 2)
    offsets = np.concatenate((np.zeros((1, 2)), (np.asarray(rings)[:, None, None] * max_flight * unit).reshape(-1, 2)))
    return positions[:, None, :] + offsets[None]


def jain_gradient_weights(served: np.ndarray) -> np.ndarray:
    """``w_n = 1 - S_n sum_k S_k / sum_k S_k^2``: the sign and relative size of ``d f^e / d S_n``.

    Jain's index ``J = (sum S)^2 / (N sum S^2)`` has ``dJ/dS_n = 2 (sum S) / (N sum S^2) * w_n``, so
    serving UE ``n`` once more raises f^e when ``w_n > 0`` and lowers it when ``w_n < 0``. Before any
    UE is served (``sum S^2 = 0``) every ``w_n`` is 1.
    """
    served = np.asarray(served, dtype=np.float64)
    square = float((served * served).sum())
    if square == 0.0:
        return np.ones_like(served)
    return 1.0 - served * served.sum() / square


def coverage_features(
    points: np.ndarray, ue_positions: np.ndarray, served: np.ndarray, coverage_radius: float, side_length: float
) -> np.ndarray:
    """What each UAV would cover from its probe points ``points`` (M, P, 2) (:func:`coverage_points`): shape (M, 2 P).

    For every probe point ``q``, two sums over the UEs within ``R^max`` of ``q``: their count (each covered UE
    offloads, which lowers the UE energy) and their :func:`jain_gradient_weights` (how covering them changes f^e), both
    divided by ``N pi R^max^2 / L^2``, the count a disk holds on average under a uniform layout. Counts first (P
    values), then weights.
    """
    d2 = ((points[:, :, None, :] - ue_positions[None, None, :, :]) ** 2).sum(axis=-1)  # (M, P, N)
    inside = (d2 <= coverage_radius * coverage_radius).astype(np.float64)
    scale = side_length * side_length / (len(ue_positions) * np.pi * coverage_radius * coverage_radius)
    counts = inside.sum(axis=-1) * scale
    weights = inside @ jain_gradient_weights(served) * scale
    return np.concatenate((counts, weights), axis=-1)


def crowding(points: np.ndarray, positions: np.ndarray, coverage_radius: float) -> np.ndarray:
    """How crowded each UAV's probe points ``points`` (M, P, 2) (:func:`coverage_points`) are by the other UAVs at
    ``positions`` (M, 2): shape (M, P).

    For UAV ``m``'s probe ``q``, ``sum_{j != m} max(0, 1 - |q - p_j| / (2 R^max))``: 1 for another UAV at ``q``,
    falling linearly to 0 where two coverage disks no longer overlap. A sum over the other UAVs, so it has the same
    size for any M and does not change when the UAVs are listed in another order.
    """
    gap = np.sqrt(((points[:, :, None, :] - positions[None, None, :, :]) ** 2).sum(axis=-1))  # (M, P, M)
    near = np.maximum(0.0, 1.0 - gap / (2.0 * coverage_radius))
    m = len(positions)
    near[np.arange(m), :, np.arange(m)] = 0.0  # a UAV does not crowd itself
    return near.sum(axis=-1)


def inside_area(points: np.ndarray, side_length: float) -> np.ndarray:
    """Which points (..., 2) lie in the area ``[0, L]^2`` (edges included): a mask (...,). A move whose end is not
    inside is refused (:func:`move_uavs`)."""
    return np.asarray(((points >= 0.0) & (points <= side_length)).all(axis=-1))


def move_uavs(
    positions: np.ndarray,
    alpha: np.ndarray,
    distance: np.ndarray,
    side_length: float,
    min_separation: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Simultaneous motion of all UAVs with the boundary and collision rules.

    The candidate ``c_m = p_m + d_m (cos alpha_m, sin alpha_m)``. UAV ``m`` stays at ``p_m``
    when ``c_m`` lies outside ``[0, L]^2`` or closer than ``R^u`` to the position of another
    UAV ``j`` (``c_j`` if ``c_j`` is inside the area, else ``p_j``). One pass, no cascade.

    :param positions: p, shape (M, 2), m.
    :param alpha: flight angles, shape (M,), rad.
    :param distance: flight distances, shape (M,), m.
    :param side_length: L, m.
    :param min_separation: R^u, m.
    :return: the new positions, shape (M, 2), and a bool mask of the UAVs that stayed
        and are penalized, shape (M,).
    """
    candidate = positions + distance[:, None] * np.stack((np.cos(alpha), np.sin(alpha)), axis=1)
    inside = inside_area(candidate, side_length)
    intended = np.where(inside[:, None], candidate, positions)
    gap = pairwise_distance(intended)
    np.fill_diagonal(gap, np.inf)
    too_close = (gap < min_separation).any(axis=1)
    stays = ~inside | too_close
    return np.where(stays[:, None], positions, candidate), stays


def pairwise_distance(positions: np.ndarray) -> np.ndarray:
    """R_{m,m'}: horizontal distances between all pairs of points, shape (M, M), m."""
    delta = positions[:, None, :] - positions[None, :, :]
    return np.sqrt((delta * delta).sum(axis=-1))


def horizontal_distance(ue_positions: np.ndarray, uav_positions: np.ndarray) -> np.ndarray:
    """R_{n,m}: horizontal UE-UAV distances, shape (N, M), m."""
    dx = ue_positions[:, 0:1] - uav_positions[:, 0]
    dy = ue_positions[:, 1:2] - uav_positions[:, 1]
    return np.sqrt(dx * dx + dy * dy)


def uplink_rate(distance: np.ndarray, bandwidth: float, tx_power: float, rho: float, altitude: float) -> np.ndarray:
    """r_{n,m} = B log2(1 + rho P / (H^2 + R_{n,m}^2)), bit/s (paper eq. 7)."""
    return bandwidth * np.log2(1.0 + rho * tx_power / (altitude * altitude + distance * distance))


def local_execution(
    cycles: np.ndarray, ue_cpu_hz: float, energy_coeff: float, energy_exponent: float
) -> tuple[np.ndarray, np.ndarray]:
    """Local execution of F cycles at f^l Hz: time ``T^C = F / f^l`` (s) and energy ``E^C = k (f^l)^v T^C`` (J)."""
    time = cycles / ue_cpu_hz
    return time, energy_coeff * ue_cpu_hz**energy_exponent * time


def offloading(bits: np.ndarray, rate: np.ndarray, tx_power: float) -> tuple[np.ndarray, np.ndarray]:
    """Offloading D bits at rate r (shape (N, M)): time ``T^Tr = D / r`` (s) and energy ``E^Tr = P T^Tr`` (J)."""
    time = bits[:, None] / rate
    return time, tx_power * time


def uav_cpu_allocation(cycles: np.ndarray, transmit_time: np.ndarray, slot_duration: float) -> np.ndarray:
    """f_{n,m} = F_n / (T^max - T^Tr_{n,m}), Hz: the UAV finishes the task exactly at the deadline."""
    return cycles[:, None] / (slot_duration - transmit_time)


def offloading_decision(
    local_energy: np.ndarray,
    local_feasible: np.ndarray,
    offload_energy: np.ndarray,
    offload_feasible: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Paper eq. 31: each UE takes its feasible option of least energy.

    Ties go to the lowest index, local first (``np.argmin`` returns the first minimum).

    :param local_energy: E^C_n, shape (N,).
    :param local_feasible: T^C_n <= T^max, shape (N,).
    :param offload_energy: E^Tr_{n,m}, shape (N, M).
    :param offload_feasible: R_{n,m} <= R^max and T^Tr_{n,m} < T^max, shape (N, M).
    :return: z, shape (N,), ints in 0..M (0 local, m + 1 for uav_m), and E_n, shape (N,), J.
        E_n is ``inf`` where no option is feasible; the caller must raise.
    """
    options = np.concatenate((local_energy[:, None], offload_energy), axis=1)
    feasible = np.concatenate((local_feasible[:, None], offload_feasible), axis=1)
    options = np.where(feasible, options, np.inf)
    z = options.argmin(axis=1)
    return z, options[np.arange(options.shape[0]), z]


def ue_load(z: np.ndarray, num_uavs: int) -> np.ndarray:
    """c_{m,t} = #{n : z_n = m + 1} / N, shape (M,) (paper eq. 18)."""
    counts = np.bincount(z, minlength=num_uavs + 1)
    return counts[1:] / z.shape[0]


def jain_index(x: np.ndarray) -> Any:
    """Jain's fairness ``(sum x)^2 / (len(x) sum x^2)`` over the last axis, and 0 while all ``x`` are 0.

    A float for a vector; an array of the leading shape for a batch (ROLLOUT scores many at once).
    """
    if x.ndim == 1:
        square_sum = float(np.dot(x, x))
        if square_sum == 0.0:
            return 0.0
        total = float(x.sum())
        return total * total / (x.shape[0] * square_sum)
    totals, squares = x.sum(axis=-1), (x * x).sum(axis=-1)
    return np.where(squares > 0, totals * totals / (x.shape[-1] * np.where(squares > 0, squares, 1.0)), 0.0)


def reward(
    fairness_load: float,
    fairness_ue: float,
    energy: np.ndarray,
    penalties: np.ndarray,
    fairness_exponent: float = 1.0,
    energy_power: float = 1.0,
    energy_ref: float = 1.0,
) -> np.ndarray:
    """Paper eq. 26: ``r_m = f^u_t f^e_t / ((1/N) sum_n E_n) - p_m``, shape (M,); with ``fairness_exponent`` k,
    ``f^e_t`` is raised to the power k, and with ``energy_power`` j the mean energy to the power j, made
    dimensionless by ``energy_ref`` (:func:`energy_weighted`; k = j = 1: the paper)."""
    fairness = fairness_load * fairness_ue**fairness_exponent
    return energy_weighted(fairness, float(energy.mean()), energy_power, energy_ref) - penalties


def energy_weighted(fairness: float, mean_energy: float, energy_power: float = 1.0, energy_ref: float = 1.0) -> float:
    """``fairness / E * (E_ref / E)^(j - 1)``: the paper's ``fairness / E`` at j = 1, and for j > 1 the mean UE energy
    ``E`` weighted more, relative to ``E_ref`` (a UE's energy to run a mean task locally), so the scale stays that of
    j = 1 within the factor ``(E_ref / E)^(j - 1)``."""
    return fairness / mean_energy * (energy_ref / mean_energy) ** (energy_power - 1.0)


def episode_objective(
    fairness_load: float,
    fairness_ue: float,
    energy_sum: float,
    num_ues: int,
    slots: int,
    fairness_exponent: float = 1.0,
    energy_power: float = 1.0,
    energy_ref: float = 1.0,
) -> float:
    """``J_t = f^u_t (f^e_t)^k / E-bar``, E-bar the mean UE energy over the N UEs and the first ``slots`` slots
    (``energy_sum`` their total, J): the objective of the episode so far, whose increments are the rewards of
    ``reward_horizon="episode"``; ``energy_power`` j weights E-bar as :func:`energy_weighted` does."""
    fairness = fairness_load * fairness_ue**fairness_exponent
    return energy_weighted(fairness, energy_sum / (num_ues * slots), energy_power, energy_ref)


def slot_options(
    c: Any, rho: float, ue_positions: np.ndarray, positions: np.ndarray, bits: np.ndarray, cycles: np.ndarray
) -> tuple[np.ndarray, ...]:
    """Each UE's options in a slot of config ``c`` from the UAVs' positions (paper eqs. 3-6): ``R_{n,m}``, then the
    time and energy of local execution, then those of offloading to each UAV."""
    distance = horizontal_distance(ue_positions, positions)  # R_{n,m}
    rate = uplink_rate(distance, c.bandwidth, c.tx_power, rho, c.altitude)  # r_{n,m}
    time_local, energy_local = local_execution(cycles, c.ue_cpu_hz, c.energy_coeff, c.energy_exponent)
    time_tr, energy_tr = offloading(bits, rate, c.tx_power)
    return distance, time_local, energy_local, time_tr, energy_tr


def decision_inputs(c: Any, options: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The arguments of eq. 31 (:func:`offloading_decision`) from :func:`slot_options`: the energies and which
    options finish in time (and, offloading, lie within ``coverage_radius``)."""
    distance, time_local, energy_local, time_tr, energy_tr = options
    offload_ok = (distance <= c.coverage_radius) & (time_tr < c.slot_duration)
    return energy_local, time_local <= c.slot_duration, energy_tr, offload_ok


# Rotary-wing propulsion (Zeng, Xu and Zhang, "Energy Minimization for Wireless Communication With Rotary-Wing UAV",
# IEEE TWC 2019, eq. 12 and Table I): blade profile P0 = delta/8 rho s A Omega^3 R^3, induced Pi = (1 + k) W^1.5 /
# sqrt(2 rho A), with W = 20 N, rho = 1.225 kg/m^3, s = 0.05, A = 0.503 m^2, Omega = 300 rad/s, R = 0.4 m,
# delta = 0.012, k = 0.1, d0 = 0.6.
PROPULSION = {"P0": 79.8563, "Pi": 88.6279, "U_tip": 120.0, "v0": 4.03, "d0": 0.6, "rho": 1.225, "s": 0.05, "A": 0.503}


def propulsion_power(speed: np.ndarray) -> np.ndarray:
    """P(V), W, of a rotary-wing UAV flying level at speed V (m/s), hovering at V = 0 (Zeng et al. 2019, eq. 12):
    ``P0 (1 + 3 V^2 / U_tip^2) + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2) + d0 rho s A V^3 / 2``."""
    p = PROPULSION
    v = np.asarray(speed, dtype=np.float64)
    induced = np.sqrt(np.maximum(np.sqrt(1.0 + v**4 / (4.0 * p["v0"] ** 4)) - v**2 / (2.0 * p["v0"] ** 2), 0.0))
    return (
        p["P0"] * (1.0 + 3.0 * v**2 / p["U_tip"] ** 2) + p["Pi"] * induced + 0.5 * p["d0"] * p["rho"] * p["s"] * p["A"] * v**3
    )


def propulsion_energy(distance: np.ndarray, slot_duration: float) -> np.ndarray:
    """A UAV's propulsion energy (J) over a slot in which it flew ``distance`` metres at a constant speed,
    ``P(d / T^max) T^max`` (hovering: ``P(0) T^max``)."""
    return propulsion_power(np.asarray(distance, dtype=np.float64) / slot_duration) * slot_duration


__all__ = [
    "ACTION_ENCODINGS",
    "LOCAL",
    "PROPULSION",
    "action_to_motion",
    "coverage_features",
    "coverage_points",
    "crowding",
    "decision_inputs",
    "decode_actions",
    "encode_moves",
    "horizontal_distance",
    "inside_area",
    "jain_gradient_weights",
    "jain_index",
    "local_execution",
    "move_uavs",
    "moves_to_polar",
    "noise_power_w",
    "offloading",
    "offloading_decision",
    "pairwise_distance",
    "polar_to_moves",
    "propulsion_energy",
    "propulsion_power",
    "reward",
    "slot_options",
    "snr_coefficient",
    "uav_cpu_allocation",
    "ue_load",
    "uplink_rate",
]
