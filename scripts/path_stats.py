"""How runs fly on the held-out layouts: the mean move length and the share of reversals, against GREEDY.

A reversal is a move that turns by more than 120 degrees from the one before (both longer than 1 m): a UAV
that zig-zags inside one region reverses nearly every slot.

    python scripts/path_stats.py sb3_mat/pretrained/any/mat/UavMec-M3-random-v0_{1,2,3} --layouts 20
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_mat.baselines import make_baseline
from sb3_mat.envs.config import MecConfig
from sb3_mat.evaluation import HELDOUT_LAYOUT_SEEDS, EpisodeMetrics, run_layouts
from sb3_mat.experiments import VIEW_FIELDS, load_model
from sb3_mat.zoo import load_env_config, run_env_name


def path_stats(results: list[EpisodeMetrics]) -> tuple[float, float]:
    """Mean move length (m) and share of reversals over the episodes' first trajectories."""
    lengths, reversals = [], []
    for result in results:
        moves = np.diff(np.asarray(result.trajectory[0]), axis=0)  # (T, M, 2)
        length = np.linalg.norm(moves, axis=-1)
        lengths.append(length.mean())
        before, after = moves[:-1], moves[1:]
        moving = (length[:-1] > 1.0) & (length[1:] > 1.0)
        cos = (before * after).sum(-1) / np.maximum(length[:-1] * length[1:], 1e-9)
        reversals.append((cos[moving] < -0.5).mean() if moving.any() else 0.0)
    return float(np.mean(lengths)), float(np.mean(reversals))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (<folder>/mat/<env>_<N>)")
    parser.add_argument("--layouts", type=int, default=len(HELDOUT_LAYOUT_SEEDS), help="how many held-out layouts")
    args = parser.parse_args()
    if not 1 <= args.layouts <= len(HELDOUT_LAYOUT_SEEDS):
        parser.error(f"--layouts {args.layouts} is invalid: allowed 1..{len(HELDOUT_LAYOUT_SEEDS)}")
    seeds = HELDOUT_LAYOUT_SEEDS[: args.layouts]
    base: MecConfig | None = None
    print("| policy | mean move (m) | reversals |\n|---|---|---|")
    for run in args.runs:
        config = load_env_config(run, run_env_name(run)).replace(ue_layout="random")
        model = load_model(run / "best_model.zip", config)
        length, reversals = path_stats(run_layouts(lambda _layout, m=model: m, config, seeds))
        print(f"| {run} | {length:.1f} | {reversals:.2f} |")
        base = config.replace(**{f: MecConfig.__dataclass_fields__[f].default for f in VIEW_FIELDS})
    assert base is not None
    greedy = run_layouts(lambda layout: make_baseline("GREEDY", base, layout, seed=0), base, seeds)
    print("| GREEDY | {:.1f} | {:.2f} |".format(*path_stats(greedy)))


if __name__ == "__main__":
    main()
