"""Make trained runs small enough to ship: re-save each model without its optimizer states.

    python scripts/slim_checkpoints.py sb3_mat/pretrained/mat --policy-only --keep best

Each run's final ``<env>.zip`` and its ``best_model.zip`` are loaded and saved again with
``MAT.save(..., optimizers=False)`` (they then load and predict exactly as before; training further
starts with fresh Adam states), or with ``--policy-only`` as ``MAT.save(..., policy_only=True)``: the
actors alone (training further starts with fresh critics). ``--keep best`` (or ``final``) keeps one
model per run and removes the other; ``--drop-best`` is ``--keep final``. A slim model goes to a
temporary file first and replaces the original only once it has loaded back with identical predictions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.zoo import load_env_config, run_env_name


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
        model.save(tmp, optimizers=False, policy_only=policy_only)
        obs = env.reset()
        same = np.array_equal(MAT.load(tmp, env=env, device="cpu").predict(obs)[0], model.predict(obs)[0])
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
    args = parser.parse_args()
    keep = "final" if args.drop_best else args.keep
    runs = sorted(p for p in args.folder.iterdir() if p.is_dir()) if args.folder.is_dir() else []
    if not runs:
        parser.error(f"folder {args.folder}: no run folders in it")
    for run in runs:
        slim(run, keep, args.policy_only)


if __name__ == "__main__":
    main()
