"""How runs fly on the held-out layouts: the mean move length, the share of reversals and the coverage per slot,
against GREEDY.

A reversal is a move that turns by more than 120 degrees from the one before (both longer than 1 m): a UAV
that zig-zags inside one region reverses nearly every slot. The coverage is counted where the UAVs are after each
move: the UEs within R^max of at least one UAV, the share of those within R^max of two or more (coverage spent
twice), and their mean distance to the nearest UAV. RANDOM flies too (:func:`sb3_mat.uav.heldout.fly_heldout`).

    python scripts/path_stats.py sb3_mat/pretrained/any/mat/UavMec-M3-random-v0_{1,2,3} --layouts 20
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_mat.uav.episodes import HELDOUT_LAYOUT_SEEDS, EpisodeMetrics
from sb3_mat.uav.heldout import fly_heldout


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


def coverage_stats(results: list[EpisodeMetrics], radius: float) -> tuple[float, float, float]:
    """UEs within ``radius`` of a UAV per slot, the share of them within ``radius`` of two or more, and their mean
    distance (m) to the nearest UAV, over the slots of the episodes' first trajectories."""
    covered, twice, distance = [], [], []
    for result in results:
        positions = np.asarray(result.trajectory[0])[1:]  # (T, M, 2): after each move
        gap = np.linalg.norm(np.asarray(result.ue_positions)[None, None] - positions[:, :, None], axis=-1)  # (T, M, N)
        within = (gap <= radius).sum(axis=1)  # (T, N): how many UAVs cover each UE
        covered.append((within >= 1).sum(axis=1).mean())
        twice.append((within >= 2).sum() / max((within >= 1).sum(), 1))
        distance.append(gap.min(axis=1)[within >= 1].mean() if (within >= 1).any() else np.nan)
    return float(np.mean(covered)), float(np.mean(twice)), float(np.nanmean(distance))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (<folder>/mat/<env>_<N>)")
    parser.add_argument("--layouts", type=int, default=len(HELDOUT_LAYOUT_SEEDS), help="how many held-out layouts")
    args = parser.parse_args()
    if not 1 <= args.layouts <= len(HELDOUT_LAYOUT_SEEDS):
        parser.error(f"--layouts {args.layouts} is invalid: allowed 1..{len(HELDOUT_LAYOUT_SEEDS)}")
    results, config = fly_heldout(args.runs, HELDOUT_LAYOUT_SEEDS[: args.layouts], ("GREEDY",))
    print(
        "| policy | mean move (m) | reversals | UEs covered per slot | covered twice | distance to the UAV (m) |\n"
        "|---|---|---|---|---|---|"
    )
    for label, per_layout in results.items():
        figures = (*path_stats(per_layout), *coverage_stats(per_layout, config.coverage_radius))
        print("| {} | {:.1f} | {:.2f} | {:.1f} | {:.3f} | {:.1f} |".format(label, *figures))


if __name__ == "__main__":
    main()
