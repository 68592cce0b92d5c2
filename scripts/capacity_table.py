"""The policies against the UAVs' computing capacity: f^e at T, UE energy / RANDOM's, the share of tasks offloaded and
the UAVs' flight energy, at capacities of a few multiples of a mean slot's demand of one UAV's UEs.

    python scripts/capacity_table.py --episodes 20 --rollout \\
        --mat "unlimited=logs/mat/UavMec-M3-v0_1 logs/mat/UavMec-M3-v0_2" --mat "1=logs/cap1/mat/UavMec-M3-v0_1"

The paper's layout (``--num-uavs``, 3), ``offloading="matching"``. RANDOM, GREEDY (and ROLLOUT with ``--rollout``:
30-90 s of planning per capacity) fly at each capacity; so does each ``--mat FACTOR=RUNS``: runs trained at that
capacity (``unlimited``: without one) fly at their own, and the runs trained without capacity also fly at every
capacity. Each run's best model; rows over several runs are the mean over the runs
(:func:`sb3_mat.uav.capacity.capacity_rows`). Writes the table (markdown) to stdout and a figure to ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_mat.uav.capacity import capacity_rows, capacity_table, plot_capacity


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--num-uavs", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--capacities", type=float, nargs="+", default=[4.0, 2.0, 1.0, 0.5], help="x a mean demand")
    parser.add_argument("--rollout", action="store_true", help="also ROLLOUT (planned once per capacity)")
    parser.add_argument("--mat", action="append", default=[], help="FACTOR=RUN [RUN ...] (FACTOR: unlimited or a number)")
    parser.add_argument("--out", type=Path, default=Path("results/capacity.png"))
    args = parser.parse_args()
    trained: dict[float | None, list[Path]] = {}
    for item in args.mat:
        factor, _, runs = item.partition("=")
        trained[None if factor == "unlimited" else float(factor)] = [Path(r) for r in runs.split()]
    rows, demand = capacity_rows(args.num_uavs, args.capacities, args.episodes, trained, args.rollout)
    print(f"Demand: a mean slot's demand of one UAV's UEs, {demand / 1e6:.1f} MHz (M = {args.num_uavs}).\n")
    print(capacity_table(rows))
    plot_capacity(rows, args.capacities, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
