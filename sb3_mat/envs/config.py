"""The scenario's parameters: one frozen dataclass with the paper's defaults (Table III).

Every field is validated when the dataclass is built; an invalid value raises
:class:`ValueError` naming the field, the value and what is allowed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from sb3_mat.common.files import short_repr
from sb3_mat.envs.geometry import ACTION_ENCODINGS, PAPER_UAV_STARTS, default_uav_starts
from sb3_mat.envs.matching import OFFLOADING

UE_LAYOUTS = ("fixed", "random")
REWARD_HORIZONS = ("slot", "episode")
OBS_OTHERS = ("list", "probes")
# The range each field may take: wide around the paper's values (several orders of magnitude for the
# physical constants), and narrow enough that both backends stay finite and agree on every quantity they
# compute (tests/test_config_bounds.py draws configs across these ranges). (low, high), both included.
BOUNDS: dict[str, tuple[float, float]] = {
    "num_uavs": (1, 64),
    "num_ues": (1, 10_000),
    "num_slots": (1, 10_000),
    "side_length": (1.0, 1e5),
    "max_flight": (1e-3, 1e5),
    "coverage_radius": (1e-3, 1e5),
    "min_separation": (0.0, 1e4),
    "altitude": (1.0, 1e4),
    "bandwidth": (1e3, 1e10),
    "tx_power": (1e-6, 1e3),
    "noise_dbm": (-200.0, 30.0),
    "energy_coeff": (1e-35, 1e-20),
    "energy_exponent": (1.0, 5.0),
    "g0": (1e-12, 1.0),
    "G0": (1e-3, 1e3),
    "slot_duration": (1e-3, 1e3),
    "task_kbits": (1e-3, 1e5),
    "cycles_per_bit": (1.0, 1e5),
    "ue_cpu_hz": (1e6, 1e12),
    "penalty": (0.0, 1e6),
    "uav_energy_weight": (0.0, 1e6),
    "uav_cpu_hz": (1e3, 1e15),
}


def _fail(name: str, value: Any, allowed: str) -> None:
    raise ValueError(f"MecConfig.{name}={short_repr(value)} is invalid: allowed {allowed}")


# Fields that left MecConfig, with the value that their absence means: the run folders written before still load.
RETIRED: dict[str, Any] = {"reward_credit": "shared"}  # difference rewards did not help (docs/experiments.md)


@dataclass(frozen=True)
class MecConfig:
    """System-model parameters of the multi-UAV MEC scenario (docs/MODEL.md, paper Table III).

    :param num_uavs: M, the number of UAVs (agents).
    :param num_ues: N, the number of ground UEs.
    :param num_slots: T, the number of time slots in an episode.
    :param side_length: l^max, the side of the square area, m.
    :param max_flight: d^max, the farthest a UAV flies in one slot, m.
    :param coverage_radius: R^max, the horizontal coverage radius of a UAV, m.
    :param min_separation: R^u, the least allowed horizontal distance between two UAVs, m.
    :param altitude: H, the UAVs' flight altitude, m.
    :param bandwidth: B, the channel bandwidth, Hz.
    :param tx_power: P_n, the UE transmit power, W.
    :param noise_dbm: sigma^2, the noise power, dBm.
    :param energy_coeff: k_n, the UE's effective switched-capacitance coefficient.
    :param energy_exponent: v_n, the exponent of the UE's CPU energy model.
    :param g0: g_0, the channel power gain at the 1 m reference distance.
    :param G0: G_0, the constant of the channel model (about 2.2846).
    :param slot_duration: T^max, the length of a slot and the deadline of its task, s.
    :param task_kbits: ``(low, high)`` of D_n / 1000, drawn uniformly each slot, kilobits.
    :param cycles_per_bit: ``(low, high)`` of F_n / D_n, drawn uniformly each slot, cycles/bit.
    :param ue_cpu_hz: f^l, the UE's local CPU frequency, Hz (the paper gives none); at least the largest task's cycles
        per ``slot_duration``, so that every UE can always run its task itself.
    :param penalty: p, the penalty of a UAV that would leave the area or come too close, reward units.
    :param uav_energy_weight: w >= 0: each UAV's reward less ``w E^fly_m / E^hover``, its propulsion energy this slot
        (:func:`~sb3_mat.envs.system_model.propulsion_energy`, in ``info["flight_energy"]`` whatever w) over a
        hovering slot's; 0 (the paper): not in the reward.
    :param uav_cpu_hz: F^max_m, the Hz a UAV gives the UEs it takes in one slot, in all: one value, one per UAV, or
        ``None`` for unlimited (the paper). Each UE uses eq. 32's ``F_n / (T^max - T^Tr_{n,m})`` of it.
    :param offloading: who offloads where (:mod:`~sb3_mat.envs.matching`): ``"argmin"`` (eq. 31; a full UAV keeps the
        UEs that save the most energy per Hz, the others run locally), ``"matching"`` (deferred acceptance: a UE turned
        down asks its next UAV) or ``"optimal"`` (least total UE energy, an integer program; the numpy step).
    :param obs_uav_load: append the own load of the last slot, ``a / (a + F^max)`` with ``a`` the Hz the UEs asked
        of the UAV (0.5: asked for exactly its capacity; opt-in, needs ``uav_cpu_hz``).
    :param uav_starts: ``M`` start positions ``(X, Y)`` in metres, or ``None`` for :func:`default_uav_starts`.
    :param ue_layout: ``"fixed"`` (drawn once from ``layout_seed``) or ``"random"`` (drawn on every reset).
    :param layout_seed: the seed of the fixed UE layout.
    :param obs_served: the paper's block of ``S_n / T`` for every UE (True); False leaves it out, so that the
        observation's length does not depend on N (with ``obs_coverage``, which sums over the UEs instead).
    :param obs_time: append ``t / T`` to each observation (opt-in, not in the paper).
    :param obs_ue_positions: append the UE positions ``x_n / L, y_n / L`` to each observation (opt-in).
    :param obs_relative_ues: append each UE's position relative to the observing UAV,
        ``(x_n - X_m) / L, (y_n - Y_m) / L`` (opt-in; in [-1, 1]).
    :param obs_coverage: append what the UAV would cover from probe points around it and where the
        other UAVs are (opt-in; :func:`~sb3_mat.envs.system_model.coverage_features`, docs/MODEL.md).
    :param coverage_rings: the radii of ``obs_coverage``'s probe rings around the UAV, in units of d^max.
    :param coverage_directions: the probes per ring (evenly spaced headings, the first east).
    :param action_encoding: ``"polar"`` (the paper: heading ``pi (a_0 + 1)``, distance
        ``d^max (a_1 + 1) / 2``) or ``"cartesian"`` (the action is the move ``(dx, dy) / d^max``,
        shortened to length 1), see docs/MODEL.md "Action and motion".
    :param obs_others: how a UAV sees the other UAVs: ``"list"`` (the paper's distances to each and the M loads, and
        with ``obs_coverage`` each one's offset) or ``"probes"`` (opt-in, needs ``obs_coverage``): for every probe
        point how crowded it is by the other UAVs, and the own load's f^u weight, so that nothing in the observation
        depends on M or on the order of the UAVs (docs/MODEL.md, "Other UAVs as probe sums").
    :param random_starts: the probability that a reset draws the UAVs' start positions uniformly over the area (at
        least R^u apart) instead of ``uav_starts`` (0: never, the paper). A training distribution, exploring starts:
        validation and evaluation fly ``uav_starts`` (:meth:`as_evaluated`).
    :param obs_nearest_ues: append, for the K nearest UEs of the observing UAV (K = this, 0: none), nearest first, what
        it can tell of each: its offset ``(x_n - X_m) / L, (y_n - Y_m) / L``, ``S_n / T``, its f^e weight (the
        coverage sums' ``w_n``) and whether another UAV covers it now (1 or 0): a set of K tokens whose size does not
        depend on N, for a permutation-invariant encoder (``policy_kwargs`` ``set_encoder``, docs/MODEL.md).
    :param fairness_exponent: the power of f^e in the reward, ``f^u (f^e)^k / mean(E)`` (1: the paper's eq. 26;
        opt-in, a learner's objective that weights fairness more, see docs/MODEL.md "Fairness and reward").
    :param reward_horizon: ``"slot"`` (the paper): each slot's reward is that slot's ``f^u_t (f^e_t)^k / mean(E_t)``;
        ``"episode"`` (opt-in): it is how much the slot raised the episode's objective so far, ``J_t - J_{t-1}`` with
        ``J_t = f^u_t (f^e_t)^k / mean(E over the UEs and slots 1..t)`` and ``J_0 = 0``, so an episode's rewards sum
        to ``J_T``: f^e and f^u at T over the episode's mean UE energy, what evaluation scores (docs/MODEL.md).
    :param reward_energy_exponent: j, the power of the mean UE energy in the reward (1: the paper): ``f^u (f^e)^k /
        E * (E_ref / E)^(j - 1)``, ``E_ref`` the energy of a mean task run locally (:attr:`local_task_energy`);
        opt-in, a learner's objective that weights the energy more (docs/MODEL.md).
    :param fairness_schedule: ``None`` (the reward's fairness exponent is ``fairness_exponent`` throughout) or
        ``(k_start, episodes)``: a training curriculum over the copy's own resets, the exponent ``k_start`` in its
        first episode and moving linearly to ``fairness_exponent`` over its first ``episodes`` episodes, then kept
        there (opt-in); or knots ``((0, k_0), (e_1, k_1), ..., (e_n, fairness_exponent))``, episodes increasing
        from 0: the exponent linear between knots, ``fairness_exponent`` from ``e_n`` on (a curriculum of phases).
        A training distribution, like ``random_starts``: validation and evaluation score with ``fairness_exponent``
        (:meth:`as_evaluated`).
    :param saving_exponent: j > 0 (with ``reward_horizon="episode"``): the episode objective is ``J_t = (N T / E_ref)
        f^u_t (f^e_t)^k sigma_t^j``, ``sigma_t`` the share of the UEs' local energy over slots 1..t that offloading
        saved, in place of the mean UE energy; 0: off (docs/MODEL.md).
    """

    num_uavs: int = 4
    num_ues: int = 50
    num_slots: int = 20
    side_length: float = 100.0
    max_flight: float = 20.0
    coverage_radius: float = 20.0
    min_separation: float = 1.0
    altitude: float = 50.0
    bandwidth: float = 10e6
    tx_power: float = 0.1
    noise_dbm: float = -90.0
    energy_coeff: float = 1e-28
    energy_exponent: float = 3.0
    g0: float = 1.42e-4
    G0: float = 2.2846
    slot_duration: float = 1.0
    task_kbits: tuple[float, float] = (10.0, 14.0)
    cycles_per_bit: tuple[float, float] = (1800.0, 2000.0)
    ue_cpu_hz: float = 1e9
    penalty: float = 10.0
    uav_starts: tuple[tuple[float, float], ...] | None = field(default=None)
    ue_layout: str = "fixed"
    layout_seed: int = 0
    obs_served: bool = True
    obs_time: bool = False
    obs_ue_positions: bool = False
    obs_relative_ues: bool = False
    obs_coverage: bool = False
    coverage_rings: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0)
    coverage_directions: int = 8
    action_encoding: str = "polar"
    obs_others: str = "list"
    random_starts: float = 0.0
    fairness_exponent: float = 1.0
    obs_nearest_ues: int = 0
    reward_horizon: str = "slot"
    reward_energy_exponent: float = 1.0
    fairness_schedule: tuple[float, int] | tuple[tuple[int, float], ...] | None = None
    saving_exponent: float = 0.0
    uav_energy_weight: float = 0.0
    uav_cpu_hz: float | tuple[float, ...] | None = None
    offloading: str = "argmin"
    obs_uav_load: bool = False

    def __post_init__(self) -> None:
        for name in ("num_uavs", "num_ues", "num_slots"):
            value = getattr(self, name)
            lo, hi = BOUNDS[name]
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
                _fail(name, value, f"an integer in [{lo}, {hi}]")
        for name in (
            "side_length", "max_flight", "coverage_radius", "min_separation", "altitude", "bandwidth", "tx_power",
            "noise_dbm", "energy_coeff", "energy_exponent", "g0", "G0", "slot_duration", "ue_cpu_hz", "penalty",
            "uav_energy_weight",
        ):  # fmt: skip
            value = getattr(self, name)
            lo, hi = BOUNDS[name]
            if not _is_real(value) or not math.isfinite(value) or not lo <= value <= hi:
                _fail(name, value, f"a number in [{lo:g}, {hi:g}]")
        for name in ("task_kbits", "cycles_per_bit"):
            value = getattr(self, name)
            lo, hi = BOUNDS[name]
            ok = (
                isinstance(value, Sequence)
                and len(value) == 2
                and all(_is_real(v) and math.isfinite(v) for v in value)
                and lo <= value[0] <= value[1] <= hi
            )
            if not ok:
                _fail(name, value, f"a pair (low, high) with {lo:g} <= low <= high <= {hi:g}")
            object.__setattr__(self, name, (float(value[0]), float(value[1])))
        if self.ue_layout not in UE_LAYOUTS:
            _fail("ue_layout", self.ue_layout, f"one of {UE_LAYOUTS}")
        if isinstance(self.layout_seed, bool) or not isinstance(self.layout_seed, (int, np.integer)) or self.layout_seed < 0:
            _fail("layout_seed", self.layout_seed, "an integer >= 0")
        self._check_view()
        self._check_starts()
        self._check_capacity()
        need = 1000.0 * self.task_kbits[1] * self.cycles_per_bit[1] / self.slot_duration  # the largest task, locally
        if self.ue_cpu_hz < need:
            _fail(
                "ue_cpu_hz", self.ue_cpu_hz, f">= {need:.4g} Hz: the largest task (task_kbits={self.task_kbits}, "
                f"cycles_per_bit={self.cycles_per_bit}) must run locally within slot_duration={self.slot_duration:g} s, "
                "so that a UE no UAV takes can always run its task"
            )  # fmt: skip

    def _check_capacity(self) -> None:
        cap, (lo, hi) = self.uav_cpu_hz, BOUNDS["uav_cpu_hz"]
        if cap is not None:
            values = list(cap) if isinstance(cap, Sequence) and not isinstance(cap, str) else [cap]
            if len(values) not in (1, self.num_uavs) or not all(
                _is_real(v) and math.isfinite(v) and lo <= v <= hi for v in values
            ):
                _fail("uav_cpu_hz", cap, f"None, or one or {self.num_uavs} (num_uavs) numbers in [{lo:g}, {hi:g}] Hz")
            object.__setattr__(self, "uav_cpu_hz", float(values[0]) if len(values) == 1 else tuple(map(float, values)))
        if self.offloading not in OFFLOADING:
            _fail("offloading", self.offloading, f"one of {OFFLOADING}")
        if not isinstance(self.obs_uav_load, (bool, np.bool_)):
            _fail("obs_uav_load", self.obs_uav_load, "True or False")
        if self.obs_uav_load and cap is None:
            _fail("obs_uav_load", self.obs_uav_load, "False when uav_cpu_hz=None (an unlimited UAV has no load to see)")

    @property
    def capacity(self) -> np.ndarray:
        """F^max_m as a float64 array (M,), ``inf`` where unlimited."""
        cap = np.inf if self.uav_cpu_hz is None else self.uav_cpu_hz
        return np.broadcast_to(np.asarray(cap, dtype=np.float64), (self.num_uavs,)).copy()

    def _check_view(self) -> None:
        """The fields of what an agent sees and how its actions are written."""
        if self.action_encoding not in ACTION_ENCODINGS:
            _fail("action_encoding", self.action_encoding, f"one of {ACTION_ENCODINGS}")
        self._check_reward()
        if self.obs_others not in OBS_OTHERS:
            _fail("obs_others", self.obs_others, f"one of {OBS_OTHERS}")
        if self.obs_others == "probes" and not self.obs_coverage:
            _fail("obs_others", self.obs_others, "'list' when obs_coverage=False ('probes' sums over the coverage probes)")
        p = self.random_starts
        if isinstance(p, bool) or not isinstance(p, (int, float, np.floating)) or not 0 <= p <= 1:
            _fail("random_starts", p, "a probability in [0, 1]")
        for name in ("obs_served", "obs_time", "obs_ue_positions", "obs_relative_ues", "obs_coverage"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                _fail(name, getattr(self, name), "True or False")
        rings = self.coverage_rings
        if not (
            isinstance(rings, Sequence)
            and not isinstance(rings, str)
            and 1 <= len(rings) <= 16
            and all(_is_real(r) and math.isfinite(r) and 0 < r <= 100 for r in rings)
        ):
            _fail("coverage_rings", rings, "1 to 16 radii in (0, 100], in units of max_flight")
        object.__setattr__(self, "coverage_rings", tuple(float(r) for r in rings))
        d = self.coverage_directions
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 1 <= d <= 64:
            _fail("coverage_directions", d, "an integer in [1, 64]")
        k_ues = self.obs_nearest_ues
        if isinstance(k_ues, bool) or not isinstance(k_ues, (int, np.integer)) or not 0 <= k_ues <= self.num_ues:
            _fail("obs_nearest_ues", k_ues, f"an integer in [0, {self.num_ues}] (num_ues)")

    def _check_reward(self) -> None:
        """The fields of the reward a learner gets (the scenario itself is the same for every one of them)."""
        if self.reward_horizon not in REWARD_HORIZONS:
            _fail("reward_horizon", self.reward_horizon, f"one of {REWARD_HORIZONS}")
        for name in ("fairness_exponent", "reward_energy_exponent"):
            k = getattr(self, name)
            if isinstance(k, bool) or not isinstance(k, (int, float, np.floating)) or not (np.isfinite(k) and 0 < k <= 10):
                _fail(name, k, "a number in (0, 10]")
        if self.fairness_schedule is not None:
            object.__setattr__(self, "fairness_schedule", self._checked_schedule(self.fairness_schedule))
        j = self.saving_exponent
        if isinstance(j, bool) or not isinstance(j, (int, float, np.floating)) or not (np.isfinite(j) and 0 <= j <= 10):
            _fail("saving_exponent", j, "a number in [0, 10] (0: off)")
        if j > 0 and (self.reward_horizon != "episode" or self.reward_energy_exponent != 1):
            _fail(
                "saving_exponent",
                j,
                "0 unless reward_horizon='episode' and reward_energy_exponent=1 (the episode "
                "objective's energy term is then the share of the UEs' local energy saved)",
            )

    def _check_starts(self) -> None:
        starts = self.uav_starts
        if starts is None:
            starts = default_uav_starts(self.num_uavs, self.side_length)
        try:
            arr = np.asarray(starts, dtype=np.float64)
        except (TypeError, ValueError):
            _fail("uav_starts", starts, f"a sequence of {self.num_uavs} (X, Y) pairs")
        if arr.shape != (self.num_uavs, 2):
            _fail("uav_starts", starts, f"{self.num_uavs} (X, Y) pairs (num_uavs={self.num_uavs}), got shape {arr.shape}")
        if not np.isfinite(arr).all() or (arr < 0).any() or (arr > self.side_length).any():
            _fail("uav_starts", starts, f"points inside [0, {self.side_length}]^2 (side_length)")
        if self.num_uavs > 1:
            gap = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=-1)
            gap[np.diag_indices(self.num_uavs)] = np.inf
            i, j = np.unravel_index(np.argmin(gap), gap.shape)
            if gap[i, j] < self.min_separation:
                _fail(
                    "uav_starts",
                    starts,
                    f"points pairwise at least min_separation={self.min_separation} m apart "
                    f"(UAV {i} and UAV {j} are {gap[i, j]:.3g} m apart)",
                )
        if self.uav_starts is not None:
            object.__setattr__(self, "uav_starts", tuple((float(x), float(y)) for x, y in arr))

    @property
    def start_positions(self) -> np.ndarray:
        """The UAV start positions as a float64 array of shape (M, 2), in metres."""
        starts = self.uav_starts if self.uav_starts is not None else default_uav_starts(self.num_uavs, self.side_length)
        return np.array(starts, dtype=np.float64)

    @property
    def local_task_energy(self) -> float:
        """A UE's energy to run a task of mean size and work locally, ``k_n (f^l)^(v - 1) F-bar`` (J): the reference
        ``E_ref`` of ``reward_energy_exponent``."""
        mean_cycles = 1000.0 * float(np.mean(self.task_kbits)) * float(np.mean(self.cycles_per_bit))
        return self.energy_coeff * self.ue_cpu_hz ** (self.energy_exponent - 1.0) * mean_cycles

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> MecConfig:
        """Build a config from keyword arguments, naming any unknown field."""
        known = {f.name for f in fields(cls)}
        for name, kept in RETIRED.items():  # a field that left: its one remaining value reads as its absence
            if name in kwargs:
                if kwargs[name] != kept:
                    _fail(name, kwargs[name], f"{kept!r} only: the field was removed (docs/experiments.md), leave it out")
                del kwargs[name]
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown MecConfig field(s) {unknown}: allowed fields are {sorted(known)}")
        return cls(**kwargs)

    @classmethod
    def resolve(cls, config: MecConfig | None = None, **fields: Any) -> MecConfig:
        """``config`` with ``fields`` applied, or a new config from ``fields`` when ``config`` is None."""
        if config is None:
            return cls.from_kwargs(**fields)
        return config.replace(**fields) if fields else config

    def as_evaluated(self) -> MecConfig:
        """The scenario as validation and evaluation fly it: every episode from ``uav_starts`` (``random_starts`` 0)
        and scored with ``fairness_exponent`` (no ``fairness_schedule``)."""
        if self.random_starts == 0 and self.fairness_schedule is None:
            return self
        return self.replace(random_starts=0.0, fairness_schedule=None)

    def _checked_schedule(self, schedule: Any) -> tuple[float, int] | tuple[tuple[int, float], ...]:
        """``fairness_schedule`` checked and normalized: a pair ``(k_start, episodes)`` or knots ``(episode,
        exponent)`` from episode 0, episodes increasing, the last exponent ``fairness_exponent``."""

        def episode(e: Any, least: int) -> bool:
            return bool(isinstance(e, (int, np.integer)) and not isinstance(e, bool) and e >= least)

        def exponent(k: Any) -> bool:
            return bool(_is_real(k) and math.isfinite(k) and 0 < k <= 10)

        allowed = (
            "None, a pair (k_start in (0, 10], episodes an integer >= 1) or knots ((0, k_0), ..., (e_n, "
            f"fairness_exponent={self.fairness_exponent:g})), episodes increasing, exponents in (0, 10]"
        )
        if not isinstance(schedule, Sequence) or isinstance(schedule, str):
            _fail("fairness_schedule", schedule, allowed)
        if len(schedule) == 2 and not isinstance(schedule[0], Sequence):  # the pair
            if not (exponent(schedule[0]) and episode(schedule[1], 1)):
                _fail("fairness_schedule", schedule, allowed)
            return float(schedule[0]), int(schedule[1])
        knots = [tuple(knot) if isinstance(knot, Sequence) and not isinstance(knot, str) else () for knot in schedule]
        ok = (
            len(knots) >= 2
            and all(len(knot) == 2 and episode(knot[0], 0) and exponent(knot[1]) for knot in knots)
            and knots[0][0] == 0
            and all(a[0] < b[0] for a, b in itertools.pairwise(knots))
            and abs(knots[-1][1] - self.fairness_exponent) <= 1e-9
        )
        if not ok:
            _fail("fairness_schedule", schedule, allowed)
        return tuple((int(e), float(k)) for e, k in knots)

    def fairness_exponent_at(self, episode: int) -> float:
        """The reward's fairness exponent in a copy's ``episode``-th episode (0: its first), by ``fairness_schedule``."""
        schedule = self.fairness_schedule
        if schedule is None:
            return self.fairness_exponent
        if not isinstance(schedule[0], tuple):  # (k_start, episodes): the knots (0, k_start), (episodes, k)
            schedule = ((0, schedule[0]), (int(schedule[1]), self.fairness_exponent))
        knots = np.asarray(schedule, dtype=np.float64)  # (n, 2): episode, exponent
        return float(np.interp(episode, knots[:, 0], knots[:, 1]))  # the last exponent after the last knot

    def replace(self, **changes: Any) -> MecConfig:
        """A copy with ``changes`` applied (validated like a new config)."""
        return MecConfig.from_kwargs(**{**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python fields (lists for tuples), fit for YAML and JSON."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, tuple):
                value = [list(v) if isinstance(v, tuple) else v for v in value]
            out[f.name] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MecConfig:
        """Inverse of :meth:`to_dict`."""
        data = dict(data)
        for name in ("task_kbits", "cycles_per_bit", "coverage_rings"):
            if name in data and data[name] is not None:
                data[name] = tuple(data[name])
        if data.get("uav_starts") is not None:
            data["uav_starts"] = tuple(tuple(p) for p in data["uav_starts"])
        return cls.from_kwargs(**data)


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


__all__ = ["ACTION_ENCODINGS", "BOUNDS", "OBS_OTHERS", "PAPER_UAV_STARTS", "UE_LAYOUTS", "MecConfig", "default_uav_starts"]
