"""Make trained runs small enough to ship: re-save each model without its optimizer states.

    python scripts/slim_checkpoints.py sb3_mat/pretrained/mat --policy-only --keep best

Each run's final ``<env>.zip`` and its ``best_model.zip`` are loaded and saved again with
``MAT.save(..., optimizers=False)`` (they then load and predict exactly as before; training further
starts with fresh Adam states), or with ``--policy-only`` as ``MAT.save(..., policy_only=True)``: the
actors alone (training further starts with fresh critics). ``--keep best`` (or ``final``) keeps one
model per run and removes the other; ``--drop-best`` is ``--keep final``. A slim model goes to a
temporary file first and replaces the original only once it has loaded back with identical predictions.
``--round-monitor D`` also rounds the run's ``0.monitor.csv`` (the training curve) to D decimals, the per-agent
return ``r`` excepted, and its wall-clock column ``t`` to 1 decimal: f^e and f^u at D = 4 are still exact to
1e-4, in about half the bytes.
"""

from __future__ import annotations

import argparse
import csv
import os
from pathlib import Path

import numpy as np

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.zoo.runs import load_env_config, run_env_name


def _rounded(text: str | None, decimals: int) -> str | None:
    try:
        return str(round(float(text), decimals))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return text  # not a number: left as it was


def round_monitor(run: Path, decimals: int) -> None:
    """Round ``run/0.monitor.csv`` in place (through a temporary file): every float column but ``r`` to
    ``decimals`` decimals, ``t`` to 1; the JSON header line, the columns and the row count stay as they were."""
    path = run / "0.monitor.csv"
    if not path.is_file():
        return
    tmp = path.with_suffix(".rounded.csv")
    with open(path, newline="") as src, open(tmp, "w", newline="") as dst:
        dst.write(src.readline())  # the JSON header
        reader = csv.DictReader(src)
        fields = list(reader.fieldnames or [])
        writer = csv.DictWriter(dst, fields, lineterminator="\n")
        writer.writeheader()
        for row in reader:
            for key in fields:
                if key not in ("r", "l"):
                    row[key] = _rounded(row[key], 1 if key == "t" else decimals)
            writer.writerow(row)
    before = path.stat().st_size
    os.replace(tmp, path)
    print(f"{path}: {before / 1e6:.2f} MB -> {path.stat().st_size / 1e6:.2f} MB")


def slim(run: Path, keep: str | None, policy_only: bool) -> None:
    env_name = run_env_name(run)
    config = load_env_config(run, env_name)
    env = make_vec_env(1, seed=0, config=config)
    best, final = run / "best_model.zip", run / f"{env_name}.zip"
    if keep is not None:
        kept = best if keep == "best" else final
        if not kept.is_file():
            raise SystemExit(f"{kept} does not exist: --keep {keep} would leave {run} without a model")
        (final if keep == "best" else best).unlink(missing_ok=True)
    for path in (final, best):
        if not path.is_file():
            continue
        model = MAT.load(path, env=env, device="cpu")
        tmp = path.with_suffix(".slim.zip")
        model.tensorboard_log = None  # where the run logged: a path of the machine that trained it, not shipped
        model.save(tmp, optimizers=False, policy_only=policy_only)
        obs = env.reset()
        slim_model = MAT.load(tmp, env=env, device="cpu")  # as deployed: deterministic (the running average, if any)
        same = np.array_equal(slim_model.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
        if not same:
            tmp.unlink()
            raise SystemExit(f"{path}: the slim model does not predict as the original; left it as it was")
        before = path.stat().st_size
        tmp.replace(path)
        print(f"{path}: {before / 1e6:.1f} MB -> {path.stat().st_size / 1e6:.1f} MB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", type=Path, help="the algorithm folder holding <env>_<N> runs, e.g. sb3_mat/pretrained/mat")
    parser.add_argument("--drop-best", action="store_true", help="remove each run's best_model.zip (as --keep final)")
    parser.add_argument("--keep", choices=["best", "final"], help="keep only this model of each run")
    parser.add_argument("--policy-only", action="store_true", help="keep the actors alone (no critics, no targets)")
    parser.add_argument("--round-monitor", type=int, metavar="D", help="round the monitor CSV to D decimals (r kept)")
    parser.add_argument("--monitor-only", action="store_true", help="leave the models alone (with --round-monitor)")
    args = parser.parse_args()
    if args.round_monitor is not None and not 0 <= args.round_monitor <= 16:
        parser.error(f"--round-monitor {args.round_monitor} is invalid: allowed an integer from 0 to 16")
    if args.monitor_only and args.round_monitor is None:
        parser.error("--monitor-only needs --round-monitor D: alone it would change nothing")
    keep = "final" if args.drop_best else args.keep
    runs = sorted(p for p in args.folder.iterdir() if p.is_dir()) if args.folder.is_dir() else []
    if not runs:
        parser.error(f"folder {args.folder}: no run folders in it")
    for run in runs:
        if not args.monitor_only:
            slim(run, keep, args.policy_only)
        if args.round_monitor is not None:
            round_monitor(run, args.round_monitor)


if __name__ == "__main__":
    main()
