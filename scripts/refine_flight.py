"""Random-layout runs flown on the held-out layouts as trained and refined at flight time by the coverage model
(:class:`sb3_mat.refine.CoverageRefined`): f^e and f^u at T and UE energy / RANDOM's on the same layout, per run and
as a mean over the runs (training seeds) with a t-based 95% interval, beside GREEDY planned per layout.

    python scripts/refine_flight.py RUN [RUN ...] [--candidates 16] [--sigma 0.3] [--fairness 3 2] [--layouts 20]

RUN is a run folder (<folder>/mat/<env>_<N>) or a shipped one (sb3_mat/pretrained/...).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_mat.baselines import make_baseline
from sb3_mat.evaluation import HELDOUT_LAYOUT_SEEDS, run_layouts, seed_interval
from sb3_mat.experiments import load_model, paper_view
from sb3_mat.refine import CoverageRefined
from sb3_mat.zoo import load_env_config, run_env_name


def figures(flown, random) -> tuple[float, float, float]:
    """Means over the layouts of f^e at T, f^u at T and the UE energy over RANDOM's on the same layout."""
    fe = np.mean([f.fairness_ue[0, -1] for f in flown])
    fu = np.mean([f.fairness_load[0, -1] for f in flown])
    energy = np.mean([f.energy[0].sum() / r.energy[0].sum() for f, r in zip(flown, random, strict=True)])
    return float(fe), float(fu), float(energy)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (<folder>/mat/<env>_<N>)")
    parser.add_argument("--candidates", type=int, default=16, help="moves drawn around the policy's per UAV and slot")
    parser.add_argument("--sigma", type=float, default=0.3, help="their std, in action units")
    parser.add_argument("--fairness", type=float, nargs="+", default=[3.0], help="kappa of the gain, one row each")
    parser.add_argument("--layouts", type=int, default=20, help="held-out layouts (1..20)")
    parser.add_argument("--model", default="best", choices=["final", "best"], help="which checkpoint")
    args = parser.parse_args()
    if not 1 <= args.layouts <= len(HELDOUT_LAYOUT_SEEDS):
        parser.error(f"--layouts {args.layouts} is invalid: allowed 1..{len(HELDOUT_LAYOUT_SEEDS)}")
    if args.candidates < 1:
        parser.error(f"--candidates {args.candidates} is invalid: allowed an integer >= 1")
    seeds = HELDOUT_LAYOUT_SEEDS[: args.layouts]
    rows: dict[str, list[tuple[float, float, float]]] = {}
    config = None
    for run in args.runs:
        env_id = run_env_name(run)
        config = load_env_config(run, env_id).as_evaluated()
        if config.ue_layout != "random":
            parser.error(f"{run}: trained on a fixed layout ({env_id}); allowed random-layout runs")
        model = load_model(run / (f"{env_id}.zip" if args.model == "final" else "best_model.zip"), config)
        random = run_layouts(lambda layout, c=config: make_baseline("RANDOM", c, layout, seed=0), config, seeds)
        rows.setdefault("as trained", []).append(figures(run_layouts(lambda _layout, p=model: p, config, seeds), random))
        for kappa in args.fairness:
            refined = CoverageRefined(model, config, args.candidates, args.sigma, kappa)
            name = f"refined: {args.candidates} moves, sigma {args.sigma:g}, kappa {kappa:g}"
            rows.setdefault(name, []).append(figures(run_layouts(lambda _layout, p=refined: p, config, seeds), random))
        print(f"{run}: " + "; ".join(f"{name} {r[-1][0]:.3f} / {r[-1][2]:.3f}x" for name, r in rows.items()), flush=True)
    assert config is not None
    planned = paper_view(config)  # GREEDY reads S_n from the paper's observation
    random = run_layouts(lambda layout: make_baseline("RANDOM", planned, layout, seed=0), planned, seeds)
    greedy = figures(run_layouts(lambda layout: make_baseline("GREEDY", planned, layout, seed=0), planned, seeds), random)
    print(f"\n{len(args.runs)} runs, {args.layouts} held-out layouts, M = {config.num_uavs}, N = {config.num_ues}\n")
    print("| policy | f^e at T (runs) | f^e mean | f^u | energy / RANDOM (runs) | energy mean |")
    print("|---|---|---|---|---|---|")
    for name, found in rows.items():
        fe, fu, energy = np.array(found).T
        (fe_m, fe_h), (fu_m, _), (en_m, en_h) = seed_interval(fe), seed_interval(fu), seed_interval(energy)
        print(
            f"| {name} | {' / '.join(f'{x:.3f}' for x in fe)} | {fe_m:.3f} ± {fe_h:.3f} | {fu_m:.3f} | "
            f"{' / '.join(f'{x:.3f}' for x in energy)} | {en_m:.3f} ± {en_h:.3f} |"
        )
    print(f"| GREEDY (planned per layout) | | {greedy[0]:.3f} | {greedy[1]:.3f} | | {greedy[2]:.3f} |")


if __name__ == "__main__":
    main()
