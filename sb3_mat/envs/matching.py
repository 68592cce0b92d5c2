"""Offloading under finite UAV computing capacity: who offloads to which UAV when each UAV has at most F^max_m Hz.

The paper leaves this out (its Section III: "we do not consider the constraint of the maximal available computing
resource in each UAV ... we will leave this idea for our future work"). A UE ``n`` offloaded to UAV ``m`` uses eq.
32's ``f_{n,m} = F_n / (T^max - T^Tr_{n,m})`` Hz of it, and the UEs a UAV takes in one slot use at most ``F^max_m``
in all: a generalized assignment problem, with local execution as a bin without limit (docs/MODEL.md, "Finite
UAV capacity"). The rules of ``MecConfig.offloading``:

* ``"argmin"``: eq. 31, each UE asks for its option of least energy; a UAV asked for more than it has keeps the
  UEs that save the most energy per Hz, and the others run locally. Unlimited capacity: exactly eq. 31.
* ``"matching"``: deferred acceptance (Gale and Shapley 1962) with UEs proposing, each UAV in its order of energy,
  and UAVs holding the proposals that save the most energy per Hz that fit (a greedy knapsack): a UE a UAV turns
  down asks its next UAV, until none is left and it runs locally. Each UE proposes to each UAV at most once, so it
  ends within N M proposals. Deferred acceptance is the rule the UAV-MEC matching literature builds on (e.g. the
  matching phase of TJCCT, Sun et al. INFOCOM 2024); it keeps eq. 31's order of preference, so with unlimited
  capacity it is exactly ``"argmin"``, and it fills a busy UAV's capacity with the UEs it helps most per Hz.
* ``"optimal"``: the assignment of least total UE energy, an integer program solved by HiGHS
  (``scipy.optimize.milp``), for checking and for small scenarios (numpy backend only).

:func:`assign` is written in plain loops over arrays and registered with numba, so the kernel
(:mod:`sb3_mat.envs.fast_slot`) compiles the same function the numpy reference runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba.extending import register_jitable

if TYPE_CHECKING:
    from sb3_mat.envs.config import MecConfig

OFFLOADING = ("argmin", "matching", "optimal")


@register_jitable
def preferences(limit: np.ndarray, e_tr: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each UE's UAVs worth asking (``ok`` and ``E^Tr < limit``, its local energy), by energy, ties to the lower
    index, as eq. 31 orders them: (N, M) indices, the first ``count[n]`` of row n valid, and ``count`` (N,)."""
    n_count, m_count = e_tr.shape
    pref = np.zeros((n_count, m_count), np.int64)
    count = np.zeros(n_count, np.int64)
    for n in range(n_count):
        for m in range(m_count):
            if ok[n, m] and e_tr[n, m] < limit[n]:
                k = count[n]
                while k > 0 and e_tr[n, pref[n, k - 1]] > e_tr[n, m]:
                    pref[n, k] = pref[n, k - 1]
                    k -= 1
                pref[n, k] = m
                count[n] += 1
    return pref, count


@register_jitable
def keep(m: int, z: np.ndarray, limit: np.ndarray, e_tr: np.ndarray, hz: np.ndarray, capacity: float) -> float:
    """UAV m keeps, of the UEs that hold it (``z == m + 1``), those that save the most energy per Hz, while they fit
    (ties: the lower UE index); it turns the others down (``z = 0``). Returns the Hz it gives."""
    members = np.flatnonzero(z == m + 1)
    saving = np.empty(len(members))
    for i in range(len(members)):
        n = members[i]
        saving[i] = -(limit[n] - e_tr[n, m]) / hz[n, m]  # negated: a stable ascending sort
    used = 0.0
    for i in np.argsort(saving, kind="mergesort"):
        n = members[i]
        if used + hz[n, m] <= capacity:
            used += hz[n, m]
        else:
            z[n] = 0  # turned down: asks its next UAV in the next round
    return used


@register_jitable
def assign(
    e_local: np.ndarray,
    local_ok: np.ndarray,
    e_tr: np.ndarray,
    ok: np.ndarray,
    hz: np.ndarray,
    capacity: np.ndarray,
    rounds: int,
    z: np.ndarray,
    asked: np.ndarray,
    used: np.ndarray,
) -> None:
    """Deferred acceptance for ``rounds`` rounds (1: ``"argmin"``, N M: ``"matching"``), written into ``z``.

    :param e_local: E^C_n (N,); ``local_ok``: T^C_n <= T^max (N,).
    :param e_tr: E^Tr_{n,m} (N, M); ``ok``: within R^max and T^Tr_{n,m} < T^max (N, M).
    :param hz: f_{n,m} (N, M), the Hz UAV m gives UE n (eq. 32).
    :param capacity: F^max_m (M,), ``inf`` for unlimited.
    :param z: out (N,): 0 local, m + 1 for UAV m.
    :param asked: out (M,): the Hz of the UEs whose first choice is UAV m (what it is asked for).
    :param used: out (M,): the Hz of the UEs it took.
    """
    n_count, m_count = e_tr.shape
    limit = np.where(local_ok, e_local, np.inf)  # a UAV is worth asking only if it costs less than local
    pref, count = preferences(limit, e_tr, ok)
    asked[:] = 0.0
    used[:] = 0.0
    z[:] = 0
    for n in range(n_count):
        if count[n] > 0:
            asked[pref[n, 0]] += hz[n, pref[n, 0]]
    proposals = np.zeros(n_count, np.int64)  # how many UAVs each UE has asked so far
    for _ in range(rounds):
        proposed = False
        for n in range(n_count):
            if z[n] == 0 and proposals[n] < count[n]:
                z[n] = pref[n, proposals[n]] + 1
                proposals[n] += 1
                proposed = True
        if not proposed:
            break
        for m in range(m_count):
            used[m] = keep(m, z, limit, e_tr, hz, capacity[m])


