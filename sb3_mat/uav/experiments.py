"""Evaluating runs against the baselines and writing the report (behind ``sb3-mat evaluate``, ``reproduce`` and ``run``)."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from sb3_mat.common.evaluation import seed_interval
from sb3_mat.envs import make_vec_env
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import env_id, layout_of, scenario_config
from sb3_mat.mat import MAT
from sb3_mat.mat.loading import CorruptCheckpoint, UnsafeCheckpoint, load_mat
from sb3_mat.uav import policy as _registers_uav_policy  # noqa: F401  (load_mat rebuilds its checkpoints)
from sb3_mat.uav.baselines import make_baseline
from sb3_mat.uav.episodes import EpisodeMetrics, run_episodes
from sb3_mat.uav.reporting import paper_level_line, plot_metrics, plot_training_curves, plot_trajectories, summary_table
from sb3_mat.zoo.runs import ALGO, get_model_path, load_env_config, read_yaml, run_env_name

BASELINE_NAMES = ("ROLLOUT", "GREEDY", "CIRCLE", "RANDOM")


class CheckpointMismatch(ValueError):
    """A checkpoint that does not fit the env it is asked to act in."""


def load_model(model_path: Path, config: MecConfig, trusted: bool = False, trained: MecConfig | None = None) -> MAT:
    """Load a MAT checkpoint for a scenario, checking that they fit. Nothing is unpickled from the file unless
    ``trusted`` (:func:`sb3_mat.mat.loading.load_mat`). ``trained``: the scenario the checkpoint was trained on, when its
    number of UAVs differs from ``config``'s: its shared actor then flies ``config``'s UAVs (:meth:`MAT.with_agents`)."""
    env = make_vec_env(1, seed=0, config=trained or config)
    try:
        model = load_mat(model_path, env, device="cpu", trusted=trusted)
    except (UnsafeCheckpoint, CorruptCheckpoint):
        raise
    except ValueError as err:  # SB3 says "Observation spaces do not match" and the like
        raise CheckpointMismatch(f"{model_path} does not match the env {env_id(config.num_uavs)}: {err}") from err
    except Exception as err:
        raise CheckpointMismatch(f"{model_path} cannot be loaded as a MAT model: {err}") from err
    if model.num_agents != config.num_uavs:
        if trained is None:
            raise CheckpointMismatch(f"{model_path} was trained for {model.num_agents} UAVs, the env has {config.num_uavs}")
        try:
            return model.with_agents(make_vec_env(1, seed=0, config=config))
        except ValueError as err:
            raise CheckpointMismatch(f"{model_path} cannot fly M={config.num_uavs} UAVs: {err}") from None
    return model


def evaluate_policies(
    models: dict[str, MAT], config: MecConfig, episodes: int, seed: int, baselines: tuple[str, ...] = BASELINE_NAMES
) -> list[EpisodeMetrics]:
    """Run each model and each baseline for ``episodes`` seeded episodes on the same layout."""
    ue_positions = layout_of(config)
    policies = {**models, **{name: make_baseline(name, config, ue_positions, seed=seed) for name in baselines}}
    return [run_episodes(policy, config, episodes, seed=seed, name=name) for name, policy in policies.items()]


def pooled(results: list[EpisodeMetrics], name: str) -> EpisodeMetrics:
    """Several runs' episodes as one result named ``name`` (e.g. MAT over training seeds)."""
    fields = (
        "fairness_ue",
        "fairness_load",
        "energy",
        "penalties",
        "reward",
        "trajectory",
        "served",
        "flight_energy",
        "offloaded",
    )
    stacked = {f: np.concatenate([getattr(r, f) for r in results]) for f in fields}
    return EpisodeMetrics(name=name, ue_positions=results[0].ue_positions, **stacked)


def monitor_column(run: Path, key: str = "r") -> np.ndarray:
    """One column of a run's ``0.monitor.csv`` per training episode, in training order (its M rows per episode,
    one per agent, averaged): ``"r"`` the per-agent return, ``"fairness_ue"`` / ``"fairness_load"`` f^e and f^u at
    the episode's end. Empty when the run has no monitor file."""
    path = run / "0.monitor.csv"
    if not path.is_file():
        return np.zeros(0)
    with open(path) as f:
        next(f)  # the JSON header line
        rows = list(csv.DictReader(f))
    if rows and key not in rows[0]:
        raise ValueError(f"{path} has no column {key!r}: allowed {sorted(rows[0])}")
    values = np.array([float(r[key]) for r in rows])
    m = load_env_config(run, run_env_name(run)).num_uavs
    usable = len(values) // m * m
    return values[:usable].reshape(-1, m).mean(axis=1)


