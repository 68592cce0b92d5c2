"""Evaluating runs against the baselines and writing the report (behind ``sb3-mat evaluate``, ``reproduce`` and ``run``)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mat.baselines import make_baseline
from sb3_mat.envs import make_vec_env, uav_mec_v0
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import env_id
from sb3_mat.evaluation import EpisodeMetrics, run_episodes
from sb3_mat.mat import MAT
from sb3_mat.reporting import paper_level_line, plot_metrics, plot_training_curves, plot_trajectories, summary_table
from sb3_mat.zoo import ALGO, get_model_path, load_env_config, read_yaml, run_env_name

BASELINE_NAMES = ("ROLLOUT", "GREEDY", "CIRCLE", "RANDOM")


class CheckpointMismatch(ValueError):
    """A checkpoint that does not fit the env it is asked to act in."""


def load_model(model_path: Path, config: MecConfig) -> MAT:
    """Load a MAT checkpoint for a scenario, checking that they fit."""
    env = make_vec_env(1, seed=0, config=config)
    try:
        model = MAT.load(model_path, env=env, device="cpu")
    except ValueError as err:  # SB3 says "Observation spaces do not match" and the like
        raise CheckpointMismatch(f"{model_path} does not match the env {env_id(config.num_uavs)}: {err}") from err
    except Exception as err:
        raise CheckpointMismatch(f"{model_path} cannot be loaded as a MAT model: {err}") from err
    if model.num_agents != config.num_uavs:
        raise CheckpointMismatch(f"{model_path} was trained for {model.num_agents} UAVs, the env has {config.num_uavs}")
    return model


def layout_of(config: MecConfig) -> np.ndarray:
    """The UE positions of the scenario's (fixed) layout."""
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=0)
    return env.ue_positions.copy()


def evaluate_policies(
    models: dict[str, MAT], config: MecConfig, episodes: int, seed: int, baselines: tuple[str, ...] = BASELINE_NAMES
) -> list[EpisodeMetrics]:
    """Run each model and each baseline for ``episodes`` seeded episodes on the same layout."""
    ue_positions = layout_of(config)
    policies = {**models, **{name: make_baseline(name, config, ue_positions, seed=seed) for name in baselines}}
    return [run_episodes(policy, config, episodes, seed=seed, name=name) for name, policy in policies.items()]


def pooled(results: list[EpisodeMetrics], name: str) -> EpisodeMetrics:
    """Several runs' episodes as one result named ``name`` (e.g. MAT over training seeds)."""
    fields = ("fairness_ue", "fairness_load", "energy", "penalties", "reward", "trajectory", "served")
    stacked = {f: np.concatenate([getattr(r, f) for r in results]) for f in fields}
    return EpisodeMetrics(name=name, ue_positions=results[0].ue_positions, **stacked)


def monitor_returns(run: Path) -> np.ndarray:
    """Per-agent episode returns in training order from a run's ``0.monitor.csv`` (M rows per episode, averaged)."""
    path = run / "0.monitor.csv"
    if not path.is_file():
        return np.zeros(0)
    with open(path) as f:
        next(f)  # the JSON header line
        rows = list(csv.DictReader(f))
    returns = np.array([float(r["r"]) for r in rows])
    m = load_env_config(run, run_env_name(run)).num_uavs
    usable = len(returns) // m * m
    return returns[:usable].reshape(-1, m).mean(axis=1)


def demonstration_episodes(run: Path) -> int | None:
    """Episodes (over all env copies) a run spent learning from demonstrations, from its ``demonstrations.yml``."""
    path = run / run_env_name(run) / "demonstrations.yml"
    return int(read_yaml(path)["demonstration_episodes"]) if path.is_file() else None