def energies(z: np.ndarray, e_local: np.ndarray, local_ok: np.ndarray, e_tr: np.ndarray) -> np.ndarray:
    """E_n (N,) of an assignment: its UAV's E^Tr, or E^C where it runs locally (``inf`` if that is too late)."""
    local = np.where(local_ok, e_local, np.inf)
    uav = e_tr[np.arange(len(z)), np.maximum(z - 1, 0)]
    return np.where(z > 0, uav, local)


def optimal(
    e_local: np.ndarray, local_ok: np.ndarray, e_tr: np.ndarray, ok: np.ndarray, hz: np.ndarray, capacity: np.ndarray
) -> np.ndarray:
    """The assignment z (N,) of least total UE energy under the capacities: an integer program (HiGHS).

    Binary ``x_{n,m}`` for each UAV that can take UE n (``ok``) and ``y_n`` for local: ``sum_m x_{n,m} + y_n = 1``,
    ``sum_n f_{n,m} x_{n,m} <= F^max_m`` (finite capacities only), minimizing ``sum E^Tr x + sum E^C y``. Local is
    always a bin; where it misses the deadline its cost is raised above any assignment's total, so a UE runs late
    only where no UAV can take it."""
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    n_count = e_tr.shape[0]
    late = float(np.abs(e_local).sum() + np.abs(np.where(ok, e_tr, 0.0)).sum() + 1.0)
    pairs = np.argwhere(ok)  # (P, 2): n, m
    p = len(pairs)
    cost = np.concatenate((e_tr[pairs[:, 0], pairs[:, 1]], np.where(local_ok, e_local, e_local + late)))
    rows = np.concatenate((pairs[:, 0], np.arange(n_count)))
    one = coo_matrix((np.ones(p + n_count), (rows, np.arange(p + n_count))), shape=(n_count, p + n_count))
    constraints = [LinearConstraint(one, 1.0, 1.0)]
    finite = np.flatnonzero(np.isfinite(capacity))
    if len(finite) and p:
        index = {m: i for i, m in enumerate(finite)}
        keep = np.isin(pairs[:, 1], finite)
        uav_rows = np.array([index[m] for m in pairs[keep, 1]], np.int64)
        load = coo_matrix(
            (hz[pairs[keep, 0], pairs[keep, 1]], (uav_rows, np.flatnonzero(keep))), shape=(len(finite), p + n_count)
        )
        constraints.append(LinearConstraint(load, -np.inf, capacity[finite]))
    result = milp(
        cost, constraints=constraints, integrality=np.ones(p + n_count), bounds=Bounds(0.0, 1.0), options={"mip_rel_gap": 0.0}
    )
    if result.x is None:
        raise RuntimeError(f"offloading='optimal': HiGHS found no assignment ({result.message})")
    x = np.round(result.x).astype(np.int64)
    z = np.zeros(n_count, np.int64)
    chosen = np.flatnonzero(x[:p])
    z[pairs[chosen, 0]] = pairs[chosen, 1] + 1
    return z


def decide(
    mode: str,
    e_local: np.ndarray,
    local_ok: np.ndarray,
    e_tr: np.ndarray,
    ok: np.ndarray,
    hz: np.ndarray,
    capacity: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One slot's offloading by ``mode`` (one of :data:`OFFLOADING`): z (N,), E_n (N,), the Hz each UAV is asked for
    and the Hz it gives (M,)."""
    n_count, m_count = e_tr.shape
    z, asked, used = np.zeros(n_count, np.int64), np.zeros(m_count), np.zeros(m_count)
    assign(e_local, local_ok, e_tr, ok, hz, capacity, 1 if mode == "argmin" else n_count * m_count, z, asked, used)
    if mode == "optimal":
        z = optimal(e_local, local_ok, e_tr, ok, hz, capacity)
        given = np.where(z > 0, hz[np.arange(n_count), np.maximum(z - 1, 0)], 0.0)
        used[:] = np.bincount(z, weights=given, minlength=m_count + 1)[1:]
    return z, energies(z, e_local, local_ok, e_tr), asked, used


def mean_demand(config: MecConfig, slots: int = 1000, seed: int = 0) -> float:
    """A mean slot's demand of one UAV's UEs, Hz: what the UEs that offload to it under eq. 31 ask (eq. 32), over
    ``slots`` random slots (a UE layout, the UAVs anywhere, the UEs' tasks, all uniform) and the M UAVs: the unit of
    the capacities that scripts/matching_gap.py and scripts/capacity_table.py try."""
    from sb3_mat.envs import system_model as sm

    c, rng = config, np.random.default_rng(seed)
    rho, total = sm.snr_coefficient(c.g0, c.G0, c.noise_dbm), 0.0
    for _ in range(slots):
        ues, uavs = rng.uniform(0.0, c.side_length, (c.num_ues, 2)), rng.uniform(0.0, c.side_length, (c.num_uavs, 2))
        bits = 1000.0 * rng.uniform(*c.task_kbits, c.num_ues)
        cycles = bits * rng.uniform(*c.cycles_per_bit, c.num_ues)
        options = sm.slot_options(c, rho, ues, uavs, bits, cycles)
        with np.errstate(divide="ignore", invalid="ignore"):
            hz = sm.uav_cpu_allocation(cycles, options[3], c.slot_duration)
        total += decide("argmin", *sm.decision_inputs(c, options), hz, np.full(c.num_uavs, np.inf))[2].sum()
    return total / (slots * c.num_uavs)


__all__ = ["OFFLOADING", "assign", "decide", "energies", "keep", "mean_demand", "optimal", "preferences"]
