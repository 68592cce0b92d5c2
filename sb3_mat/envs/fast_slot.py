"""One slot of the system model fused into a single compiled function (numba), for speed.

This computes exactly what :mod:`sb3_mat.envs.system_model` computes, in the same order:
motion with the boundary and collision rules, tasks from pre-drawn uniforms, the channel,
local and offloading energy, the argmin decision (ties to the lowest index, local first),
the loads, both Jain indices, the rewards and the observations. ``system_model`` is the
readable reference; ``tests/test_fast_slot.py`` checks the two agree step by step.
The env uses this path unless it is built with ``backend="numpy"``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sb3_mat.envs.matching import assign


@njit(cache=True)
def fused_slot(
    positions: np.ndarray,  # p, (M, 2), m; updated in place
    actions: np.ndarray,  # a, (M, 2), raw (clipped here)
    draws: np.ndarray,  # (2, N) uniforms in [0, 1): task size and cycles per bit
    ue_positions: np.ndarray,  # (N, 2), m
    served: np.ndarray,  # S_n, (N,); updated in place
    load: np.ndarray,  # C_m, (M,); updated in place
    params: np.ndarray,  # see ``pack_params``
    t: int,  # the slot just finished, 1..T
    extra_time: bool,
    extra_ue: bool,
    obs: np.ndarray,  # out: (M, obs_dim) float32
    tasks: np.ndarray,  # out: (2, N): D_n bits, F_n cycles
    z: np.ndarray,  # out: (N,) int64 offload index
    agent_out: np.ndarray,  # out: (2, M): rewards r_m, penalties p_m
    cpu: np.ndarray,  # out: (2, M): the Hz each UAV is asked for and gives (finite capacity; else untouched)
) -> tuple[int, float, float, float]:
    """Advance one slot, writing the outputs in place. Returns (status, f^u_t, f^e_t, sum_n E_n).

    ``status`` is 0 on success, -1 when an action is NaN or inf (nothing is changed), and
    ``n + 1`` when UE ``n`` is the first whose task no option can finish in time.
    """
    m_count = positions.shape[0]
    n_count = ue_positions.shape[0]
    for m in range(m_count):
        if not (math.isfinite(actions[m, 0]) and math.isfinite(actions[m, 1])):
            return -1, 0.0, 0.0, 0.0
    side, penalty, n_slots = params[0], params[16], params[17]
    stays = _move(positions, actions, side, params[1], params[3])
    if params[21] > 0:  # finite capacity: deferred acceptance for params[21] rounds (sb3_mat.envs.matching)
        infeasible, total_energy, counts = _decide_capacity(positions, draws, ue_positions, params, tasks, z, cpu)
    else:
        infeasible, total_energy, counts = _decide(positions, draws, ue_positions, params, tasks, z)
    if infeasible >= 0:
        return infeasible + 1, 0.0, 0.0, total_energy
    for n in range(n_count):
        if z[n] > 0:
            served[n] += 1.0  # S_n
    for m in range(m_count):
        load[m] += counts[m] / n_count  # C_m += c_{m,t}

    f_u = _jain(load)
    f_e = _jain(served)
    mean_energy = total_energy / n_count
    for m in range(m_count):
        agent_out[1, m] = penalty if stays[m] else 0.0
        agent_out[0, m] = f_u * f_e / mean_energy - agent_out[1, m]

    fill_observations(obs, positions, served, load, ue_positions, side, n_slots, t, extra_time, extra_ue, params[20] > 0)
    return 0, f_u, f_e, total_energy


@njit(cache=True)
def _move(positions, actions, side, d_max, r_u):
    """Motion: candidates, the area, then the too-close pairs (one pass). Returns the stay mask."""
    m_count = positions.shape[0]
    cand = np.empty((m_count, 2))
    intended = np.empty((m_count, 2))
    inside = np.empty(m_count, np.bool_)
    for m in range(m_count):
        a0 = min(max(actions[m, 0], -1.0), 1.0)
        a1 = min(max(actions[m, 1], -1.0), 1.0)
        alpha = np.pi * (a0 + 1.0)
        dist = d_max * (a1 + 1.0) * 0.5
        cand[m, 0] = positions[m, 0] + dist * math.cos(alpha)
        cand[m, 1] = positions[m, 1] + dist * math.sin(alpha)
        inside[m] = 0.0 <= cand[m, 0] <= side and 0.0 <= cand[m, 1] <= side
        src = cand if inside[m] else positions
        intended[m, 0] = src[m, 0]
        intended[m, 1] = src[m, 1]
    stays = np.zeros(m_count, np.bool_)
    for m in range(m_count):
        close = False
        for j in range(m_count):
            if j != m:
                dx = intended[m, 0] - intended[j, 0]
                dy = intended[m, 1] - intended[j, 1]
                if math.sqrt(dx * dx + dy * dy) < r_u:
                    close = True
        stays[m] = (not inside[m]) or close
    for m in range(m_count):
        if not stays[m]:
            positions[m, 0] = cand[m, 0]
            positions[m, 1] = cand[m, 1]
    return stays


@njit(cache=True)
def _decide(positions, draws, ue_positions, params, tasks, z):
    """Tasks, channel, energies and the argmin decision. Returns (first infeasible UE or -1, sum E_n, UE counts per UAV)."""
    r_max, h, bandwidth, power, rho, k, v, t_max = (
        params[2],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
        params[10],
    )
    d_lo, d_hi, c_lo, c_hi, f_l = params[11], params[12], params[13], params[14], params[15]
    m_count = positions.shape[0]
    e_local_coeff = k * f_l**v  # E^C = k f^v T^C
    h2 = h * h
    infeasible = -1
    total_energy = 0.0
    counts = np.zeros(m_count)
    for n in range(ue_positions.shape[0]):
        d_n = 1000.0 * (d_lo + (d_hi - d_lo) * draws[0, n])  # D_n, bits
        f_n = d_n * (c_lo + (c_hi - c_lo) * draws[1, n])  # F_n, cycles
        tasks[0, n] = d_n
        tasks[1, n] = f_n
        t_local = f_n / f_l  # T^C
        best = e_local_coeff * t_local if t_local <= t_max else np.inf
        choice = 0
        for m in range(m_count):
            dx = ue_positions[n, 0] - positions[m, 0]
            dy = ue_positions[n, 1] - positions[m, 1]
            r_nm = math.sqrt(dx * dx + dy * dy)
            if r_nm <= r_max:
                rate = bandwidth * math.log2(1.0 + rho * power / (h2 + r_nm * r_nm))
                t_tr = d_n / rate if rate > 0.0 else np.inf  # an SNR below float precision: no rate (numpy: inf)
                if t_tr < t_max:
                    e_tr = power * t_tr
                    if e_tr < best:  # strict: ties keep the lower index, local first
                        best = e_tr
                        choice = m + 1
        z[n] = choice
        total_energy += best
        if best == np.inf and infeasible < 0:
            infeasible = n
        if choice > 0:
            counts[choice - 1] += 1.0
    return infeasible, total_energy, counts


@njit(cache=True)
def _decide_capacity(positions, draws, ue_positions, params, tasks, z, cpu):
    """:func:`_decide` under the UAVs' capacities ``params[22:22 + M]``: every option, then
    :func:`sb3_mat.envs.matching.assign`. Returns what :func:`_decide` returns; writes ``cpu``."""
    r_max, h, bandwidth, power, rho, k, v, t_max = (
        params[2],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
        params[10],
    )
    d_lo, d_hi, c_lo, c_hi, f_l = params[11], params[12], params[13], params[14], params[15]
    m_count, n_count = positions.shape[0], ue_positions.shape[0]
    e_local, local_ok = np.empty(n_count), np.empty(n_count, np.bool_)
    e_tr, ok, hz = np.full((n_count, m_count), np.inf), np.zeros((n_count, m_count), np.bool_), np.zeros((n_count, m_count))
    for n in range(n_count):
        d_n = 1000.0 * (d_lo + (d_hi - d_lo) * draws[0, n])  # D_n, bits
        f_n = d_n * (c_lo + (c_hi - c_lo) * draws[1, n])  # F_n, cycles
        tasks[0, n], tasks[1, n] = d_n, f_n
        t_local = f_n / f_l
        e_local[n], local_ok[n] = k * f_l**v * t_local, t_local <= t_max
        for m in range(m_count):
            dx, dy = ue_positions[n, 0] - positions[m, 0], ue_positions[n, 1] - positions[m, 1]
            r_nm = math.sqrt(dx * dx + dy * dy)
            rate = bandwidth * math.log2(1.0 + rho * power / (h * h + r_nm * r_nm))
            t_tr = d_n / rate if rate > 0.0 else np.inf
            if r_nm <= r_max and t_tr < t_max:
                e_tr[n, m], ok[n, m], hz[n, m] = power * t_tr, True, f_n / (t_max - t_tr)  # eq. 32's f_{n,m}
    assign(e_local, local_ok, e_tr, ok, hz, params[22 : 22 + m_count], int(params[21]), z, cpu[0], cpu[1])
    infeasible, total_energy, counts = -1, 0.0, np.zeros(m_count)
    for n in range(n_count):
        energy = e_tr[n, z[n] - 1] if z[n] > 0 else (e_local[n] if local_ok[n] else np.inf)
        total_energy += energy
        if energy == np.inf and infeasible < 0:
            infeasible = n
        if z[n] > 0:
            counts[z[n] - 1] += 1.0
    return infeasible, total_energy, counts


@njit(cache=True)
def fill_observations(obs, positions, served, load, ue_positions, side, n_slots, t, extra_time, extra_ue, extra_relative):
    """Write docs/MODEL.md's observation layout into ``obs`` (M, obs_dim), float32."""
    m_count = positions.shape[0]
    n_count = served.shape[0]
    scale = 1.0 / (math.sqrt(2.0) * side)
    for m in range(m_count):
        obs[m, 0] = positions[m, 0] / side
        obs[m, 1] = positions[m, 1] / side
        k = 2
        for j in range(m_count):
            if j != m:
                dx = positions[m, 0] - positions[j, 0]
                dy = positions[m, 1] - positions[j, 1]
                obs[m, k] = math.sqrt(dx * dx + dy * dy) * scale
                k += 1
        for n in range(n_count):
            obs[m, k + n] = served[n] / n_slots
        k += n_count
        for j in range(m_count):
            obs[m, k + j] = load[j] / n_slots
        k += m_count
        if extra_time:
            obs[m, k] = t / n_slots
            k += 1
        if extra_ue:
            for n in range(n_count):
                obs[m, k + 2 * n] = ue_positions[n, 0] / side
                obs[m, k + 2 * n + 1] = ue_positions[n, 1] / side
            k += 2 * n_count
        if extra_relative:
            for n in range(n_count):
                obs[m, k + 2 * n] = (ue_positions[n, 0] - positions[m, 0]) / side
                obs[m, k + 2 * n + 1] = (ue_positions[n, 1] - positions[m, 1]) / side