def monitor_returns(run: Path) -> np.ndarray:
    """Per-agent episode returns in training order from a run's ``0.monitor.csv`` (M rows per episode, averaged)."""
    return monitor_column(run, "r")


def training_record(run: Path, last: int = 100) -> dict[str, Any]:
    """What a run's monitor file says of its training: its episodes, and the mean f^e, f^u at T and per-agent
    return over its ``last`` training episodes (flown with the exploration noise of that time)."""
    fe, fu, ret = (monitor_column(run, key) for key in ("fairness_ue", "fairness_load", "r"))
    k = min(last, len(fe))
    if k == 0:
        raise CheckpointMismatch(f"{run} has no finished training episode in its 0.monitor.csv")
    return {
        "run": str(run),
        "episodes": len(fe),
        "last": k,
        "fairness_ue": float(fe[-k:].mean()),
        "fairness_load": float(fu[-k:].mean()),
        "return": float(ret[-k:].mean()),
    }


def demonstration_episodes(run: Path) -> int | None:
    """Episodes (over all env copies) a run spent learning from demonstrations, from its ``demonstrations.yml``."""
    path = run / run_env_name(run) / "demonstrations.yml"
    return int(read_yaml(path)["demonstration_episodes"]) if path.is_file() else None


# Fields that change what a policy sees or how its actions are written, not what happens: runs that differ only
# in these fly the same scenario, and the baselines fly it in the paper's encoding.
VIEW_FIELDS = (
    "obs_served", "obs_time", "obs_ue_positions", "obs_relative_ues", "obs_coverage", "coverage_rings",
    "coverage_directions", "action_encoding", "fairness_exponent", "obs_others", "random_starts",
    "obs_nearest_ues", "reward_horizon", "reward_energy_exponent", "fairness_schedule", "saving_exponent",
    "uav_energy_weight", "obs_uav_load",
)  # fmt: skip


# The reward fields at the paper's eq. 26: a run's episodes flown with these are its own, scored on the paper's reward.
PAPER_REWARD = {
    name: MecConfig.__dataclass_fields__[name].default
    for name in (
        "fairness_exponent",
        "reward_horizon",
        "reward_energy_exponent",
        "fairness_schedule",
        "saving_exponent",
        "uav_energy_weight",
    )
}


def paper_view(config: MecConfig) -> MecConfig:
    """``config`` with every :data:`VIEW_FIELDS` at its default: the same scenario as the baselines see it."""
    return config.replace(**{f: MecConfig.__dataclass_fields__[f].default for f in VIEW_FIELDS})


def physics(config: MecConfig) -> dict[str, Any]:
    """A config's fields less :data:`VIEW_FIELDS`: what two runs must share to be compared."""
    return {k: v for k, v in config.to_dict().items() if k not in VIEW_FIELDS}


def score_run(run: Path, env_name: str, episodes: int, trusted: bool = False) -> dict[str, float]:
    """The paper's figures of a run's best model (its final one when it has none, and the final one as ``final_*``):
    f^e and f^u at T, UE energy and its ratio to RANDOM's, and the return per agent of the paper's reward (eq. 26,
    whatever reward the run learnt from), on the same seeded episodes (reset seeds 0, 1, ...)."""
    # The reward does not change what a policy sees or does: flown with the paper's, the episodes are the run's own.
    config = load_env_config(run, env_name).as_evaluated().replace(**PAPER_REWARD)
    base = paper_view(config)
    random = run_episodes(make_baseline("RANDOM", base, np.zeros((0, 2)), seed=0), base, episodes, seed=0, name="RANDOM")
    reference = float(random.total_energy.mean())
    row: dict[str, float] = {"random_energy_j": reference, "random_return": float(random.reward.sum(axis=1).mean())}
    has_best = (run / "best_model.zip").is_file()
    for kind, name in (("final", f"{env_name}.zip"), ("best", "best_model.zip")):
        if not (run / name).is_file():
            continue
        metrics = run_episodes(load_model(run / name, config, trusted=trusted), config, episodes, seed=0, name=kind)
        prefix = "final_" if kind == "final" and has_best else ""
        row[prefix + "fairness_ue"] = float(metrics.fairness_ue[:, -1].mean())
        row[prefix + "fairness_load"] = float(metrics.fairness_load[:, -1].mean())
        row[prefix + "energy_j"] = float(metrics.total_energy.mean())
        row[prefix + "energy_ratio"] = float(metrics.total_energy.mean()) / reference
        row[prefix + "penalties"] = float(metrics.penalties.sum(axis=1).mean())
        row[prefix + "return"] = float(metrics.reward.sum(axis=1).mean())
    return row


