"""Runs on UE layouts they never saw: f^e, f^u and energy on the held-out layouts, against GREEDY planned per layout.

Each run folder's policy flies one episode on each held-out layout of the random-layout scenario
(``sb3_mat.evaluation.HELDOUT_LAYOUT_SEEDS``: 20 layouts that training never uses), in its own view of the
scenario (its ``env_config.yml`` with ``ue_layout="random"``); GREEDY is planned for each layout and RANDOM
flies the same episodes. Prints per-policy means with 95% intervals over the layouts (and the energy relative
to RANDOM's on the same layout), writes ``<out>/heldout_<env>.json`` and a figure of trajectories on the
first layouts.

    python scripts/heldout_layouts.py sb3_mat/pretrained/rl/mat/UavMec-M3-v0_1 sb3_mat/pretrained/mat/UavMec-M3-v0_1 \
        --out results
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from sb3_mat.baselines import make_baseline
from sb3_mat.envs.registration import env_id
from sb3_mat.evaluation import HELDOUT_LAYOUT_SEEDS, mean_ci, run_layouts
from sb3_mat.experiments import load_model, physics, pooled
from sb3_mat.reporting import plot_trajectories
from sb3_mat.zoo import load_env_config, run_env_name


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (<folder>/mat/<env>_<N>)")
    parser.add_argument("--model", default="best", choices=["best", "final"], help="which checkpoint of each run")
    parser.add_argument("--layouts", type=int, default=len(HELDOUT_LAYOUT_SEEDS), help="how many held-out layouts")
    parser.add_argument("--out", type=Path, default=Path("results"), help="folder for the JSON and the figure")
    args = parser.parse_args()
    if not 1 <= args.layouts <= len(HELDOUT_LAYOUT_SEEDS):
        parser.error(f"--layouts {args.layouts} is invalid: allowed 1..{len(HELDOUT_LAYOUT_SEEDS)}")
    seeds = HELDOUT_LAYOUT_SEEDS[: args.layouts]
    results: dict[str, list] = {}
    base = None
    for run in args.runs:
        name = run_env_name(run)
        config = load_env_config(run, name).replace(ue_layout="random")
        if base is None:
            base = config.replace(obs_coverage=False, obs_time=False, action_encoding="polar")
        elif physics(config) != physics(base):
            parser.error(f"{run} was trained for another scenario than {args.runs[0]}")
        model = load_model(run / ("best_model.zip" if args.model == "best" else f"{name}.zip"), config)
        results[f"MAT {run.parent.parent.name}/{run.name}"] = run_layouts(lambda _layout, m=model: m, config, seeds)
    assert base is not None
    results["GREEDY"] = run_layouts(lambda layout: make_baseline("GREEDY", base, layout, seed=0), base, seeds)
    results["RANDOM"] = run_layouts(lambda layout: make_baseline("RANDOM", base, layout, seed=0), base, seeds)
    random_energy = np.array([r.total_energy[0] for r in results["RANDOM"]])
    tag = env_id(base.num_uavs, random_layout=True)
    rows = {}
    print(f"{tag}: {len(seeds)} held-out layouts, one episode each; mean ± 95% interval over the layouts\n")
    print("| policy | f^e at T | f^u at T | energy / RANDOM (same layout) | penalties / episode |")
    print("|---|---|---|---|---|")
    for label, per_layout in results.items():
        fe = np.array([r.fairness_ue[0, -1] for r in per_layout])
        fu = np.array([r.fairness_load[0, -1] for r in per_layout])
        ratio = np.array([r.total_energy[0] for r in per_layout]) / random_energy
        penalties = float(np.mean([r.penalties.sum() for r in per_layout]))
        rows[label] = {"fairness_ue": fe.tolist(), "fairness_load": fu.tolist(), "energy_ratio": ratio.tolist()}
        cells = " | ".join("{:.3f} ± {:.3f}".format(*mean_ci(x)) for x in (fe, fu, ratio))
        print(f"| {label} | {cells} | {penalties:.2f} |")
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / f"heldout_{tag}.json", "w") as f:
        json.dump({"env": tag, "layout_seeds": list(seeds), "model": args.model, "results": rows}, f, indent=1)
    for k in range(min(3, len(seeds))):  # one figure per layout: every policy on it
        shown = [pooled([per_layout[k]], label) for label, per_layout in results.items()]
        plot_trajectories(shown, base, args.out / f"heldout_{tag}_layout{k}.png", f"{tag}: held-out layout seed {seeds[k]}")
    print(f"\nwrote {args.out / f'heldout_{tag}.json'} and heldout_{tag}_layout*.png")


if __name__ == "__main__":
    main()