def evaluate_folder(
    folder: Path, env_name: str, out: Path, episodes: int, seed: int, exp_ids: list[int], load_best: bool = False
) -> dict[str, Any]:
    """Evaluate runs ``exp_ids`` (0: the latest) of ``env_name`` against the baselines; write JSON, figures, a table."""
    config = None
    models: dict[str, MAT] = {}
    runs = []
    for exp_id in exp_ids:
        run, model_path = get_model_path(folder, env_name, exp_id, load_best=load_best)
        run_config = load_env_config(run, env_name)
        if config is not None and run_config != config:
            raise CheckpointMismatch(f"{run} was trained on another scenario than the other runs")
        config = run_config
        label = f"MAT ({run.name})"
        models[label] = load_model(model_path, config)
        runs.append(run)
    assert config is not None
    results = evaluate_policies(models, config, episodes, seed)
    out.mkdir(parents=True, exist_ok=True)  # only once there is something to write
    mat_results = [r for r in results if r.name.startswith("MAT")]
    shown = ([pooled(mat_results, "MAT")] if len(mat_results) > 1 else mat_results) + [
        r for r in results if not r.name.startswith("MAT")
    ]
    m = config.num_uavs
    rows, table = summary_table(results if len(mat_results) == 1 else [*mat_results, *shown], m)
    tag = env_name
    plot_metrics(shown, out / f"metrics_{tag}.png", f"{tag}: mean and 95% interval over {shown[0].energy.shape[0]} episodes")
    plot_trajectories(shown, config, out / f"trajectories_{tag}.png", f"{tag}: trajectories and times served (first episode)")
    curves = {"MAT": [monitor_returns(run) for run in runs]}
    starts = {demonstration_episodes(run) for run in runs}
    rl_start = starts.pop() if len(starts) == 1 else None  # one line only where all runs agree
    plot_training_curves(curves, out / f"training_{tag}.png", f"{tag}: training curve", rl_start=rl_start)
    summary = {
        "env": env_name,
        "algo": ALGO,
        "runs": [str(r) for r in runs],
        "episodes": episodes,
        "seed": seed,
        "load_best": load_best,
        "config": config.to_dict(),
        "results": rows,
        "hyperparams": read_yaml(runs[0] / env_name / "config.yml") if (runs[0] / env_name / "config.yml").is_file() else {},
    }
    with open(out / f"results_{tag}.json", "w") as f:
        json.dump(summary, f, indent=2, default=str)
    summary["table"] = table
    return summary


def write_report(summaries: list[dict[str, Any]], out: Path, command: str) -> Path:
    """The markdown report: our numbers beside the paper's, per scenario, with the figures."""
    lines = [
        "# MAT on the paper's scenario: results",
        "",
        f"Made by `{command}`. Every number below was measured by that command; the paper's columns are read off",
        "its Figs 8-9 (MODEL.md). Intervals are 95% normal intervals over the evaluation episodes (all training",
        "seeds' episodes pooled for the MAT row; one row per seed above it). With the fixed UE layout a",
        "deterministic policy flies the same path every episode, so its f^e and f^u intervals are 0 and only",
        "the task sizes (hence the energy) vary.",
        "",
    ]
    for s in summaries:
        env_name = s["env"]
        mat_rows = [r for r in s["results"] if r["policy"] == "MAT"] or [
            r for r in s["results"] if r["policy"].startswith("MAT")
        ]
        lines += [f"## {env_name}", "", s["table"], ""]
        for planner in ("GREEDY", "ROLLOUT"):
            other = next((r for r in s["results"] if r["policy"] == planner), None)
            if mat_rows and other:
                mat = mat_rows[0]
                verdict = "beats" if mat["fairness_ue"] > other["fairness_ue"] else "does not beat"
                lines.append(
                    f"MAT {verdict} {planner} on f^e at t=T ({mat['fairness_ue']:.3f} against {other['fairness_ue']:.3f}); "
                    f"its energy is {mat['energy_ratio_to_random']:.3f} of RANDOM's "
                    f"({planner}: {other['energy_ratio_to_random']:.3f})."
                )
                lines.append("")
        if mat_rows:
            lines += [paper_level_line(mat_rows[0], s["config"]["num_uavs"]), ""]
        lines += [
            f"![training](training_{env_name}.png)",
            "",
            f"![trajectories](trajectories_{env_name}.png)",
            "",
            f"![metrics](metrics_{env_name}.png)",
            "",
        ]
        hp = s.get("hyperparams") or {}
        if hp:
            lines += ["Training hyperparameters (config.yml):", "", "```", json.dumps(hp, default=str, indent=1), "```", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


__all__ = ["BASELINE_NAMES", "CheckpointMismatch", "evaluate_folder", "evaluate_policies", "load_model", "write_report"]
