"""Seed sweeps and hyperparameter search on Ray Tune (``sb3-mat sweep``; the ``sb3_mat[sweep]`` extra).

A trial is one training run of :func:`sb3_mat.zoo.training.train`, written in rl-zoo3's layout under
``<folder>/<variant>/mat/<env>_<N>``, and scored at the end on the paper's figures (:func:`sb3_mat.uav.experiments.
score_run`). Trials are either a grid, every (variant x seed) where a variant is a set of overrides of the preset,
or an Optuna search (Ray Tune's ``OptunaSearch``) over MAT's hyperparameters, one seed each, optionally stopped
early by ASHA on the validation return, which each trial reports after every evaluation. Ray runs locally (an
embedded instance, nothing to set up) or, with ``address``, on an existing cluster, the same sweep unchanged.
The summary gives, per variant, the mean and the t-based 95% interval over training seeds of f^e, f^u and UE
energy / RANDOM, as a table, a JSON file and a figure.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_mat.zoo.parsing import parse_assignments, parse_search

METRICS = ("fairness_ue", "fairness_load", "energy_ratio")


def _tune_space(space: Mapping[str, tuple[str, list[Any]]]) -> dict[str, Any]:
    from ray import tune

    make: dict[str, Any] = {"loguniform": tune.loguniform, "uniform": tune.uniform, "int": tune.randint, "choice": tune.choice}
    return {name: make[kind](args) if kind == "choice" else make[kind](*args) for name, (kind, args) in space.items()}


def grid_trials(variants: Mapping[str, Mapping[str, Any]], seeds: Sequence[int]) -> list[dict[str, Any]]:
    """Every (variant, seed) of a grid sweep, in order."""
    return [{"variant": name, "seed": int(seed)} for name in variants for seed in seeds]


class ReportToTune(BaseCallback):
    """After each validation (``EvalCallback(callback_after_eval=...)``), report its mean return to Ray Tune, for
    ASHA's early stopping."""

    def _on_step(self) -> bool:
        from ray import tune

        parent: Any = self.parent  # the EvalCallback
        assert parent is not None
        tune.report({"eval_return": float(parent.last_mean_reward), "timesteps": int(self.num_timesteps)})
        return True


def _trial(config: dict[str, Any]) -> None:
    """One Ray Tune trial: train, then report the run's paper figures."""
    import torch as th
    from ray import tune

    from sb3_mat.uav.experiments import score_run
    from sb3_mat.zoo.training import train

    th.set_num_threads(1)
    job = config["job"]
    overrides = {**job["variants"][config["variant"]]}
    overrides.update({k: config[k] for k in job["searched"]})  # a searched hyperparameter replaces the preset's
    run = train(
        job["env_id"],
        job["preset"],
        job["episodes"],
        int(config["seed"]),
        Path(job["folder"]) / config["variant"],
        eval_every=job["eval_every"],
        eval_episodes=job["eval_episodes"],
        hyperparams=overrides,
        env_kwargs=job["env_kwargs"],
        checkpoint_every=0,
        after_eval=ReportToTune() if job["eval_every"] > 0 else None,
    )
    scores = score_run(run, job["env_id"], job["score_episodes"])
    tune.report({**scores, "run": str(run), "eval_return": _best_return(run)})


def _best_return(run: Path) -> float:
    path = run / "evaluations.npz"
    if not path.is_file():
        return float("nan")
    with np.load(path) as record:
        return float(record["results"].mean(axis=1).max())