@njit(cache=True)
def _jain(x):
    total = 0.0
    square = 0.0
    for value in x:
        total += value
        square += value * value
    if square == 0.0:
        return 0.0
    return total * total / (x.shape[0] * square)


@njit(cache=True)
def packed_slot(state, actions, draws, ue_positions, params, t, obs, out, z):
    """:func:`fused_slot` on packed arrays (fewer arguments, less call overhead).

    ``state`` is ``[p (2M), S (N), C (M)]``, updated in place; ``out`` receives
    ``[D (N), F (N), r (M), p (M), asked (M), given (M)]`` (the last two: the UAVs' Hz, under finite capacity).
    """
    m_count = obs.shape[0]
    n_count = ue_positions.shape[0]
    positions = state[: 2 * m_count].reshape(m_count, 2)
    served = state[2 * m_count : 2 * m_count + n_count]
    load = state[2 * m_count + n_count :]
    tasks = out[: 2 * n_count].reshape(2, n_count)
    agent_out = out[2 * n_count : 2 * n_count + 2 * m_count].reshape(2, m_count)
    cpu = out[2 * n_count + 2 * m_count :].reshape(2, m_count)
    return fused_slot(
        positions,
        actions,
        draws,
        ue_positions,
        served,
        load,
        params,
        t,
        params[18] > 0,
        params[19] > 0,
        obs,
        tasks,
        z,
        agent_out,
        cpu,
    )


