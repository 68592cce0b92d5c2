"""Figures and the markdown report of an evaluation (the paper's Figs 4-9 and its numbers)."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mat.common.evaluation import mean_ci
from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.rendering import draw_scene, scene_legend
from sb3_mat.uav.episodes import EpisodeMetrics

# What the paper reports at t = T = 20 (docs/MODEL.md, read off its Figs 8-9).
PAPER_RESULTS: dict[int, dict[str, dict[str, str]]] = {
    3: {
        "MAT": {"fairness_ue": "0.85", "fairness_load": "~1.00", "energy_ratio": "~0.68"},
        "CIRCLE": {"fairness_ue": "0.60", "fairness_load": "~1.00", "energy_ratio": "~0.78"},
        "RANDOM": {"fairness_ue": "< 0.40", "fairness_load": "~0.75", "energy_ratio": "1"},
    },
    4: {
        "MAT": {"fairness_ue": "0.90", "fairness_load": "~0.99", "energy_ratio": "~0.59"},
        "CIRCLE": {"fairness_ue": "~0.63", "fairness_load": "~0.98", "energy_ratio": "~0.88"},
        "RANDOM": {"fairness_ue": "~0.50", "fairness_load": "~0.80", "energy_ratio": "1"},
    },
}
COLORS = {
    "MAT": "tab:red",
    "MAT, from demonstrations": "tab:red",
    "MAT, RL only": "tab:orange",
    "ROLLOUT": "tab:purple",
    "GREEDY": "tab:green",
    "CIRCLE": "tab:blue",
    "RANDOM": "tab:gray",
}


def color_of(name: str) -> str | None:
    """The colour of a policy's results: by its group label (``"MAT, RL only (run)"`` -> its label's)."""
    label = name.split(" (")[0]
    return COLORS.get(label, COLORS.get(label.split(",")[0]))


# The bar for "the paper's level": f^e at T per M, f^u at T, and energy relative to RANDOM (the paper's
# ~0.68 and ~0.59 with a little room).
PAPER_LEVEL: dict[int, dict[str, float]] = {
    3: {"fairness_ue": 0.85, "fairness_load": 0.98, "energy_ratio": 0.70},
    4: {"fairness_ue": 0.90, "fairness_load": 0.98, "energy_ratio": 0.62},
}


def paper_level_line(row: dict[str, Any], num_uavs: int) -> str:
    """Figure by figure, whether a result row reaches the paper's level (``PAPER_LEVEL``)."""
    bar = PAPER_LEVEL.get(num_uavs)
    if bar is None:
        return f"The paper reports no results for M = {num_uavs}."
    checks = [
        ("f^e", row["fairness_ue"], ">=", bar["fairness_ue"], row["fairness_ue"] >= bar["fairness_ue"]),
        ("f^u", row["fairness_load"], ">=", bar["fairness_load"], row["fairness_load"] >= bar["fairness_load"]),
        (
            "energy / RANDOM",
            row["energy_ratio_to_random"],
            "<=",
            bar["energy_ratio"],
            row["energy_ratio_to_random"] <= bar["energy_ratio"],
        ),
    ]
    parts = [f"{name} {value:.3f} {op} {target:.2f}: {'yes' if ok else 'no'}" for name, value, op, target, ok in checks]
    return f"{row['policy']} at the paper's level? " + "; ".join(parts) + "."


def _figure(*args: Any, **kwargs: Any) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(*args, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def plot_metrics(results: list[EpisodeMetrics], path: Path, title: str) -> None:
    """f^e, f^u and cumulative UE energy versus slot, mean and 95% band over episodes (Figs 8-9)."""
    fig = _figure(figsize=(13, 3.8), dpi=110)
    axes = fig.subplots(1, 3)
    panels = (("fairness_ue", "$f^e_t$"), ("fairness_load", "$f^u_t$"), ("energy", "UE energy so far (J)"))
    for result in results:
        slots = np.arange(1, result.energy.shape[1] + 1)
        for ax, (key, label) in zip(axes, panels, strict=True):
            values = result.cumulative_energy() if key == "energy" else getattr(result, key)
            mean = values.mean(axis=0)
            half = 1.96 * values.std(axis=0, ddof=1) / np.sqrt(values.shape[0]) if values.shape[0] > 1 else 0 * mean
            color = color_of(result.name)
            ax.plot(slots, mean, label=result.name, color=color, lw=1.8)
            ax.fill_between(slots, mean - half, mean + half, color=color, alpha=0.2)
            ax.set_xlabel("time slot t")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)


TRAJECTORY_COLUMNS = 3  # panels per row of plot_trajectories


