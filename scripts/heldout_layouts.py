"""Runs on UE layouts they never saw: f^e, f^u and energy on the held-out layouts, against GREEDY planned per layout.

A thin front end of :func:`sb3_mat.uav.heldout.evaluate_heldout` for run folders given by path (``sb3-mat evaluate
--heldout N`` does the same for runs found in a logs folder). Prints the per-layout table and the means with 95%
intervals over the layouts, writes ``<out>/heldout_<env>.json`` and trajectory figures of the first layouts.

    python scripts/heldout_layouts.py sb3_mat/pretrained/rl/mat/UavMec-M3-v0_1 sb3_mat/pretrained/mat/UavMec-M3-v0_1 \
        --out results
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sb3_mat.uav.episodes import HELDOUT_LAYOUT_SEEDS
from sb3_mat.uav.heldout import HELDOUT_BASELINES, evaluate_heldout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (<folder>/mat/<env>_<N>)")
    parser.add_argument("--model", default="best", choices=["best", "final"], help="which checkpoint of each run")
    parser.add_argument("--layouts", type=int, default=len(HELDOUT_LAYOUT_SEEDS), help="how many held-out layouts")
    parser.add_argument("--baseline", nargs="+", default=list(HELDOUT_BASELINES), help="planners built per layout")
    parser.add_argument("--num-ues", type=int, default=None, help="fly layouts of this many UEs (default: as trained)")
    parser.add_argument(
        "--num-uavs", type=int, default=None, help="fly this many UAVs with each run's shared actor (default: as trained)"
    )
    parser.add_argument("--out", type=Path, default=Path("results"), help="folder for the JSON and the figures")
    args = parser.parse_args()
    if not 1 <= args.layouts <= len(HELDOUT_LAYOUT_SEEDS):
        parser.error(f"--layouts {args.layouts} is invalid: allowed 1..{len(HELDOUT_LAYOUT_SEEDS)}")
    if args.num_ues is not None and args.num_ues < 1:
        parser.error(f"--num-ues {args.num_ues} is invalid: allowed an integer >= 1")
    if args.num_uavs is not None and args.num_uavs < 1:
        parser.error(f"--num-uavs {args.num_uavs} is invalid: allowed an integer >= 1")
    try:
        summary = evaluate_heldout(
            args.runs,
            args.out,
            args.layouts,
            args.baseline,
            load_best=args.model == "best",
            num_ues=args.num_ues,
            num_uavs=args.num_uavs,
        )
    except (ValueError, FileNotFoundError) as err:
        parser.exit(2, f"error: {err}\n")
    print(summary["table"])
    print(f"\nwrote {args.out / ('heldout_' + summary['env'] + '.json')} and the trajectory figures beside it")


if __name__ == "__main__":
    main()