def pack_params(config, rho: float) -> np.ndarray:
    """The parameters of :func:`fused_slot`, in its order: the scalars, the rounds of deferred acceptance (0:
    unlimited capacity, eq. 31's loop), then each UAV's capacity F^max_m."""
    c = config
    finite = c.uav_cpu_hz is not None
    rounds = 0 if not finite else 1 if c.offloading == "argmin" else c.num_ues * c.num_uavs
    scalars = np.array(
        [
            c.side_length, c.max_flight, c.coverage_radius, c.min_separation, c.altitude, c.bandwidth, c.tx_power, rho,
            c.energy_coeff, c.energy_exponent, c.slot_duration, c.task_kbits[0], c.task_kbits[1], c.cycles_per_bit[0],
            c.cycles_per_bit[1], c.ue_cpu_hz, c.penalty, float(c.num_slots), float(c.obs_time), float(c.obs_ue_positions),
            float(c.obs_relative_ues),
        ],
        dtype=np.float64,
    )  # fmt: skip
    return np.concatenate((scalars, [float(rounds)], c.capacity))


@njit(cache=True)
def assign_batch(e_local, local_ok, e_tr, ok, hz, capacity, rounds, z):
    """:func:`sb3_mat.envs.matching.assign` for B slots at once (the planners' candidate slots): ``e_tr``, ``ok``,
    ``hz`` (B, N, M), the UEs' local options (N,) shared; writes ``z`` (B, N)."""
    m_count = e_tr.shape[2]
    asked, used = np.zeros(m_count), np.zeros(m_count)
    for b in range(e_tr.shape[0]):
        assign(e_local, local_ok, e_tr[b], ok[b], hz[b], capacity, rounds, z[b], asked, used)


@njit(cache=True)
def fill_by_saving(saving, hz, capacity, taken):
    """For each row (K, N): the entries of finite ``saving`` in its order (highest first, ties to the lower index),
    each kept while its Hz fit in ``capacity`` (one that does not is skipped): :func:`sb3_mat.envs.matching.keep`'s
    rule for one UAV. Writes ``taken`` (K, N)."""
    for k in range(saving.shape[0]):
        used = 0.0
        for n in np.argsort(-saving[k], kind="mergesort"):
            if saving[k, n] == -np.inf:
                break
            if used + hz[k, n] <= capacity:
                used += hz[k, n]
                taken[k, n] = True
