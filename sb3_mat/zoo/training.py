"""Training MAT on a scenario into rl-zoo3's layout (the library behind ``sb3-mat train``)."""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch as th
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from sb3_mat.envs import make_vec_env
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import scenario_config
from sb3_mat.mat import MAT
from sb3_mat.mat.loading import load_mat
from sb3_mat.uav.callbacks import PaperMetricsCallback
from sb3_mat.uav.demonstrations import learn_from_demonstrations
from sb3_mat.uav.episodes import HELDOUT_SEED_FLOOR, VALIDATION_SEED_OFFSET
from sb3_mat.uav.imitation import MATfD
from sb3_mat.uav.presets import DEFAULT_PRESET, PRESET_FIELDS, get_preset, total_timesteps
from sb3_mat.zoo.checkpoints import (
    CHECKPOINTS,
    RunCheckpointCallback,
    latest_checkpoint,
    load_random_state,
    remove_checkpoints,
    restore_run_files,
)
from sb3_mat.zoo.errors import check_run_args, check_threads
from sb3_mat.zoo.runs import (
    load_env_config,
    new_run_folder,
    read_record,
    read_status,
    remove_orphans,
    run_env_name,
    run_lock,
    save_env_config,
    write_status,
    write_yaml,
)


class AtomicEvalCallback(EvalCallback):
    """SB3's EvalCallback whose ``evaluations.npz`` is replaced atomically: SB3 writes it to a temporary name
    beside it (``.evaluations.tmp.npz``), renamed over the record once complete, so a kill never tears it."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.log_path is not None:
            self._record = Path(self.log_path + ".npz")
            self.log_path = str(self._record.with_name(".evaluations.tmp"))

    def _on_step(self) -> bool:
        result = super()._on_step()
        if self.log_path is not None and self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:  # it just wrote
            os.replace(f"{self.log_path}.npz", self._record)
        return result


class EpisodeProgressBar(BaseCallback):
    """A progress bar in episodes over all env copies (SB3's counts agent steps), its ETA smoothed (tqdm's
    ``smoothing``) so that it does not jump with each validation.

    :param n_timesteps: the run's agent steps; :param episode_steps: agent steps per episode (M T)."""

    def __init__(self, n_timesteps: int, episode_steps: int) -> None:
        super().__init__()
        self.total, self.episode_steps = n_timesteps // episode_steps, episode_steps
        self.bar: Any = None

    def _on_training_start(self) -> None:
        from tqdm.rich import tqdm

        done = self.model.num_timesteps // self.episode_steps
        self.bar = tqdm(total=self.total, initial=done, unit="episode", smoothing=0.02)

    def _on_step(self) -> bool:
        done = self.num_timesteps // self.episode_steps
        if done > self.bar.n:
            self.bar.update(done - self.bar.n)
        return True

    def _on_training_end(self) -> None:
        self.bar.refresh()
        self.bar.close()


class EvalFromStartCallback(AtomicEvalCallback):
    """The atomic EvalCallback that also evaluates before the first step, so that ``best_model`` can be the
    model that :func:`learn_from_demonstrations` handed to the RL phase."""

    def _on_training_start(self) -> None:
        self._on_step()  # n_calls is 0: EvalCallback's "every eval_freq calls" test passes