def run_sweep(
    env_id: str,
    preset_name: str,
    seeds: Sequence[int],
    episodes: int,
    folder: str | Path,
    variants: Mapping[str, Mapping[str, Any]] | None = None,
    search: Mapping[str, tuple[str, list[Any]]] | None = None,
    num_samples: int = 8,
    asha: bool = False,
    eval_every: int = 25,
    eval_episodes: int = 5,
    score_episodes: int = 20,
    address: str | None = None,
    cpus_per_trial: float = 1.0,
    env_kwargs: Mapping[str, Any] | None = None,
    verbose: int = 0,
) -> dict[str, Any]:
    """Run a sweep on Ray Tune; returns the summary (also written to ``<folder>/sweep_<env>.json``, ``.md``, ``.png``).

    :param variants: named overrides of the preset (a grid with ``seeds``); default ``{"base": {}}``.
    :param search: an Optuna search space (:func:`parse_search`) over MAT's keyword arguments: ``num_samples``
        trials, each with the first seed and the first variant.
    :param asha: stop unpromising trials early (ASHA on the validation return; needs ``eval_every > 0``).
    :param address: an existing Ray cluster (``ray://host:10001`` or ``auto``); None starts a local instance.
    :param env_kwargs: :class:`MecConfig` fields of the scenario on top of the id's (``layout_seed=1``, ...), as
        ``sb3-mat train --env-kwargs``: tune on scenarios that a results table does not report.
    """
    try:
        import ray
        from ray import tune
    except ImportError as err:  # pragma: no cover - the extra is installed in the dev set-up
        raise ImportError("sb3-mat sweep needs Ray Tune: pip install 'sb3_mat[sweep]'") from err
    from sb3_mat.envs.registration import scenario_config
    from sb3_mat.uav.presets import get_preset

    get_preset(preset_name)  # a clear error for an unknown name, before Ray starts
    scenario_config(env_id, **(env_kwargs or {}))  # and for an unknown id or a bad scenario field
    if not seeds:
        raise ValueError("--seeds is empty: allowed one or more training seeds")
    if asha and eval_every < 1:
        raise ValueError(f"--asha with --eval-every {eval_every} is invalid: ASHA needs validations (--eval-every >= 1)")
    variants = dict(variants or {"base": {}})
    folder = Path(folder).resolve()  # trials run in their own working directories
    folder.mkdir(parents=True, exist_ok=True)
    searched = sorted(search or {})
    job: dict[str, Any] = {
        "env_id": env_id, "preset": preset_name, "episodes": episodes, "folder": str(folder), "variants": variants,
        "eval_every": eval_every, "eval_episodes": eval_episodes, "score_episodes": score_episodes,
        "searched": searched, "env_kwargs": dict(env_kwargs or {}),
    }  # fmt: skip
    scheduler = None
    if asha:
        from ray.tune.schedulers import ASHAScheduler

        # time: the trial's reports (one per validation); a trial below the rung's top 1/4 stops there
        scheduler = ASHAScheduler(metric="eval_return", mode="max", grace_period=2, max_t=10_000)
    search_alg = None
    if search:
        from ray.tune.search.optuna import OptunaSearch

        param_space: dict[str, Any] = {
            "job": job, "variant": next(iter(variants)), "seed": int(seeds[0]), **_tune_space(search),
        }  # fmt: skip
        search_alg = OptunaSearch(metric="eval_return", mode="max", seed=int(seeds[0]))  # the validation return
        samples = num_samples
    else:
        trials = grid_trials(variants, seeds)
        param_space = {"job": job, "variant": tune.grid_search(sorted(variants)), "seed": tune.grid_search(list(seeds))}
        samples = 1
        assert len(trials) == len(variants) * len(seeds)
    ray.init(address=address, include_dashboard=False, log_to_driver=verbose > 0, ignore_reinit_error=True)
    try:
        tuner = tune.Tuner(
            tune.with_resources(_trial, {"cpu": cpus_per_trial}),
            param_space=param_space,
            tune_config=tune.TuneConfig(num_samples=samples, scheduler=scheduler, search_alg=search_alg),
            run_config=tune.RunConfig(storage_path=str(folder / "ray"), name=f"sweep_{env_id}", verbose=verbose),
        )
        grid = tuner.fit()
    finally:
        ray.shutdown()
    rows = []
    for result in grid:  # type: ignore[attr-defined]  # a ResultGrid iterates over its results
        metrics = dict(result.metrics or {})
        config = result.config or {}
        row = {"variant": config.get("variant"), "seed": config.get("seed"), "error": str(result.error or "") or None}
        row.update({k: config[k] for k in job["searched"] if k in config})
        row.update({k: metrics[k] for k in (*METRICS, "energy_j", "penalties", "eval_return", "run") if k in metrics})
        row["stopped_early"] = "fairness_ue" not in metrics and row["error"] is None
        rows.append(row)
    return write_summary(rows, folder, env_id, searched=searched)