def plot_trajectories(results: list[EpisodeMetrics], config: MecConfig, path: Path, title: str) -> None:
    """Each policy's first episode: trajectories and the served-count heat map (Figs 6-7), one colour bar."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    columns = min(len(results), TRAJECTORY_COLUMNS)  # many policies wrap onto more rows
    rows = -(-len(results) // columns)
    fig = _figure(figsize=(4.2 * columns + 0.8, 4.4 * rows), dpi=110, layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, columns)).ravel()
    for ax, result in zip(axes, results, strict=False):
        t = result.energy.shape[1]
        name = textwrap.fill(result.name, 44)  # long labels on more lines, not over the next panel
        flown = np.linalg.norm(np.diff(result.trajectory[0], axis=0), axis=-1)  # (T, M), m per slot
        flight = sm.propulsion_energy(flown, config.slot_duration).sum(axis=0) / 1e3  # each UAV's, kJ
        name += "\nflight energy (kJ), UAV 0, 1, ...: " + ", ".join(f"{e:.2f}" for e in flight)
        draw_scene(ax, config, result.ue_positions, result.served[0], result.trajectory[0], t, title=name, legend=False)
    for ax in axes[len(results) :]:
        ax.set_axis_off()
    # the UEs' colours run over 0..T on every panel (draw_scene's vmin and vmax)
    bar = ScalarMappable(Normalize(0, config.num_slots), "viridis")
    fig.colorbar(bar, ax=list(axes[: len(results)]), label="times served S_n", fraction=0.02, pad=0.01)
    handles, labels = scene_legend(config.num_uavs)
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 8), fontsize=9)
    fig.suptitle(title)
    fig.savefig(path)


def plot_training_curves(
    curves: dict[str, list[np.ndarray]],
    path: Path,
    title: str,
    window: int = 50,
    rl_start: int | None = None,
    fairness: dict[str, list[np.ndarray]] | None = None,
) -> Any:
    """Episode return (per agent) versus training episode, one line per seed, smoothed (Figs 4-5).

    ``rl_start``, if given, is the episode where RL took over from learning from demonstrations
    (the episodes before it were flown by the planner or, in DAgger rounds, by the model): a dashed line.
    ``fairness``, if given (the same labels, f^e at T of each training episode), is drawn in a second panel: runs
    that learn different rewards (``fairness_exponent``, ``reward_horizon``) have returns of different scales, while
    f^e compares them all.
    """
    panels = [(curves, "episode return per agent\n(its own reward)")]
    if fairness is not None:
        panels.append((fairness, "f^e at T of the training episode"))
    fig = _figure(figsize=(6.5 * len(panels), 4), dpi=110)
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    for ax, (series, ylabel) in zip(axes, panels, strict=True):
        shown = 0
        for label, runs in series.items():
            for i, values in enumerate(runs):
                if len(values) == 0:
                    continue
                k = min(window, max(1, len(values) // 5))  # a short run still draws a line, smoothed less
                smooth = np.convolve(values, np.ones(k) / k, mode="valid")
                ax.plot(np.arange(k, len(values) + 1), smooth, lw=1.2, marker="." if len(smooth) < 20 else None,
                        label=f"{label} seed {i}")  # fmt: skip
                shown += 1
        if rl_start is not None:
            # The episodes before the line were flown by the planner (and, in DAgger rounds, by the cloned model):
            # the return drops where the model's own noisy RL episodes take over.
            ax.axvline(rl_start, color="0.4", ls="--", lw=1, label="demonstrations end (planner-flown before), RL starts")
        if shown == 0:
            ax.text(0.5, 0.5, "no finished training episode in the runs' monitor files", ha="center", transform=ax.transAxes)
        ax.set_xlabel("training episode")
        ax.set_ylabel(ylabel)
        ax.set_title(f"running mean of up to {window} episodes", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    return fig


def summary_table(results: list[EpisodeMetrics], num_uavs: int) -> tuple[list[dict[str, Any]], str]:
    """Rows (for JSON) and a markdown table: ours at t = T beside the paper's."""
    random = next((r for r in results if r.name == "RANDOM"), None)
    random_energy = random.total_energy.mean() if random is not None else float("nan")
    paper = PAPER_RESULTS.get(num_uavs, {})
    rows = []
    lines = [
        "| policy | f^e at t=T | f^u at t=T | UE energy (J) | energy / RANDOM | penalties | UAV flight (kJ) "
        "| paper f^e | paper f^u | paper energy ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        fe, fe_ci = mean_ci(r.fairness_ue[:, -1])
        fu, fu_ci = mean_ci(r.fairness_load[:, -1])
        energy, energy_ci = mean_ci(r.total_energy)
        penalties = float(r.penalties.sum(axis=1).mean())
        flight = float(r.flight_energy.sum(axis=1).mean()) / 1e3  # all UAVs over the episode
        ratio = energy / random_energy
        p = paper.get(r.name.split(" ")[0].rstrip(","), {})
        rows.append(
            {
                "policy": r.name,
                "fairness_ue": fe,
                "fairness_ue_ci95": fe_ci,
                "fairness_load": fu,
                "fairness_load_ci95": fu_ci,
                "total_energy_j": energy,
                "total_energy_ci95": energy_ci,
                "energy_ratio_to_random": ratio,
                "penalties": penalties,
                "flight_energy_kj": flight,
                "episodes": int(r.energy.shape[0]),
            }
        )
        lines.append(
            f"| {r.name} | {fe:.3f} ± {fe_ci:.3f} | {fu:.3f} ± {fu_ci:.3f} | {energy:.4f} ± {energy_ci:.4f} | {ratio:.3f} | "
            f"{penalties:.1f} | {flight:.2f} | {p.get('fairness_ue', '-')} | {p.get('fairness_load', '-')} | "
            f"{p.get('energy_ratio', '-')} |"
        )
    return rows, "\n".join(lines)


__all__ = [
    "PAPER_LEVEL",
    "PAPER_RESULTS",
    "paper_level_line",
    "plot_metrics",
    "plot_training_curves",
    "plot_trajectories",
    "summary_table",
]