def train(
    env_id: str = "UavMec-M3-v0",
    preset_name: str = DEFAULT_PRESET,
    episodes: int = 3000,
    seed: int = 0,
    folder: str | Path = "logs",
    eval_every: int = 100,
    eval_episodes: int = 5,
    progress_bar: bool = False,
    verbose: int = 0,
    threads: int | None = None,
    hyperparams: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    args: dict[str, Any] | None = None,
    checkpoint_every: int | None = None,
    after_eval: BaseCallback | None = None,
    announce: Callable[[str], None] | None = None,
) -> Path:
    """Train MAT and write the run folder; returns it.

    :param env_id: the scenario id (``UavMec-M<M>-v0``, ``UavMec-M<M>-random-v0``), the run folder's name.
    :param preset_name: a preset of :mod:`sb3_mat.uav.presets` (``sb3-mat presets`` lists them).
    :param episodes: training episodes over all env copies (the paper: 3000).
    :param seed: seed of the model, the noise and the envs.
    :param folder: the logs folder; the run goes to ``<folder>/mat/<env_id>_<N>``, N new.
    :param eval_every: evaluate every this many episodes of each env copy (0: never).
    :param eval_episodes: deterministic evaluation episodes each time.
    :param progress_bar: show SB3's progress bar.
    :param verbose: SB3 verbosity.
    :param threads: torch threads (None: torch's default).
    :param hyperparams: MAT keyword arguments that replace the preset's (``policy_kwargs``, ``replay_buffer_kwargs`` and
        ``env_kwargs`` update the preset's key by key), as rl-zoo3's ``--hyperparams``.
    :param env_kwargs: :class:`MecConfig` fields of the scenario on top of the id's (``num_ues=80``, ...), as
        rl-zoo3's ``--env-kwargs``.
    :param args: the command's arguments, saved in ``args.yml``.
    :param checkpoint_every: write a checkpoint with the replay buffer every this many episodes of each env copy
        of the RL phase (0: never; None: a tenth of the run, so that a run can be resumed from its first tenth on),
        for :func:`resume` (:mod:`sb3_mat.zoo.checkpoints`); removed once the run finishes.
    :param announce: called, once the arguments are checked, with what the preset will cost (``Preset.cost``).
    :param after_eval: a callback to run after each validation (SB3's ``EvalCallback(callback_after_eval=...)``;
        its ``parent`` is the EvalCallback), e.g. to report to a hyperparameter search.
    """
    check_run_args(episodes, eval_every, eval_episodes, checkpoint_every, threads)
    if not 0 <= seed < HELDOUT_SEED_FLOOR - VALIDATION_SEED_OFFSET:
        raise ValueError(
            f"--seed {seed} is invalid: allowed 0 <= seed < {HELDOUT_SEED_FLOOR - VALIDATION_SEED_OFFSET} "
            f"(reset seeds from {HELDOUT_SEED_FLOOR} on are the held-out layouts, never trained on)"
        )
    _check_hyperparams(hyperparams or {})
    spec = get_preset(preset_name).with_overrides(hyperparams)
    num_envs, demonstrations = spec.num_envs, spec.demonstrations
    if checkpoint_every is None:  # a tenth of the run, in episodes of each env copy
        checkpoint_every = max(1, -(-episodes // (10 * num_envs)))
    config = spec.scenario(scenario_config(env_id, **(env_kwargs or {})))
    try:
        mat_kwargs = spec.mat_kwargs(config)
    except ValueError as err:
        raise ValueError(f"{err} ({env_id})") from None
    if announce is not None:
        announce(spec.cost(episodes))
    if threads is not None:
        th.set_num_threads(threads)

    n_timesteps = total_timesteps(episodes, config.num_uavs, config.num_slots)
    starts = mat_kwargs.get("learning_starts", 100)
    if starts > n_timesteps // SHORT_RUN:  # a short run still trains: random actions for a tenth of it at most
        mat_kwargs["learning_starts"] = n_timesteps // SHORT_RUN
        if announce is not None:
            announce(f"learning_starts {starts} -> {n_timesteps // SHORT_RUN}: a tenth of this run's {n_timesteps} timesteps")
    run = new_run_folder(folder, env_id)
    with run_lock(run):  # one writer per run folder
        env = make_vec_env(num_envs, seed=seed, monitor_file=str(run / "0"), config=config)
        model = spec.algorithm(spec.policy, env, seed=seed, verbose=verbose, tensorboard_log=str(run / "tb"), **mat_kwargs)
        recorded = {**mat_kwargs, "num_envs": num_envs, "n_timesteps": n_timesteps, "preset": preset_name}
        if spec.env_kwargs:
            recorded["env_kwargs"] = dict(spec.env_kwargs)
        if demonstrations is not None:
            recorded["demonstrations"] = demonstrations
        write_yaml(run / env_id / "config.yml", recorded)
        schedule = {"eval_every": eval_every, "eval_episodes": eval_episodes, "checkpoint_every": checkpoint_every}
        write_yaml(run / env_id / "args.yml", {**(args or {}), **schedule, "env": env_id, "algo": "mat", "seed": seed})
        save_env_config(run, env_id, config)

        callbacks, _ = _callbacks(
            run, env_id, config, seed, schedule, n_timesteps, verbose, from_start=True, after_eval=after_eval
        )
        write_status(run, env_id, "running", 0, n_timesteps)

        def before_learning() -> None:
            if demonstrations is not None:
                assert isinstance(model, MATfD)  # Preset.algorithm for a preset with demonstrations
                outcome = learn_from_demonstrations(model, config, dict(demonstrations), seed=seed, progress_bar=progress_bar)
                write_yaml(run / env_id / "demonstrations.yml", outcome)

        _learn(model, run, env_id, n_timesteps, callbacks, progress_bar, before_learning)
    return run


def resume(run: str | Path, progress_bar: bool = False, verbose: int = 0, threads: int | None = None) -> Path:
    """Continue an interrupted or killed run of :func:`train` from its last checkpoint, in the same folder.

    The model (with its optimizers and counters), the replay buffer with its priorities, torch's and numpy's
    random states, the evaluations record, the best model and the monitor CSV are restored to the checkpoint;
    the envs are reseeded (:mod:`sb3_mat.zoo.checkpoints` says why the result is not bit-identical). A finished run,
    or one without a checkpoint, is a one-line error."""
    run = Path(run)
    if not run.is_dir():
        raise FileNotFoundError(f"--resume {run}: no such run folder")
    env_id = run_env_name(run)
    status = read_status(run)
    if status.get("status") in ("finished", "untrained"):
        done = f"{status.get('status')} ({status.get('timesteps')} timesteps)"
        raise ValueError(f"--resume {run}: the run is {done}: nothing to resume")
    check_threads(threads)
    with run_lock(run):  # one writer per run folder: before anything is read or cut back
        remove_orphans(run)
        folder, record = latest_checkpoint(run)
        recorded = read_record(run / env_id / "config.yml")
        args = read_record(run / env_id / "args.yml")
        config = load_env_config(run, env_id)
        n_timesteps, num_envs, seed = int(recorded["n_timesteps"]), int(recorded["num_envs"]), int(args["seed"])
        schedule = {key: int(args[key]) for key in ("eval_every", "eval_episodes", "checkpoint_every")}
        if threads is not None:
            th.set_num_threads(threads)
        timesteps = int(record["timesteps"])
        if timesteps > n_timesteps:
            where = folder.parent / "latest.yml"
            raise ValueError(f"{where}: its timesteps={timesteps} is invalid: allowed at most the run's {n_timesteps}")
        env = make_vec_env(num_envs, seed=seed + timesteps, config=config)
        env.set_attr("episodes_begun", timesteps // (num_envs * config.num_uavs * config.num_slots))  # fairness_schedule
        model = load_mat(folder / "model.zip", env)
        if model.num_timesteps != timesteps:
            raise ValueError(f"{folder}: its model is at timestep {model.num_timesteps}, latest.yml says {timesteps}")
        model.load_replay_buffer(folder / "replay_buffer.npz")
        model.verbose = verbose
        callbacks, evaluation = _callbacks(run, env_id, config, seed, schedule, n_timesteps, verbose, from_start=False)
        restore_run_files(run, folder, record, evaluation)
        _append_monitor(env, run / "0.monitor.csv")
        for callback in callbacks:  # keep their schedules where the run left them
            callback.n_calls = timesteps // model.n_envs
        load_random_state(folder / "rng.npz")
        write_status(run, env_id, "running", timesteps, n_timesteps, checkpoint=timesteps)
        _learn(model, run, env_id, n_timesteps, callbacks, progress_bar, resumed=True)
    return run


def _learn(
    model: MAT,
    run: Path,
    env_id: str,
    n_timesteps: int,
    callbacks: list[BaseCallback],
    progress_bar: bool,
    before_learning: Callable[[], None] | None = None,
    resumed: bool = False,
) -> None:
    """The RL phase, and what the run folder says of it: as rl-zoo3, an interrupted run keeps what it learnt, in
    either phase (the final zip, status ``interrupted``); the finite guard's error keeps the last good files."""
    status = "interrupted"
    try:
        if before_learning is not None:
            before_learning()
        remaining = n_timesteps - model.num_timesteps if resumed else n_timesteps
        steps = model.num_agents * int(model.env.get_attr("config", [0])[0].num_slots)  # type: ignore[union-attr]
        bar = [EpisodeProgressBar(n_timesteps, steps)] if progress_bar else []
        model.learn(remaining, callback=[*callbacks, *bar], tb_log_name="MAT", reset_num_timesteps=not resumed)
        status = "finished"
    except KeyboardInterrupt:
        pass
    except FloatingPointError:  # save nothing non-finite
        write_status(run, env_id, "failed", model.num_timesteps, n_timesteps, checkpoint=_checkpoint_of(run))
        raise
    except OSError as err:  # disk full, read-only: the atomic writes left the last complete files; say the run failed
        checkpoint = _checkpoint_of(run)
        with contextlib.suppress(OSError):
            write_status(run, env_id, "failed", model.num_timesteps, n_timesteps, checkpoint=checkpoint)
        last = f"step_{checkpoint} (--resume {run})" if checkpoint is not None else "none"
        why = f"{err.strerror or err} while writing {err.filename or run}: the last complete checkpoint is {last}"
        raise OSError(err.errno, why) from err
    model.save(run / f"{env_id}.zip")
    if status == "finished":
        remove_checkpoints(run)
        if model._n_updates == 0:  # complete, but never reported as trained (evaluate skips it)
            status = "untrained"
    write_status(run, env_id, status, model.num_timesteps, n_timesteps, checkpoint=_checkpoint_of(run))
    if model._n_updates == 0:
        warnings.warn(f"{run} took no gradient step: its model is untrained (stopped before learning_starts?)", stacklevel=2)


def _checkpoint_of(run: Path) -> int | None:
    pointer = run / CHECKPOINTS / "latest.yml"
    return int(read_record(pointer)["timesteps"]) if pointer.is_file() else None


SHORT_RUN = 10  # learning_starts is at most 1 / SHORT_RUN of a run's timesteps


def _check_hyperparams(hyperparams: dict[str, Any]) -> None:
    """A one-line error for an override that is neither a MAT keyword nor a preset field."""
    import inspect

    allowed = set(PRESET_FIELDS)
    for cls in (MAT, MATfD):
        names = {p for p in inspect.signature(cls.__init__).parameters if not p.startswith("_")}
        allowed |= names - {"self", "policy", "env", "args", "kwargs"}
    unknown = sorted(set(hyperparams) - allowed)
    if unknown:
        raise ValueError(f"hyperparams {unknown} are unknown: allowed MAT's keywords and the preset fields: {sorted(allowed)}")


def _callbacks(
    run: Path,
    env_id: str,
    config: MecConfig,
    seed: int,
    schedule: dict[str, int],
    n_timesteps: int,
    verbose: int,
    from_start: bool,
    after_eval: BaseCallback | None = None,
) -> tuple[list[BaseCallback], EvalCallback | None]:
    """The run's callbacks: the paper's metrics in the logs, validation (``best_model.zip``) and checkpoints."""
    callbacks: list[BaseCallback] = [PaperMetricsCallback()]
    evaluation: EvalCallback | None = None
    if schedule["eval_every"] > 0:
        validation = config.as_evaluated()  # from uav_starts, scored with fairness_exponent
        eval_env = make_vec_env(1, seed=seed + VALIDATION_SEED_OFFSET, config=validation)
        kind = EvalFromStartCallback if from_start else AtomicEvalCallback
        evaluation = kind(
            eval_env,
            n_eval_episodes=schedule["eval_episodes"] * config.num_uavs,  # SB3 counts the episodes of each sub-env
            eval_freq=schedule["eval_every"] * config.num_slots,  # in VecEnv steps
            log_path=str(run),
            best_model_save_path=str(run),
            deterministic=True,
            verbose=verbose,
            callback_after_eval=after_eval,
        )
        callbacks.append(evaluation)
    if schedule["checkpoint_every"] > 0:
        every = schedule["checkpoint_every"] * config.num_slots
        checkpoints = RunCheckpointCallback(every, run, env_id, n_timesteps, evaluation, episode_steps=config.num_slots)
        callbacks.append(checkpoints)
    return callbacks, evaluation


def _append_monitor(env: Any, path: Path) -> None:
    """Point the VecMonitor's CSV at the run's ``0.monitor.csv``, appending (a resumed run continues it)."""
    from stable_baselines3.common.monitor import ResultsWriter

    env.results_writer = ResultsWriter(str(path), header={"t_start": env.t_start}, extra_keys=env.info_keywords,
                                       override_existing=False)  # fmt: skip


__all__ = ["EvalFromStartCallback", "learn_from_demonstrations", "resume", "train"]  # the recipe, re-exported
