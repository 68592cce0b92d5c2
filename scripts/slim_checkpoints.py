"""Make trained runs small enough to ship: re-save each model without its optimizer states.

    python scripts/slim_checkpoints.py pretrained/mat

Each run's final ``<env>.zip`` and its ``best_model.zip`` are loaded and saved again with
``MAT.save(..., optimizers=False)`` (they then load and predict exactly as before; training further
starts with fresh Adam states); ``--drop-best`` removes ``best_model.zip`` instead. A slim model goes
to a temporary file first and replaces the original only once it has loaded back with identical
predictions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.zoo import load_env_config, run_env_name


def slim(run: Path, drop_best: bool) -> None:
    env_name = run_env_name(run)
    config = load_env_config(run, env_name)
    env = make_vec_env(1, seed=0, config=config)
    best = run / "best_model.zip"
    if drop_best and best.is_file():
        best.unlink()
    for path in (run / f"{env_name}.zip", best):
        if not path.is_file():
            continue
        model = MAT.load(path, env=env, device="cpu")
        tmp = path.with_suffix(".slim.zip")
        model.save(tmp, optimizers=False)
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
    parser.add_argument("folder", type=Path, help="the algorithm folder holding <env>_<N> runs, e.g. pretrained/mat")
    parser.add_argument("--drop-best", action="store_true", help="also remove each run's best_model.zip")
    args = parser.parse_args()
    runs = sorted(p for p in args.folder.iterdir() if p.is_dir()) if args.folder.is_dir() else []
    if not runs:
        parser.error(f"folder {args.folder}: no run folders in it")
    for run in runs:
        slim(run, args.drop_best)


if __name__ == "__main__":
    main()