def summarize(rows: Sequence[Mapping[str, Any]], searched: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Per variant (per searched configuration in a search), the mean and the 95% interval over its seeds."""
    from sb3_mat.common.evaluation import seed_interval

    groups: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        if "fairness_ue" not in row:
            continue
        label = str(row["variant"])
        if searched:
            label += " " + ", ".join(f"{k}={_short(row.get(k))}" for k in searched)
        groups.setdefault(label, []).append(row)
    out = []
    for label, group in groups.items():
        entry: dict[str, Any] = {"variant": label, "seeds": sorted(int(r["seed"]) for r in group)}
        for key in METRICS:
            entry[key], entry[key + "_ci"] = seed_interval([r[key] for r in group])
        out.append(entry)
    return sorted(out, key=lambda e: -e["fairness_ue"])


def _short(value: Any) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def write_summary(
    rows: Sequence[Mapping[str, Any]], folder: Path, env_id: str, searched: Sequence[str] = ()
) -> dict[str, Any]:
    """The summary table, JSON and figure of a sweep's trial rows."""
    from sb3_mat.uav.reporting import _figure

    summary = summarize(rows, searched)
    lines = [
        f"| {env_id} variant | seeds | f^e at T | f^u at T | energy / RANDOM |",
        "|---|---|---|---|---|",
    ]
    for e in summary:
        cells = [f"{e[k]:.3f} ± {e[k + '_ci']:.3f}" if not math.isnan(e[k + "_ci"]) else f"{e[k]:.3f}" for k in METRICS]
        lines.append(f"| {e['variant']} | {', '.join(map(str, e['seeds']))} | " + " | ".join(cells) + " |")
    failed = [r for r in rows if r.get("error")]
    stopped = [r for r in rows if r.get("stopped_early")]
    if failed or stopped:
        lines.append(f"\n{len(failed)} trial(s) failed, {len(stopped)} stopped early by ASHA (not in the table).")
    table = "\n".join(lines)
    fig = _figure(figsize=(7.5, 3.2), dpi=110)
    axes = fig.subplots(1, len(METRICS))
    names = [e["variant"] for e in summary]
    for ax, key, title in zip(axes, METRICS, ("$f^e$ at T", "$f^u$ at T", "UE energy / RANDOM"), strict=True):
        values = [e[key] for e in summary]
        errors = [0.0 if math.isnan(e[key + "_ci"]) else e[key + "_ci"] for e in summary]
        ax.barh(range(len(names)), values, xerr=errors, color="tab:blue", alpha=0.8, capsize=3)
        ax.set_yticks(range(len(names)), names if ax is axes[0] else [""] * len(names), fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"{env_id}: mean and 95% interval over training seeds", fontsize=9)
    fig.tight_layout()
    fig.savefig(folder / f"sweep_{env_id}.png")
    result = {"env": env_id, "summary": summary, "trials": [dict(r) for r in rows], "table": table}
    with open(folder / f"sweep_{env_id}.json", "w") as f:
        json.dump(result, f, indent=2, default=str)
    (folder / f"sweep_{env_id}.md").write_text(table + "\n")
    return result


__all__ = ["ReportToTune", "grid_trials", "parse_assignments", "parse_search", "run_sweep", "summarize", "write_summary"]