def seed_intervals(groups: dict[str, list[EpisodeMetrics]], random: EpisodeMetrics | None) -> tuple[list[dict[str, Any]], str]:
    """For each group of several runs (training seeds): the mean and the t-based 95% interval over its runs of each
    run's mean f^e and f^u at T and UE energy / RANDOM's (on the same episodes), as rows and a markdown table."""
    reference = float(random.total_energy.mean()) if random is not None else float("nan")
    rows, lines = [], []
    for label, runs in groups.items():
        if len(runs) < 2:
            continue
        row: dict[str, Any] = {"policy": label, "runs": len(runs)}
        per_run = {
            "fairness_ue": [r.fairness_ue[:, -1].mean() for r in runs],
            "fairness_load": [r.fairness_load[:, -1].mean() for r in runs],
            "energy_ratio": [r.total_energy.mean() / reference for r in runs],
        }
        for key, values in per_run.items():
            row[key], row[key + "_ci"] = seed_interval(values)
        rows.append(row)
        cells = " | ".join(f"{row[k]:.3f} ± {row[k + '_ci']:.3f}" for k in per_run)
        lines.append(f"| {label} | {len(runs)} | {cells} |")
    if not lines:
        return rows, ""
    head = (
        "\n\nOver training seeds (each run's mean over the episodes; mean ± t-based 95% interval over the runs):\n\n"
        "| policy | runs | f^e at T | f^u at T | energy / RANDOM |\n|---|---|---|---|---|\n"
    )
    return rows, head + "\n".join(lines)


def check_run(run: Path, env_name: str, config: MecConfig) -> list[str]:
    """Check that ``run`` is what its folder name says; returns the fields where its ``env_config.yml`` differs from
    the scenario ``env_name`` registers (beyond :data:`VIEW_FIELDS`; empty when it is that scenario).

    A run folder renamed to another env id (``args.yml`` records the id it was trained on) is an error."""
    args = run / env_name / "args.yml"
    if args.is_file():
        trained_on = read_yaml(args).get("env")
        if trained_on is not None and trained_on != env_name:
            raise CheckpointMismatch(
                f"{run} is named for {env_name} but was trained on {trained_on} (its args.yml): was the folder renamed?"
            )
    try:
        registered = physics(scenario_config(env_name))
    except ValueError:  # not a registered id: nothing to compare with
        return []
    own = physics(config)
    return sorted(k for k in own if own[k] != registered.get(k))


def evaluate_folder(
    folder: Path,
    env_name: str,
    out: Path,
    episodes: int,
    seed: int,
    exp_ids: list[int],
    load_best: bool = False,
    trusted: bool = False,
    baselines: tuple[str, ...] = BASELINE_NAMES,
) -> dict[str, Any]:
    """Evaluate runs ``exp_ids`` (0: the latest) of ``env_name`` against the baselines; write JSON, figures, a table."""
    groups = [("MAT", folder, exp_ids)]
    return evaluate_groups(groups, env_name, out, episodes, seed, load_best=load_best, baselines=baselines, trusted=trusted)


