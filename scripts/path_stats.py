"""How runs fly on the held-out layouts: the mean move length and the share of reversals, against GREEDY.

A reversal is a move that turns by more than 120 degrees from the one before (both longer than 1 m): a UAV
that zig-zags inside one region reverses nearly every slot. RANDOM flies too (:func:`sb3_mat.heldout.fly_heldout`).

    python scripts/path_stats.py sb3_mat/pretrained/any/mat/UavMec-M3-random-v0_{1,2,3} --layouts 20
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_mat.evaluation import HELDOUT_LAYOUT_SEEDS, EpisodeMetrics
from sb3_mat.heldout import fly_heldout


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
    results, _ = fly_heldout(args.runs, HELDOUT_LAYOUT_SEEDS[: args.layouts], ("GREEDY",))
    print("| policy | mean move (m) | reversals |\n|---|---|---|")
    for label, per_layout in results.items():
        print("| {} | {:.1f} | {:.2f} |".format(label, *path_stats(per_layout)))


if __name__ == "__main__":
    main()
