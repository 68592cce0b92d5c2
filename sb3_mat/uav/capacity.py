"""The planners under finite UAV capacity (``MecConfig.uav_cpu_hz``): which UEs a UAV takes, planned with a mean
task (each UE's D_n and F_n at their means), by the env's own rules (:mod:`sb3_mat.envs.matching`).

GREEDY places the UAVs one after another: each scores a candidate point by the open UEs it would take there, those
in range that save the most energy per Hz while their Hz fit (the rule a full UAV keeps its askers by), and leaves
the others open for the next UAV. ROLLOUT scores each completed episode by the offloading rule of the scenario,
``"argmin"`` or ``"matching"``, compiled (``"optimal"`` is planned as ``"matching"``: an integer program per
candidate slot would cost minutes a layout).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from sb3_mat.envs import fast_slot
from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.matching import mean_demand
from sb3_mat.uav.baselines import make_baseline
from sb3_mat.uav.episodes import EpisodeMetrics, run_episodes


class MeanTask:
    """A UE's options for a task of mean size and work, by horizontal squared distance to a UAV."""

    def __init__(self, config: MecConfig) -> None:
        c = config
        self.config = c
        self.rho = sm.snr_coefficient(c.g0, c.G0, c.noise_dbm)
        self.bits = 1000.0 * float(np.mean(c.task_kbits))  # E[D_n]
        self.cycles = self.bits * float(np.mean(c.cycles_per_bit))  # E[F_n]
        time, energy = sm.local_execution(np.array(self.cycles), c.ue_cpu_hz, c.energy_coeff, c.energy_exponent)
        self.local_energy, self.local_ok = float(energy), bool(time <= c.slot_duration)
        self.capacity = c.capacity

    def options(self, dist2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """E^Tr, whether the UAV can take the task (in range, in time) and the Hz it gives it (eq. 32), each of
        ``dist2``'s shape."""
        c = self.config
        rate = sm.uplink_rate(np.sqrt(dist2), c.bandwidth, c.tx_power, self.rho, c.altitude)
        t_tr = self.bits / rate
        ok = (dist2 <= c.coverage_radius**2) & (t_tr < c.slot_duration)
        return c.tx_power * t_tr, ok, np.where(ok, self.cycles / np.where(ok, c.slot_duration - t_tr, 1.0), 0.0)

    def taken(self, dist2: np.ndarray, open_ues: np.ndarray, m: int) -> np.ndarray:
        """Which open UEs (mask ``open_ues``, broadcast to ``dist2``'s (..., N)) UAV m takes at squared distances
        ``dist2`` (..., N): those it can take, by energy saved per Hz, while they fit in its capacity."""
        e_tr, ok, hz = self.options(dist2)
        limit = self.local_energy if self.local_ok else np.inf
        fits = ok & open_ues & (e_tr < limit)
        saving = np.where(fits, (limit - e_tr) / np.where(fits, hz, 1.0), -np.inf)
        shape = dist2.shape
        taken = np.zeros((int(np.prod(shape[:-1])), shape[-1]), bool)
        fast_slot.fill_by_saving(saving.reshape(taken.shape), hz.reshape(taken.shape), float(self.capacity[m]), taken)
        return taken.reshape(shape)

    def outcome(self, dist2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For squared distances (B, M, N) of B candidate slots: the UEs served (B, N), the UAVs' counts (B, M) and
        the UEs' energy (B,), by the scenario's offloading rule."""
        c = self.config
        e_tr, ok, hz = self.options(np.ascontiguousarray(np.swapaxes(dist2, 1, 2)))  # (B, N, M)
        b, n, m = e_tr.shape
        z = np.zeros((b, n), np.int64)
        rounds = 1 if c.offloading == "argmin" else n * m
        local_ok = np.full(n, self.local_ok)
        fast_slot.assign_batch(np.full(n, self.local_energy), local_ok, e_tr, ok, hz, self.capacity, rounds, z)
        served = z > 0
        uav = np.take_along_axis(e_tr, np.maximum(z - 1, 0)[..., None], axis=2)[..., 0]
        energy = np.where(served, uav, self.local_energy).sum(axis=-1)
        load = np.stack([(z == j + 1).sum(axis=-1) for j in range(m)], axis=-1)
        return served, load, energy


METRICS = ("f^e at T", "UE energy / RANDOM", "tasks offloaded", "flight energy (kJ)")


def figures(flown: list[EpisodeMetrics], random: EpisodeMetrics) -> tuple[float, float, float, float]:
    """The four figures of the table, pooled over ``flown`` (one per run, or one baseline)."""
    fe = float(np.mean([m.fairness_ue[:, -1].mean() for m in flown]))
    energy = float(np.mean([m.total_energy.mean() for m in flown]) / random.total_energy.mean())
    offloaded = float(np.mean([m.offloaded.mean() for m in flown]))
    flight = float(np.mean([m.flight_energy.sum(axis=1).mean() for m in flown]) / 1e3)
    return fe, energy, offloaded, flight


def fly_runs(
    runs: Sequence[Path], config: MecConfig, episodes: int, name: str, best: bool = True, trusted: bool = False
) -> list[EpisodeMetrics]:
    """Each run's best (or final) model on ``config`` in the run's own view (its observation blocks), ``episodes``
    episodes."""
    from sb3_mat.uav.experiments import load_model
    from sb3_mat.zoo.runs import load_env_config, run_env_name

    out = []
    for run in runs:
        env_name = run_env_name(run)
        view = load_env_config(run, env_name).as_evaluated()
        own = view.replace(uav_cpu_hz=config.uav_cpu_hz, offloading=config.offloading)
        model = load_model(run / ("best_model.zip" if best else f"{env_name}.zip"), own, trusted=trusted)
        out.append(run_episodes(model, own, episodes, seed=0, name=name))
    return out


Rows = dict[str, dict[float | None, tuple[float, ...]]]


def capacity_rows(
    num_uavs: int,
    capacities: Sequence[float],
    episodes: int = 20,
    trained: dict[float | None, Sequence[Path]] | None = None,
    rollout: bool = False,
    best: bool = True,
    trusted: bool = False,
) -> tuple[Rows, float]:
    """The policies' :data:`METRICS` on the paper's layout at each capacity (``None``: unlimited, then each of
    ``capacities`` times :func:`~sb3_mat.envs.matching.mean_demand`), ``offloading="matching"``: RANDOM, GREEDY, ROLLOUT
    (if ``rollout``), and the runs of ``trained`` (capacity factor, ``None`` for none: runs), those trained without
    capacity at every capacity (their best models, or final ones). Returns the rows by policy and capacity factor, and
    the demand (Hz)."""
    from sb3_mat.uav.experiments import layout_of

    base = MecConfig(num_uavs=num_uavs, offloading="matching")
    demand, trained = mean_demand(base), trained or {}
    rows: Rows = {}
    for factor in tqdm([None, *capacities], desc="capacities", unit="capacity", leave=False, disable=None):
        config = base if factor is None else base.replace(uav_cpu_hz=factor * demand)
        ues = layout_of(config)
        random = run_episodes(make_baseline("RANDOM", config, ues, seed=0), config, episodes, seed=0, name="RANDOM")
        for name in ["RANDOM", "GREEDY", *(["ROLLOUT"] if rollout else [])]:
            flown = random if name == "RANDOM" else None
            if flown is None:
                flown = run_episodes(make_baseline(name, config, ues, seed=0), config, episodes, seed=0, name=name)
            rows.setdefault(name, {})[factor] = figures([flown], random)
        if None in trained:
            rows.setdefault("MAT trained without capacity", {})[factor] = figures(
                fly_runs(trained[None], config, episodes, "MAT", best, trusted), random
            )
        if factor is not None and factor in trained:
            rows.setdefault("MAT trained at this capacity", {})[factor] = figures(
                fly_runs(trained[factor], config, episodes, "MAT", best, trusted), random
            )
    return rows, demand


def capacity_table(rows: Rows) -> str:
    """:func:`capacity_rows`' rows as a markdown table."""
    lines = ["| policy | capacity (x demand) | " + " | ".join(METRICS) + " |", "|---" * (len(METRICS) + 2) + "|"]
    for name, by_factor in rows.items():
        for factor, values in by_factor.items():
            cells = " | ".join(f"{v:.3f}" for v in values)
            lines.append(f"| {name} | {'unlimited' if factor is None else f'{factor:g}'} | {cells} |")
    return "\n".join(lines)


def plot_capacity(rows: Rows, capacities: Sequence[float], out: Path) -> None:
    """One panel per figure against capacity (log scale; unlimited drawn at twice the largest)."""
    from sb3_mat.uav.reporting import _figure

    unlimited_at = 2 * max(capacities)
    fig = _figure(figsize=(4.2 * len(METRICS), 4.0), dpi=110, layout="constrained")
    axes = fig.subplots(1, len(METRICS))
    for name, by_factor in rows.items():
        xs = [unlimited_at if f is None else f for f in by_factor]
        order = np.argsort(xs)
        for i, ax in enumerate(axes):
            ax.plot(np.asarray(xs)[order], np.asarray([v[i] for v in by_factor.values()])[order], "o-", label=name)
    ticks = [*sorted(capacities), unlimited_at]
    for ax, metric in zip(axes, METRICS, strict=True):
        ax.set_xscale("log")
        ax.set_xticks(ticks, [*(f"{t:g}" for t in sorted(capacities)), "unlimited"])
        ax.minorticks_off()
        ax.set_xlabel("UAV capacity (x a mean slot's demand)")
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)


__all__ = ["METRICS", "MeanTask", "capacity_rows", "capacity_table", "figures", "fly_runs", "plot_capacity"]
