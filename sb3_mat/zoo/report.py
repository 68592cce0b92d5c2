"""The report of ``sb3-mat evaluate --report`` and ``sb3-mat run``: the runs of a folder against the baselines, and
on UE layouts never seen."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import typer

from sb3_mat.zoo.errors import CliError


def latest_ids(latest: int, seeds: int) -> list[int]:
    """The ids of the latest ``seeds`` runs when the newest is ``latest`` (none when it is 0)."""
    return list(range(max(1, latest - seeds + 1), latest + 1))


def report_folders(
    folder: Path | list[tuple[str, Path]],
    out: Path,
    seeds: int,
    episodes: int,
    seed: int,
    uav_counts: list[int],
    command: str,
    load_best: bool = False,
    trusted: bool = False,
    curve_folders: list[tuple[str, Path]] | None = None,
) -> None:
    """Evaluate the latest ``seeds`` runs of each scenario: of one folder (labelled MAT) or of labelled folders.
    ``curve_folders`` hold runs shipped without a model: their training curves and records join the report
    (where they have a run of the scenario)."""
    from sb3_mat.envs.registration import env_id
    from sb3_mat.uav.experiments import evaluate_groups, write_report
    from sb3_mat.zoo.runs import ALGO, get_latest_run_id

    folders = [("MAT", folder)] if isinstance(folder, Path) else folder
    summaries = []
    for m in uav_counts:
        name = env_id(m)
        groups = []
        for label, path in folders:
            latest = get_latest_run_id(path / ALGO, name)
            if latest == 0:
                raise CliError(f"no run of mat on {name} under {path / ALGO}: train one with 'sb3-mat train --num-uavs {m}'")
            groups.append((label, path, latest_ids(latest, seeds)))
        curves_only = []
        for label, path in curve_folders or []:
            latest = get_latest_run_id(path / ALGO, name)
            if latest:
                curves_only.append((label, path, latest_ids(latest, seeds)))
        summary = evaluate_groups(
            groups, name, out, episodes, seed, load_best=load_best, trusted=trusted, curves_only=curves_only
        )
        count = ", ".join(f"{label}: {len(ids)}" for label, _, ids in groups)
        typer.echo(f"\n{name} (training seeds {count}; {episodes} episodes each)\n{summary['table']}")
        summaries.append(summary)
    path = write_report(summaries, out, command)
    typer.echo(f"\nwrote {path} and the figures beside it")


@dataclass(frozen=True)
class Kind:
    """One kind of run in the held-out report: its label, its logs folder, whether it trained on random layouts, and
    whether its runs fly any number of UAVs (then a scenario's M it has no run of is flown by its runs of another M)."""

    label: str
    folder: Path
    random_layout: bool = False
    any_m: bool = False

    def latest(self, m: int, uav_counts: list[int]) -> tuple[str, int]:
        """The scenario id of this kind's runs that fly M = ``m``, and its latest run number (0: none)."""
        from sb3_mat.envs.registration import env_id
        from sb3_mat.zoo.runs import ALGO, get_latest_run_id

        name = env_id(m, random_layout=self.random_layout)
        latest = get_latest_run_id(self.folder / ALGO, name)
        for trained in [k for k in uav_counts if k != m] if self.any_m and not latest else []:
            name = env_id(trained, random_layout=True)
            if latest := get_latest_run_id(self.folder / ALGO, name):
                break
        return name, latest


def sees_ues(run: Path) -> bool:
    """Whether a run's view holds UE tokens (``obs_nearest_ues``), what a refinement at flight time reads."""
    from sb3_mat.zoo.runs import load_env_config, run_env_name

    return bool(load_env_config(run, run_env_name(run)).obs_nearest_ues)


def heldout_report(
    folders: Path | list[tuple[str, Path]],
    out: Path,
    seeds: int,
    layouts: int,
    load_best: bool,
    trusted: bool,
    uav_counts: list[int],
    anywhere: list[tuple[str, Path]] | None = None,
    any_m: list[tuple[str, Path]] | None = None,
) -> None:
    """The latest ``seeds`` runs of each folder and scenario on ``layouts`` held-out UE layouts, against GREEDY
    planned per layout: printed, and appended to the report. ``anywhere`` holds folders of runs trained on the
    random-layout scenarios (``UavMec-M<M>-random-v0``). ``any_m`` holds such folders whose runs fly any number of UAVs
    (the shipped ``anym/``): where one has no run of a scenario's M, its runs of another M of ``uav_counts`` fly it.
    One run is also drawn on several layouts: the first of ``any_m``'s, else the first of ``anywhere``'s."""
    from sb3_mat.uav.heldout import evaluate_heldout, refined_suffixes
    from sb3_mat.uav.refine import DEFAULTS as REFINE  # the report flies the runs that see UEs refined at flight time
    from sb3_mat.zoo.runs import ALGO

    # twice: each UAV from its own observation (the defaults), and in order from all of them, every UE scored (the
    # state as common knowledge)
    refinements = [dict(REFINE), {**REFINE, "coordination": "common", "tokens": "all"}]

    kinds = [Kind("MAT", folders)] if isinstance(folders, Path) else [Kind(*k) for k in folders]
    kinds += [Kind(label, path, random_layout=True) for label, path in anywhere or []]
    kinds += [Kind(label, path, random_layout=True, any_m=True) for label, path in any_m or []]
    sections = []
    for m in uav_counts:
        runs: list[Path] = []
        labels: list[str] = []
        first: dict[Kind, int] = {}  # each random-layout kind with runs: the index of its first one
        for kind in kinds:
            name, latest = kind.latest(m, uav_counts)
            ids = latest_ids(latest, seeds)
            if kind.random_layout and ids:
                first[kind] = len(runs)
            runs += [kind.folder / ALGO / f"{name}_{i}" for i in ids]
            labels += [kind.label] * len(ids)
        candidates = sorted(first, key=lambda kind: not kind.any_m)  # the any-M kinds first, else in order
        across = first[candidates[0]] if candidates else None
        refined = any(sees_ues(run) for run in runs)
        summary = evaluate_heldout(
            runs,
            out / "heldout",
            layouts,
            ("GREEDY",),
            load_best,
            trusted,
            figures=1,
            labels=labels,
            across=across,
            num_uavs=m,
            refine=refinements if refined else None,
        )
        typer.echo(f"\n{summary['table']}")
        figure = f"heldout/heldout_{summary['env']}_layout0.png"
        whole = f"heldout/heldout_{summary['env']}.md"  # per layout, and who is served: beside the report
        (out / whole).write_text(summary["table"] + "\n")
        section = f"## Layouts never seen: {summary['env']}\n\n{summary['means']}\n\nPer layout: [{whole}]({whole}).\n"
        if refined:
            section += "\n"
            for suffix, knobs in zip(refined_suffixes(len(refinements)), refinements, strict=True):
                shown = ", ".join(f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v!r}" for k, v in knobs.items())
                row = suffix.lstrip(", ")
                section += f'Rows "{row}": the run\'s moves refined at flight time, `CoverageRefined({shown})`.\n'
            section += (
                "With `coordination='none'` each UAV decides from its own observation; with `'common'` the UAVs decide "
                "in index order, each from all UAVs' observations (the state as common knowledge, no message), and "
                "`tokens='all'` scores every UE, not only those the policy sees.\n"
            )
        section += f"\n![trajectories]({figure})\n"
        if across is not None:
            drawn = f"{labels[across]} ({runs[across].name})"
            section += f"\n![one policy on several layouts: {drawn}](heldout/heldout_{summary['env']}_across.png)\n"
        sections.append(section)
    with open(out / "report.md", "a") as f:
        f.write("\n" + "\n".join(sections))
    typer.echo(f"\nappended the held-out layouts to {out / 'report.md'}")


def evaluate_runs(
    folder: Path,
    algo: str,
    env: str,
    exp_id: list[int] | None,
    load_best: bool,
    episodes: int,
    seed: int,
    out: Path,
    baseline: list[str] | None,
    trusted: bool,
    heldout: int,
    num_ues: int | None,
    num_uavs: int | None,
    refine: int,
    refine_sigma: float | None,
    refine_fairness: float | None,
    refine_softness: float | None,
    refine_overlap: float | None,
    refine_wide: int | None,
    refine_tokens: str | None,
    refine_coordination: str | None,
) -> None:
    """``sb3-mat evaluate``: its options checked (one-line errors), then the runs flown against the baselines, or
    with ``heldout`` on held-out layouts (refined at flight time with ``refine``)."""
    from sb3_mat.uav.experiments import evaluate_folder

    if algo != "mat":
        raise CliError(f"--algo {algo!r} is not supported: allowed 'mat'")
    from sb3_mat.uav.experiments import BASELINE_NAMES
    from sb3_mat.uav.refine import COORDINATIONS

    chosen = tuple(baseline) if baseline else BASELINE_NAMES
    if unknown := sorted(set(chosen) - set(BASELINE_NAMES)):
        raise CliError(f"--baseline {unknown} is unknown: allowed {list(BASELINE_NAMES)}")
    if num_ues is not None and not heldout:
        raise CliError(f"--num-ues {num_ues} is invalid without --heldout: allowed only with --heldout N")
    if num_uavs is not None and not heldout:
        raise CliError(f"--num-uavs {num_uavs} is invalid without --heldout: allowed only with --heldout N")
    if refine and not heldout:
        raise CliError(f"--refine {refine} is invalid without --heldout: allowed only with --heldout N")
    if refine_tokens is not None and refine_tokens != "all" and not (refine_tokens.isdigit() and int(refine_tokens) > 0):
        raise CliError(f"--refine-tokens {refine_tokens!r} is invalid: allowed 'all' or an integer >= 1")
    if refine_coordination is not None and refine_coordination not in COORDINATIONS:
        raise CliError(f"--refine-coordination {refine_coordination!r} is invalid: allowed {', '.join(COORDINATIONS)}")
    if heldout:
        from sb3_mat.uav.heldout import HELDOUT_BASELINES, evaluate_heldout
        from sb3_mat.zoo.runs import get_model_path

        runs = [get_model_path(folder, env, i, load_best=load_best)[0] for i in exp_id or [0]]
        planners = tuple(baseline) if baseline else HELDOUT_BASELINES
        knobs = {"sigma": refine_sigma, "fairness": refine_fairness, "softness": refine_softness, "overlap": refine_overlap,
                 "coordination": refine_coordination, "wide": refine_wide,
                 "tokens": refine_tokens if refine_tokens in (None, "all") else int(refine_tokens)}  # fmt: skip
        refined = {"candidates": refine, **{k: v for k, v in knobs.items() if v is not None}} if refine else None
        summary = evaluate_heldout(
            runs, out, heldout, planners, load_best, trusted, num_ues=num_ues, num_uavs=num_uavs, refine=refined
        )
        typer.echo(summary["table"])
        typer.echo(f"wrote {out / ('heldout_' + summary['env'] + '.json')} and figures in {out}")
        return
    summary = evaluate_folder(
        folder, env, out, episodes, seed, exp_id or [0], load_best=load_best, trusted=trusted, baselines=chosen
    )
    typer.echo(summary["table"])
    typer.echo(f"wrote {out / ('results_' + env + '.json')} and figures in {out}")


def capacity_report(
    folder: Path, out: Path, seeds: int, episodes: int, load_best: bool, trusted: bool, factor: float = 1.0, m: int = 3
) -> None:
    """``make run``'s row of finite UAV capacity: the paper's layout with M = ``m`` UAVs at ``factor`` times a mean
    slot's demand of one UAV's UEs (``offloading="matching"``), beside unlimited: RANDOM, GREEDY and the latest
    ``seeds`` runs of ``folder`` (trained without capacity). Printed, appended to the report, and drawn."""
    from sb3_mat.envs.registration import env_id
    from sb3_mat.uav.capacity import capacity_rows, capacity_table, plot_capacity
    from sb3_mat.zoo.runs import ALGO, get_latest_run_id

    name = env_id(m)
    runs = [folder / ALGO / f"{name}_{i}" for i in latest_ids(get_latest_run_id(folder / ALGO, name), seeds)]
    typer.echo(f"\nflying {name} at finite UAV capacity: RANDOM, GREEDY and {len(runs)} runs, {episodes} episodes each")
    rows, demand = capacity_rows(m, [factor], episodes, {None: runs} if runs else {}, best=load_best, trusted=trusted)
    table = capacity_table(rows)
    figure = f"capacity_M{m}.png"
    plot_capacity(rows, [factor], out / figure)
    section = (
        f"\n## Finite UAV capacity ({name})\n\nEach UAV gives its UEs at most {factor:g} x {demand / 1e6:.1f} MHz a slot "
        "(a mean slot's demand of one UAV's UEs under eq. 31), offloading by deferred acceptance "
        f"(`uav_cpu_hz`, `offloading='matching'`, docs/MODEL.md); {episodes} episodes each; energy / RANDOM at the "
        "same capacity; the UAVs' flight energy summed over the UAVs and the episode.\n\n"
        f"{table}\n\n![capacity]({figure})\n"
    )
    with open(out / "report.md", "a") as f:
        f.write(section)
    typer.echo(f"\n{name} at finite capacity\n{table}\nappended it to {out / 'report.md'}")
