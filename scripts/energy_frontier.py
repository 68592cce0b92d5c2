"""How far the planners' paths can trade UE fairness for UE energy, flown exactly and with position errors.

    python scripts/energy_frontier.py [--num-uavs 3 4] [--workers 2] [--out results/frontier]

For each scenario it plans ROLLOUT with several settings (``PLANS``: objectives ``(f^e)^w f^u / E^k``,
``fairness_weight`` w and ``energy_weight`` k, planned for exact coverage or for position errors,
``position_noise``), and takes GREEDY's path. Each path is then scored in expectation over UAVs that
miss its points by N(0, s^2) m per axis, for s = 0 (flown exactly), 0.5 and 1.5 m
(``RolloutPlanner.slot_outcome`` with ``position_noise`` s, each task at its mean size): f^e at T, f^u
at T, the UE-slots served and the UE energy, relative to RANDOM's measured energy (``--episodes``
seeded episodes). MAT's actors stray from their teacher's points by 1-3 m with the polar actors
(about the s = 1.5 column) and 0.2-0.4 m with waypoint actors, which land between the s = 0 and
s = 0.5 columns (README, "Training"). Prints the table and writes ``frontier.json`` and one
``frontier_<env>.png`` per scenario (f^e against energy / RANDOM, with the paper's bar).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import env_id
from sb3_mat.uav.baselines import GreedyPlanner, RandomPolicy, RolloutPlanner
from sb3_mat.uav.episodes import run_episodes
from sb3_mat.uav.experiments import layout_of

# ROLLOUT's settings: the default planner, the `robust` preset's teacher, the `waypoint` and `energy`
# presets' teachers, and more energy-weighted objectives.
PLANS: tuple[dict[str, float], ...] = (
    {},
    {"position_noise": 1.5},
    {"position_noise": 0.5},
    {"fairness_weight": 1.0},
    {"energy_weight": 3.0},
    {"energy_weight": 3.0, "position_noise": 0.5},
    {"fairness_weight": 3.0, "energy_weight": 4.0, "position_noise": 0.5, "rings": 6, "directions": 36},
)
ERRORS = (0.0, 0.5, 1.5)  # s, m: flown exactly, as a waypoint actor, as a polar actor
COLORS = ("tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:blue", "tab:olive", "tab:cyan")
TARGETS = {3: 0.85, 4: 0.90}  # the paper's f^e at T; energy <= 0.70x RANDOM for both


def score(config: MecConfig, ue: np.ndarray, path: np.ndarray, error: float) -> dict[str, float]:
    """f^e, f^u, UE-slots served and UE energy of ``path`` (T + 1, M, 2) in expectation over errors N(0, error^2)."""
    served, load, energy = RolloutPlanner(config, ue, position_noise=error).slot_outcome(path[1:])
    s, c = served.sum(axis=0), load.sum(axis=0)
    return {
        "fairness_ue": float(sm.jain_index(s)),
        "fairness_load": float(sm.jain_index(c)),
        "served": float(s.sum()),
        "energy_j": float(energy.sum()),
    }


def plan(num_uavs: int, settings: dict[str, float] | None) -> dict[str, Any]:
    """One path (ROLLOUT with ``settings``, or GREEDY for None) scored at every error."""
    config = MecConfig(num_uavs=num_uavs)
    ue = layout_of(config)
    start = time.perf_counter()
    if settings is None:
        name = "GREEDY"
        path = run_episodes(GreedyPlanner(config, ue), config, 1, seed=0).trajectory[0]
    else:
        name = "ROLLOUT " + (" ".join(f"{k}={v:g}" for k, v in settings.items()) or "(default)")
        path = RolloutPlanner(config, ue, **settings).waypoints()  # type: ignore[arg-type]
    scores = {str(s): score(config, ue, path, s) for s in ERRORS}
    return {"num_uavs": num_uavs, "name": name, "settings": settings, "scores": scores, "seconds": time.perf_counter() - start}


def plot(num_uavs: int, rows: list[dict[str, Any]], out: Path) -> Path:
    """f^e against energy / RANDOM of every path at every error; the paper's bar shaded."""
    fig, ax = plt.subplots(figsize=(12, 5.5))
    ax.fill_between(
        [0, 0.70], TARGETS[num_uavs], 1.0, color="tab:green", alpha=0.12, label="paper's bar (f^e, energy <= 0.70x)"
    )
    markers = dict(zip(map(str, ERRORS), ("o", "s", "^"), strict=True))
    xs, ys = [], []
    for i, row in enumerate(rows):
        x = [row["scores"][str(s)]["energy_ratio"] for s in ERRORS]
        y = [row["scores"][str(s)]["fairness_ue"] for s in ERRORS]
        xs += x
        ys += y
        color = "black" if row["name"] == "GREEDY" else COLORS[i % len(COLORS)]
        ax.plot(x, y, "-", color=color, alpha=0.5, label=row["name"])
        for xi, yi, s in zip(x, y, ERRORS, strict=True):
            ax.plot(xi, yi, markers[str(s)], color=color)
    for s, m in markers.items():
        ax.plot([], [], m, color="gray", label=f"flown with errors s = {s} m")
    ax.set_xlabel("UE energy / RANDOM's")
    ax.set_ylabel("f^e at T")
    ax.set_title(f"{env_id(num_uavs)}: planned paths, flown exactly and with position errors")
    ax.set_xlim(min(min(xs), 0.70) - 0.02, max(xs) + 0.02)
    ax.set_ylim(min(min(ys), TARGETS[num_uavs]) - 0.02, 1.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    path = out / f"frontier_{env_id(num_uavs)}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num-uavs", type=int, nargs="+", default=[3, 4], choices=sorted(TARGETS), help="scenarios (M)")
    parser.add_argument("--workers", type=int, default=2, help="planning processes (>= 1)")
    parser.add_argument("--episodes", type=int, default=20, help="RANDOM's seeded episodes (>= 1)")
    parser.add_argument("--out", type=Path, default=Path("results/frontier"), help="folder of the JSON and figures")
    args = parser.parse_args()
    if args.workers < 1:
        parser.error(f"--workers {args.workers} is invalid: allowed an integer >= 1")
    if args.episodes < 1:
        parser.error(f"--episodes {args.episodes} is invalid: allowed an integer >= 1")
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [(m, settings) for m in args.num_uavs for settings in (None, *PLANS)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(plan, *zip(*jobs, strict=True)))
    results: dict[str, Any] = {}
    for m in args.num_uavs:
        config = MecConfig(num_uavs=m)
        random_energy = float(run_episodes(RandomPolicy(config, seed=0), config, args.episodes, seed=0).total_energy.mean())
        mine = [r for r in rows if r["num_uavs"] == m]
        for r in mine:
            for x in r["scores"].values():
                x["energy_ratio"] = x["energy_j"] / random_energy
        print(f"\n{env_id(m)}: RANDOM's UE energy {random_energy:.3f} J ({args.episodes} episodes)")
        print("each cell: f^e / f^u / UE-slots served / UE energy relative to RANDOM's")
        width = max(len(r["name"]) for r in mine) + 2
        print(
            f"{'path':<{width}}" + "".join(f"{'flown with s = ' + str(s) + ' m':>34}" for s in ERRORS) + f"{'planned in':>12}"
        )
        for r in mine:
            cells = []
            for s in ERRORS:
                x = r["scores"][str(s)]
                cells.append(
                    f"{x['fairness_ue']:.3f} / {x['fairness_load']:.3f} / {x['served']:5.0f} / {x['energy_ratio']:.3f}"
                )
            print(f"{r['name']:<{width}}" + "".join(f"{c:>34}" for c in cells) + f"{r['seconds']:>11.0f}s")
        figure = plot(m, mine, args.out)
        results[env_id(m)] = {"random_energy_j": random_energy, "paths": mine, "figure": str(figure)}
    (args.out / "frontier.json").write_text(json.dumps(results, indent=2))
    print(f"\nwrote {args.out / 'frontier.json'} and the figures")


if __name__ == "__main__":
    main()
