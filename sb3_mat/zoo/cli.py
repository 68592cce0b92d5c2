"""The ``sb3-mat`` command line."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from sb3_mat.uav.presets import DEFAULT_PRESET, presets
from sb3_mat.zoo.errors import CliError, interrupt_on_sigterm, one_line_errors
from sb3_mat.zoo.parsing import Commands, parse_kwargs
from sb3_mat.zoo.report import capacity_report, heldout_report, report_folders

PRESETS = presets()

PRESET_HELP = f"hyperparameters: one of {sorted(PRESETS)} (default {DEFAULT_PRESET!r})"


# rich_markup_mode=None: click's plain help, which wraps cleanly at the terminal's width (rich's boxed tables cut cells)
app = typer.Typer(
    cls=Commands,
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="MAT for multi-UAV mobile edge computing.",
)


@app.callback()
def _group() -> None:
    """MAT for multi-UAV mobile edge computing: train, evaluate, reproduce the paper."""


@app.command()
@one_line_errors
def rollout(
    num_uavs: Annotated[int, typer.Option(help="M, the number of UAVs")] = 4,
    num_ues: Annotated[int, typer.Option(help="N, the number of UEs")] = 50,
    seed: Annotated[int, typer.Option(help="seed of the env and the random policy")] = 0,
    out: Annotated[Path, typer.Option(help="folder for rollout.png and metrics.csv")] = Path("results/rollout"),
) -> None:
    """Fly one episode under the random policy; write a rendered PNG and the per-step metrics."""
    from sb3_mat.uav.episodes import random_rollout

    last, energy = random_rollout(num_uavs, num_ues, seed, out)
    typer.echo(
        f"random policy, M={num_uavs}, N={num_ues}, seed={seed}: f^e={last['fairness_ue']:.3f} "
        f"f^u={last['fairness_load']:.3f} total UE energy={energy:.4f} J"
    )
    typer.echo(f"wrote {out / 'rollout.png'} and {out / 'metrics.csv'}")


def _num_uavs_env(env: str | None, num_uavs: int) -> str:
    from sb3_mat.envs.registration import env_id, scenario_config

    name = env or env_id(num_uavs)
    scenario_config(name)  # validates the id
    return name


@app.command()
@one_line_errors
def train(
    num_uavs: Annotated[int, typer.Option(help="M: trains on UavMec-M<M>-v0")] = 3,
    env: Annotated[str | None, typer.Option(help="scenario id instead of --num-uavs, e.g. UavMec-M4-v0")] = None,
    episodes: Annotated[int, typer.Option(help="training episodes over all env copies (the paper: 3000)")] = 3000,
    seed: Annotated[int, typer.Option(help="seed of the model, the noise and the envs")] = 0,
    preset: Annotated[str, typer.Option(help=PRESET_HELP)] = DEFAULT_PRESET,
    folder: Annotated[Path, typer.Option("--folder", "-f", help="logs folder; the run goes to <folder>/mat/<env>_<N>")] = Path(
        "logs"
    ),
    eval_every: Annotated[int, typer.Option(help="evaluate every this many episodes of each env copy (0: never)")] = 100,
    eval_episodes: Annotated[int, typer.Option(help="deterministic episodes per evaluation")] = 5,
    threads: Annotated[int | None, typer.Option(help="torch threads")] = None,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
    verbose: Annotated[int, typer.Option(help="SB3 verbosity: 0, 1 or 2")] = 0,
    checkpoint_every: Annotated[
        int | None,
        typer.Option(
            help="checkpoint every this many episodes of each env copy (0: never; default: a tenth of the run, and "
            "at least every 10 minutes)"
        ),
    ] = None,
    resume: Annotated[
        Path | None,
        typer.Option(help="continue this interrupted or killed run folder from its last checkpoint (other options: ignored)"),
    ] = None,
    env_kwargs: Annotated[
        list[str] | None,
        typer.Option(help="MecConfig fields of the scenario, KEY:VALUE ..., e.g. --env-kwargs num_ues:80 side_length:150"),
    ] = None,
    hyperparams: Annotated[
        list[str] | None,
        typer.Option(
            "--hyperparams", "-params", help="preset settings to override, KEY:VALUE ...: -params gamma:0.9 batch_size:256"
        ),
    ] = None,
) -> None:
    """Train MAT with a preset (default: mat, RL alone) and write the run in rl-zoo3's layout.

    Any scenario: --num-uavs 5 --env-kwargs num_ues:80 side_length:150."""
    from sb3_mat.envs.registration import scenario_config
    from sb3_mat.zoo.errors import check_run_args

    check_run_args(episodes, eval_every, eval_episodes, checkpoint_every, threads)  # before torch is imported
    scenario, overrides = parse_kwargs(env_kwargs or [], "--env-kwargs"), parse_kwargs(hyperparams or [], "--hyperparams")
    if resume is None:
        if preset not in PRESETS:
            raise CliError(f"--preset {preset!r} is unknown: allowed one of {sorted(PRESETS)}")
        name = _num_uavs_env(env, num_uavs)
        scenario_config(name, **scenario)
    from sb3_mat.zoo.training import resume as resume_run
    from sb3_mat.zoo.training import train as train_run

    interrupt_on_sigterm()
    if resume is not None:
        typer.echo(f"resumed and wrote {resume_run(resume, progress_bar=progress, verbose=verbose, threads=threads)}")
        return
    args = {
        "episodes": episodes,
        "preset": preset,
        "folder": str(folder),
        "eval_every": eval_every,
        "eval_episodes": eval_episodes,
        "env_kwargs": scenario,
        "hyperparams": overrides,
    }
    run = train_run(
        name,
        preset,
        episodes,
        seed,
        folder,
        eval_every,
        eval_episodes,
        progress_bar=progress,
        verbose=verbose,
        threads=threads,
        args=args,
        checkpoint_every=checkpoint_every,
        announce=lambda text: typer.echo(text, err=True),
        hyperparams=overrides,
        env_kwargs=scenario,
    )
    from sb3_mat.zoo.runs import how_it_ended

    typer.echo(how_it_ended(run))


@app.command("presets")
@one_line_errors
def list_presets(
    num_uavs: Annotated[int, typer.Option(help="M of the scenario whose derived settings to show")] = 3,
    env: Annotated[str | None, typer.Option(help="scenario id instead of --num-uavs")] = None,
    env_kwargs: Annotated[list[str] | None, typer.Option(help="MecConfig fields, KEY:VALUE ...")] = None,
) -> None:
    """List the presets, and what a scenario gives them (the only settings that differ between scenarios)."""
    from sb3_mat.envs.registration import scenario_config
    from sb3_mat.uav.presets import derived

    for name, spec in PRESETS.items():
        typer.echo(f"{name}{' (default)' if name == DEFAULT_PRESET else ''}: {spec.help}")
    name = _num_uavs_env(env, num_uavs)
    config = scenario_config(name, **parse_kwargs(env_kwargs or [], "--env-kwargs"))
    given = derived(config)
    typer.echo(
        f"{name} (M={config.num_uavs}, N={config.num_ues}, L={config.side_length:g} m) gives mat: "
        f"obs_nearest_ues={given['obs_nearest_ues']} UE tokens, waypoint_reach={given['waypoint_reach']:.4g} (d^max / L)"
    )


@app.command()
@one_line_errors
def evaluate(
    folder: Annotated[Path, typer.Option("--folder", "-f", help="logs folder (rl-zoo3 layout)")] = Path("logs"),
    algo: Annotated[str, typer.Option(help="algorithm folder; only 'mat'")] = "mat",
    env: Annotated[str, typer.Option(help="scenario id, e.g. UavMec-M3-v0")] = "UavMec-M3-v0",
    exp_id: Annotated[list[int] | None, typer.Option(help="run number(s) N of <env>_<N>; 0 or none: the latest")] = None,
    load_best: Annotated[bool, typer.Option(help="load best_model.zip instead of the final model")] = False,
    episodes: Annotated[int, typer.Option(help="seeded evaluation episodes per policy")] = 20,
    seed: Annotated[int, typer.Option(help="the first episode's seed")] = 0,
    out: Annotated[Path, typer.Option(help="folder for the results JSON and the figures")] = Path("results/evaluate"),
    baseline: Annotated[
        list[str] | None,
        typer.Option(help="baselines to compare with (repeat the option; default ROLLOUT, GREEDY, CIRCLE and RANDOM)"),
    ] = None,
    trusted: Annotated[
        bool, typer.Option(help="load checkpoints with SB3's full load, which unpickles code: only for files you trust")
    ] = False,
    heldout: Annotated[
        int,
        typer.Option(help="instead: fly the runs on this many held-out UE layouts (1..20), against planners per layout"),
    ] = 0,
    num_ues: Annotated[
        int | None, typer.Option(help="with --heldout: layouts of this many UEs (default: as trained)", min=1)
    ] = None,
    num_uavs: Annotated[
        int | None,
        typer.Option(
            help="with --heldout: fly this many UAVs with each run's shared actor (its view must not depend on M: "
            "obs_others='probes')",
            min=1,
        ),
    ] = None,
    refine: Annotated[
        int,
        typer.Option(
            help="with --heldout: also fly each run with each UAV's moves refined at flight time, the best of its "
            "policy's move and this many around it by the coverage model's gain (0: none)",
            min=0,
        ),
    ] = 0,
    refine_sigma: Annotated[
        float | None,
        typer.Option(help="with --refine: the std of the drawn moves (action units; default: CoverageRefined's)", min=0),
    ] = None,
    refine_fairness: Annotated[
        float | None,
        typer.Option(
            help="with --refine: kappa, how much the UEs' f^e weights count in the gain (default: CoverageRefined's)",
            min=0,
        ),
    ] = None,
    refine_softness: Annotated[
        float | None,
        typer.Option(
            help="with --refine: the width of the gain's coverage edge, metres (0: the env's hard edge; default: "
            "CoverageRefined's)",
            min=0,
        ),
    ] = None,
    refine_overlap: Annotated[
        float | None,
        typer.Option(
            help="with --refine: what a UE another UAV covers now counts for in the gain, as a share of an uncovered "
            "one (default: CoverageRefined's)",
            min=0,
            max=1,
        ),
    ] = None,
    refine_wide: Annotated[
        float | None,
        typer.Option(
            help="with --refine: the share of the drawn moves taken over the whole action box instead of around the "
            "policy's move (default: CoverageRefined's)",
            min=0,
            max=1,
        ),
    ] = None,
    refine_tokens: Annotated[
        str | None,
        typer.Option(
            help="with --refine: how many of the UEs nearest to each UAV the search scores, or 'all' (default: those "
            "the policy sees)",
        ),
    ] = None,
    refine_coordination: Annotated[
        str | None,
        typer.Option(
            help="with --refine: 'none', each UAV from its own observation, all at once; 'common', in index order "
            "from all UAVs' observations (the state as common knowledge; default: CoverageRefined's)",
        ),
    ] = None,
) -> None:
    """Evaluate MAT checkpoints against ROLLOUT, GREEDY, CIRCLE and RANDOM on the same episodes.

    With --heldout, on UE layouts training never saw, against GREEDY (and --baseline ROLLOUT) planned for each."""
    from sb3_mat.zoo.report import evaluate_runs

    _num_uavs_env(env, 1)
    evaluate_runs(**{k: v for k, v in locals().items() if k != "evaluate_runs"})


@app.command()
@one_line_errors
def reproduce(
    seeds: Annotated[int, typer.Option(help="training seeds per scenario")] = 3,
    episodes: Annotated[int, typer.Option(help="training episodes (the paper: 3000)")] = 3000,
    preset: Annotated[str, typer.Option(help=PRESET_HELP)] = DEFAULT_PRESET,
    num_uavs: Annotated[list[int] | None, typer.Option(help="scenarios (default: 3 and 4)")] = None,
    folder: Annotated[Path, typer.Option("--folder", "-f", help="logs folder")] = Path("logs"),
    out: Annotated[Path, typer.Option(help="folder for the report and figures")] = Path("results/reproduce"),
    eval_episodes: Annotated[int, typer.Option(help="evaluation episodes per policy")] = 20,
    train_runs: Annotated[
        bool, typer.Option("--train/--no-train", help="train first, or report the latest runs in --folder")
    ] = True,
    threads: Annotated[int | None, typer.Option(help="torch threads")] = None,
    load_best: Annotated[bool, typer.Option(help="report best_model.zip instead of the final models")] = False,
) -> None:
    """The paper for M=3 and M=4: train over seeds, evaluate against the baselines, write figures and a report."""
    from sb3_mat.zoo.training import train as train_run

    if preset not in PRESETS:
        raise CliError(f"--preset {preset!r} is unknown: allowed one of {sorted(PRESETS)}")
    counts = num_uavs or [3, 4]
    if train_runs:
        for m in counts:
            for s in range(seeds):
                name = _num_uavs_env(None, m)
                run = train_run(
                    name, preset, episodes, s, folder, eval_every=100, eval_episodes=5, progress_bar=True, threads=threads
                )
                typer.echo(f"wrote {run}")
    command = f"sb3-mat reproduce --seeds {seeds} --episodes {episodes} --preset {preset} --folder {folder} --out {out}"
    command += " --load-best" if load_best else ""
    report_folders(folder, out, seeds, eval_episodes, 0, counts, command, load_best=load_best)


@app.command()
@one_line_errors
def run(
    folder: Annotated[
        Path | None, typer.Option("--folder", "-f", help="checkpoints in rl-zoo3's layout (default: the shipped ones)")
    ] = None,
    out: Annotated[Path, typer.Option(help="folder for the report and figures")] = Path("results"),
    seeds: Annotated[int, typer.Option(help="training seeds per scenario to evaluate (the latest runs)")] = 3,
    episodes: Annotated[int, typer.Option(help="evaluation episodes per policy")] = 20,
    load_best: Annotated[bool, typer.Option(help="evaluate best_model.zip instead of the final models")] = False,
    rl_folder: Annotated[
        Path | None, typer.Option(help="checkpoints trained by RL alone, reported beside --folder's (default: <folder>/rl)")
    ] = None,
    trusted: Annotated[
        bool, typer.Option(help="load checkpoints with SB3's full load, which unpickles code: only for files you trust")
    ] = False,
    heldout: Annotated[int, typer.Option(help="also fly the runs on this many held-out UE layouts (0: none)")] = 20,
) -> None:
    """The main job: evaluate the shipped checkpoints against the baselines; write figures and a report.

    Where ``<folder>/rl`` (or ``--rl-folder``) holds runs too, they are reported as "MAT, RL only" beside
    ``--folder``'s as "MAT, from demonstrations"; ``<folder>/paper`` holds the ``paper`` preset's training record
    (its monitor file, no model), drawn as a training curve."""
    if folder is None:
        from sb3_mat import pretrained_path

        folder = pretrained_path()
    rl = rl_folder if rl_folder is not None else folder / "rl"
    if rl_folder is not None and not rl.is_dir():
        raise CliError(f"--rl-folder {rl}: no such folder")
    folders: Path | list[tuple[str, Path]] = folder
    if rl.is_dir():
        folders = [("MAT, RL only", rl), ("MAT, from demonstrations", folder)]
    command = f"sb3-mat run --folder {folder} --out {out}" + (" --load-best" if load_best else "")
    command += f" --rl-folder {rl_folder}" if rl_folder is not None else ""
    paper = [("MAT, paper preset", folder / "paper")] if (folder / "paper").is_dir() else []
    report_folders(
        folders, out, seeds, episodes, 0, [3, 4], command, load_best=load_best, trusted=trusted, curve_folders=paper
    )
    capacity_report(folders[0][1] if isinstance(folders, list) else folders, out, seeds, episodes, load_best, trusted)
    if heldout:
        anywhere = [("MAT on random layouts, from GREEDY", folder / "any")] if (folder / "any").is_dir() else []
        any_m = [("MAT on random layouts, RL only, any M", folder / "anym")] if (folder / "anym").is_dir() else []
        heldout_report(folders, out, seeds, heldout, load_best, trusted, [3, 4], anywhere, any_m)


@app.command()
@one_line_errors
def pretrained(
    path: Annotated[bool, typer.Option("--path", help="print only the folder of the shipped checkpoints")] = False,
) -> None:
    """Where the shipped checkpoints are (installed with the package) and what they hold."""
    from sb3_mat import pretrained_path

    root = pretrained_path()
    if not root.is_dir():
        raise CliError(f"{root} does not exist: this installation has no shipped checkpoints (reinstall sb3_mat)")
    if path:
        typer.echo(str(root))
        return
    kinds = (
        ("RL only", root / "rl" / "mat"),
        ("from demonstrations", root / "mat"),
        ("on random layouts, from GREEDY's demonstrations", root / "any" / "mat"),
        ("on random layouts, any number of UAVs, RL only", root / "anym" / "mat"),
        ("the paper preset's training record, no model", root / "paper" / "mat"),
    )
    for kind, sub in kinds:
        runs = sorted(p.name for p in sub.glob("*_[0-9]*") if p.is_dir())
        typer.echo(f"{kind}: {sub} ({', '.join(runs) or 'none'})")
    typer.echo(f"evaluate them: sb3-mat run --folder {root} --load-best")


@app.command()
@one_line_errors
def sweep(
    env: Annotated[str, typer.Option(help="scenario id")] = "UavMec-M3-v0",
    preset: Annotated[str, typer.Option(help=PRESET_HELP)] = DEFAULT_PRESET,
    seeds: Annotated[list[int] | None, typer.Option(help="training seeds (repeat the option; default 0, 1, 2)")] = None,
    episodes: Annotated[int, typer.Option(help="training episodes per trial")] = 2000,
    variant: Annotated[
        list[str] | None,
        typer.Option(help="a variant NAME:KEY=VALUE[,KEY=VALUE...] of preset overrides (repeat; default: the preset)"),
    ] = None,
    search: Annotated[
        list[str] | None,
        typer.Option(help="Optuna search over NAME=loguniform|uniform|int:LOW:HIGH or NAME=choice:A,B (repeat)"),
    ] = None,
    num_samples: Annotated[int, typer.Option(help="trials of an Optuna search")] = 8,
    asha: Annotated[bool, typer.Option(help="stop unpromising trials early (ASHA on the validation return)")] = False,
    eval_every: Annotated[int, typer.Option(help="validate every this many episodes of each env copy")] = 25,
    eval_episodes: Annotated[int, typer.Option(help="episodes per validation")] = 5,
    score_episodes: Annotated[int, typer.Option(help="seeded episodes that score each trial's best model")] = 20,
    folder: Annotated[Path, typer.Option("--folder", "-f", help="the sweep's folder (runs in rl-zoo3's layout)")] = Path(
        "sweeps"
    ),
    address: Annotated[str | None, typer.Option(help="an existing Ray cluster (default: a local instance)")] = None,
    cpus_per_trial: Annotated[float, typer.Option(help="CPUs Ray gives each trial")] = 1.0,
    env_kwargs: Annotated[
        list[str] | None, typer.Option(help="MecConfig fields of the scenario, KEY:VALUE ..., as train's")
    ] = None,
) -> None:
    """Seeds x variants, or an Optuna search, on Ray Tune: one table and one figure over training seeds."""
    from sb3_mat.zoo.parsing import parse_search, parse_variants

    if preset not in PRESETS:
        raise CliError(f"--preset {preset!r} is unknown: allowed one of {sorted(PRESETS)}")
    variants = parse_variants(variant or [])
    for name, value in (("--episodes", episodes), ("--num-samples", num_samples), ("--score-episodes", score_episodes)):
        if value < 1:
            raise CliError(f"{name} {value} is invalid: allowed an integer >= 1")
    from sb3_mat.zoo.sweep import run_sweep

    try:
        summary = run_sweep(
            env, preset, seeds or [0, 1, 2], episodes, folder, variants=variants or None, search=parse_search(search or []),
            num_samples=num_samples, asha=asha, eval_every=eval_every, eval_episodes=eval_episodes,
            score_episodes=score_episodes, address=address, cpus_per_trial=cpus_per_trial,
            env_kwargs=parse_kwargs(env_kwargs or [], "--env-kwargs"),
        )  # fmt: skip
    except ImportError as err:
        raise CliError(str(err)) from None
    typer.echo(summary["table"])
    typer.echo(f"wrote {folder / f'sweep_{env}.md'}, .json and .png")


def main() -> None:
    """Entry point of ``python -m sb3_mat.zoo.cli``."""
    app()


if __name__ == "__main__":
    main()