def evaluate_groups(
    groups: list[tuple[str, Path, list[int]]],
    env_name: str,
    out: Path,
    episodes: int,
    seed: int,
    load_best: bool = False,
    baselines: tuple[str, ...] = BASELINE_NAMES,
    trusted: bool = False,
    curves_only: list[tuple[str, Path, list[int]]] | None = None,
) -> dict[str, Any]:
    """Evaluate groups of MAT runs against the baselines; write JSON, figures, a table.

    Each group is ``(label, folder, exp_ids)``: its runs (0: the latest) are flown on their own env config,
    each as ``"<label> (<run>)"`` and, with several runs, pooled as ``label``. All runs must share the
    scenario's physics (:func:`physics`); the baselines fly it with the paper's observation and encoding.
    ``curves_only`` groups, of the same form, are not flown: their runs' training curves join the figure and
    their monitor files' last episodes the summary (``"training_only"``, :func:`training_record`): runs shipped
    without a model.
    """
    base: MecConfig | None = None
    results: list[EpisodeMetrics] = []
    pooled_results: list[EpisodeMetrics] = []
    curves: dict[str, list[np.ndarray]] = {}
    fairness: dict[str, list[np.ndarray]] = {}  # f^e at T per training episode: comparable across rewards
    runs: list[Path] = []
    starts: set[int | None] = set()
    first_run: dict[str, Path] = {}
    group_runs: dict[str, list[EpisodeMetrics]] = {}
    bar = tqdm(total=sum(len(ids) for _, _, ids in groups), desc=f"{env_name}: MAT runs", unit="run", leave=False,
               disable=None)  # fmt: skip
    for label, folder, exp_ids in groups:
        config = None
        group: list[EpisodeMetrics] = []
        group_modified = False
        curves[label], fairness[label] = [], []
        for exp_id in exp_ids:
            run, model_path = get_model_path(folder, env_name, exp_id, load_best=load_best)
            run_config = load_env_config(run, env_name).as_evaluated()
            if config is not None and run_config != config:
                raise CheckpointMismatch(f"{run} was trained on another scenario than the other runs of {label!r}")
            if base is not None and physics(run_config) != physics(base):
                raise CheckpointMismatch(f"{run} was trained on another scenario than the other runs (not only its view)")
            config = run_config
            modified = check_run(run, env_name, run_config)
            if modified:
                warnings.warn(
                    f"{run}: its env_config.yml is not {env_name}'s scenario (it differs in {modified}): its rows are "
                    "labelled 'modified'",
                    stacklevel=2,
                )
            if base is None:
                base = paper_view(run_config)
            first_run.setdefault(label, run)
            model = load_model(model_path, config, trusted=trusted)
            shown_as = f"{run.name}, modified: {', '.join(modified)}" if modified else run.name
            group_modified = group_modified or bool(modified)
            group.append(run_episodes(model, config, episodes, seed=seed, name=f"{label} ({shown_as})"))
            curves[label].append(monitor_returns(run))
            fairness[label].append(monitor_column(run, "fairness_ue"))
            starts.add(demonstration_episodes(run))
            runs.append(run)
            bar.update(1)
        results += group
        pooled_label = f"{label} (modified scenario)" if group_modified else label
        group_runs[pooled_label] = group
        pooled_results.append(pooled(group, pooled_label) if len(group) > 1 else group[0])
    bar.close()
    assert base is not None
    ue_positions = layout_of(base)
    baseline_results = []
    for name in tqdm(baselines, desc=f"{env_name}: baselines", unit="policy", leave=False, disable=None):
        policy = make_baseline(name, base, ue_positions, seed=seed)
        baseline_results.append(run_episodes(policy, base, episodes, seed=seed, name=name))
    out.mkdir(parents=True, exist_ok=True)  # only once there is something to write
    shown = pooled_results + baseline_results
    per_run = [r for r in results if not any(r is p for p in pooled_results)]  # the runs of groups with several runs
    rows, table = summary_table([*per_run, *shown], base.num_uavs)
    random = next((r for r in baseline_results if r.name == "RANDOM"), None)
    seeds, seed_table = seed_intervals(group_runs, random)
    table += seed_table
    tag = env_name
    pooled_note = " (MAT's pooled over its runs)" if per_run else ""
    title = f"{tag}: mean and 95% interval over {episodes} episodes per policy and run{pooled_note}"
    plot_metrics(shown, out / f"metrics_{tag}.png", title)
    plot_trajectories(shown, base, out / f"trajectories_{tag}.png", f"{tag}: trajectories and times served (first episode)")
    demo_starts = {s for s in starts if s is not None}
    rl_start = demo_starts.pop() if len(demo_starts) == 1 else None  # one line only where all runs agree
    training_only = []
    for label, folder, exp_ids in curves_only or []:
        for exp_id in exp_ids:
            run = folder / ALGO / f"{env_name}_{exp_id}"
            curves.setdefault(label, []).append(monitor_returns(run))
            fairness.setdefault(label, []).append(monitor_column(run, "fairness_ue"))
            training_only.append({"label": label, **training_record(run)})
    plot_training_curves(curves, out / f"training_{tag}.png", f"{tag}: training curves", rl_start=rl_start, fairness=fairness)
    summary = {
        "env": env_name,
        "algo": ALGO,
        "groups": [label for label, _, _ in groups],
        "runs": [str(r) for r in runs],
        "episodes": episodes,
        "seed": seed,
        "load_best": load_best,
        "config": base.to_dict(),
        "results": rows,
        "over_training_seeds": seeds,
        "hyperparams": {label: _hyperparams(run, env_name) for label, run in first_run.items()},
        "training_only": training_only,
    }
    with open(out / f"results_{tag}.json", "w") as f:
        json.dump(summary, f, indent=2, default=str)
    summary["table"] = table
    return summary


def _hyperparams(run: Path, env_name: str) -> dict[str, Any]:
    path = run / env_name / "config.yml"
    return read_yaml(path) if path.is_file() else {}


def write_report(summaries: list[dict[str, Any]], out: Path, command: str) -> Path:
    """The markdown report: our numbers beside the paper's, per scenario, with the figures."""
    lines = [
        "# MAT on the paper's scenario: results",
        "",
        f"Made by `{command}`. Every number below was measured by that command; the paper's columns are read off",
        "its Figs 8-9 (docs/MODEL.md). Intervals are 95% normal intervals over the evaluation episodes (all training",
        "seeds' episodes pooled for the MAT row; one row per seed above it). With the fixed UE layout a",
        "deterministic policy flies the same path every episode, so its f^e and f^u intervals are 0 and only",
        "the task sizes (hence the energy) vary.",
        "",
        "What the figures mean:",
        "",
        "- **f^e at T**, UE fairness: Jain's index of how many slots each UE was served by a UAV over the episode,",
        "  (sum S_n)^2 / (N sum S_n^2); 1 when every UE was served equally often, 1/N when one UE got everything.",
        "- **f^u at T**, UAV-load fairness: Jain's index of the UAVs' cumulative loads (UEs served per slot).",
        "- **energy / RANDOM**: the UEs' total energy over the episode divided by that of the RANDOM policy on the same",
        "  episodes; below 1 means the UAVs saved the UEs energy (an unserved UE computes its task itself).",
        "",
    ]
    appendix: list[str] = ["# Training hyperparameters of the reported runs (their config.yml)", ""]
    for s in summaries:
        env_name = s["env"]
        lines += [f"## {env_name}", "", s["table"], ""]
        for label in s.get("groups", ["MAT"]):
            mat = next((r for r in s["results"] if r["policy"] == label), None) or next(
                (r for r in s["results"] if r["policy"].startswith(label)), None
            )
            if mat is None:
                continue
            for planner in ("GREEDY", "ROLLOUT"):
                other = next((r for r in s["results"] if r["policy"] == planner), None)
                if other:
                    verdict = "beats" if mat["fairness_ue"] > other["fairness_ue"] else "does not beat"
                    lines.append(
                        f"{label} {verdict} {planner} on f^e at t=T ({mat['fairness_ue']:.3f} against "
                        f"{other['fairness_ue']:.3f}); its energy is {mat['energy_ratio_to_random']:.3f} of RANDOM's "
                        f"({planner}: {other['energy_ratio_to_random']:.3f})."
                    )
                    lines.append("")
            lines += [paper_level_line(mat, s["config"]["num_uavs"]), ""]
        for record in s.get("training_only", []):
            lines += [
                f"{record['label']} ({Path(record['run']).name}): its training curve is in the figure below (no model "
                f"of it is evaluated here). Over the last {record['last']} of its {record['episodes']} training "
                f"episodes: f^e at T {record['fairness_ue']:.3f}, f^u {record['fairness_load']:.3f}, return per agent "
                f"{record['return']:.0f} (its monitor file).",
                "",
            ]
        lines += [
            f"![training](training_{env_name}.png)",
            "",
            f"![trajectories](trajectories_{env_name}.png)",
            "",
            f"![metrics](metrics_{env_name}.png)",
            "",
        ]
        for label, hp in (s.get("hyperparams") or {}).items():
            if hp:
                appendix += [f"## {env_name}: {label}", "", "```", json.dumps(hp, default=str, indent=1), "```", ""]
    if len(appendix) > 2:
        lines += ["The runs' training hyperparameters are in [report_configs.md](report_configs.md).", ""]
        (out / "report_configs.md").write_text("\n".join(appendix))
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


__all__ = [
    "BASELINE_NAMES",
    "VIEW_FIELDS",
    "CheckpointMismatch",
    "evaluate_folder",
    "evaluate_groups",
    "evaluate_policies",
    "load_model",
    "physics",
    "write_report",
]
