"""Training runs in rl-zoo3's layout, and finding them again as rl-zoo3 does.

A run of algorithm ``mat`` on scenario ``UavMec-M3-v0`` lives in ``<folder>/mat/UavMec-M3-v0_<N>/``:

* ``UavMec-M3-v0.zip``: the final model (no replay buffer); ``best_model.zip``: the best evaluation;
* ``evaluations.npz``: SB3's ``EvalCallback`` record (timesteps, results, ep_lengths);
* ``0.monitor.csv``: the per-agent episode returns (SB3's ``VecMonitor``);
* ``UavMec-M3-v0/config.yml``: the hyperparameters, ``UavMec-M3-v0/args.yml``: the command's
  arguments, ``UavMec-M3-v0/env_config.yml``: the :class:`MecConfig` that rebuilds the env,
  ``UavMec-M3-v0/status.yml``: ``running``, ``finished``, ``interrupted`` or ``failed``, the timestep reached and
  that of the last checkpoint;
* ``checkpoints/``: the last periodic checkpoint (model with optimizers, replay buffer, random states) that
  ``sb3-mat train --resume`` continues from;
* ``tb/``: TensorBoard logs.
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sb3_mat.common.files import atomic_path, read_text_bounded, safe_yaml, short_repr
from sb3_mat.envs.config import MecConfig

ALGO = "mat"


def get_latest_run_id(log_path: str | Path, env_name: str) -> int:
    """The highest ``N`` among the folders ``<log_path>/<env_name>_<N>`` (0 when none), as rl-zoo3."""
    max_run_id = 0
    for path in glob.glob(os.path.join(str(log_path), env_name + "_[0-9]*")):
        suffix = Path(path).name[len(env_name) + 1 :]
        if suffix.isdigit():
            max_run_id = max(max_run_id, int(suffix))
    return max_run_id


def new_run_folder(folder: str | Path, env_name: str) -> Path:
    """Create and return the next run folder ``<folder>/mat/<env_name>_<N+1>`` (never an existing one, also when
    runs start side by side: a number another run took first is skipped)."""
    log_path = Path(folder) / ALGO
    log_path.mkdir(parents=True, exist_ok=True)
    while True:
        run = log_path / f"{env_name}_{get_latest_run_id(log_path, env_name) + 1}"
        try:
            run.mkdir()
        except FileExistsError:
            continue
        (run / env_name).mkdir()
        return run


STATUSES = ("running", "finished", "interrupted", "failed", "untrained")  # untrained: finished, no gradient step


def write_status(
    run: Path, env_name: str, status: str, timesteps: int, n_timesteps: int, checkpoint: int | None = None
) -> None:
    """Record in ``<run>/<env>/status.yml`` whether the run is ``running``, ``finished``, ``interrupted`` or ``failed``
    (stopped by the finite guard), the timestep it reached of ``n_timesteps``, and the timestep of its last
    checkpoint (``checkpoints/``, what ``sb3-mat train --resume`` continues from), written atomically."""
    if status not in STATUSES:
        raise ValueError(f"status={status!r} is invalid: allowed one of {STATUSES}")
    record = {"status": status, "timesteps": int(timesteps), "n_timesteps": int(n_timesteps)}
    if checkpoint is not None:
        record["checkpoint"] = int(checkpoint)
    with atomic_path(run / env_name / "status.yml") as tmp:
        write_yaml(tmp, record)


def read_status(run: Path) -> dict[str, Any]:
    """A run's ``status.yml`` as a mapping (``{"status": "finished"}`` for runs made before it existed)."""
    path = run / run_env_name(run) / "status.yml"
    return read_record(path) if path.is_file() else {"status": "finished"}


def how_it_ended(run: Path) -> str:
    """``wrote <run>``, and for a run that did not finish, how far it got and how to continue it."""
    status = read_status(run)
    if status.get("status") == "finished":
        return f"wrote {run}"
    if status.get("status") == "untrained":
        return f"wrote {run} (untrained: it ended before its first gradient step; train more episodes)"
    done = f"{status.get('status')} at {status.get('timesteps')} of {status.get('n_timesteps')} timesteps"
    if status.get("checkpoint") is not None:
        return f"wrote {run} ({done}); continue it with: sb3-mat train --resume {run}"
    return f"wrote {run} ({done}, before its first checkpoint: it cannot be resumed)"


def run_status(run: Path) -> str:
    """A run's status: ``finished`` where ``status.yml`` says so or where there is none (runs made before it)."""
    path = run / run_env_name(run) / "status.yml"
    if not path.is_file():
        return "finished"
    try:
        return str(read_yaml(path)["status"])
    except (OSError, ValueError, TypeError, KeyError, yaml.YAMLError):
        return "unreadable"


def get_model_path(folder: str | Path, env_name: str, exp_id: int = 0, load_best: bool = False) -> tuple[Path, Path]:
    """``(run folder, model path)`` of experiment ``exp_id`` (0: the latest finished run), as rl-zoo3's
    ``get_model_path``. The lookup of the latest passes over runs that are still running or were interrupted,
    and names them; ``exp_id`` reaches any run."""
    log_path = Path(folder) / ALGO
    if not Path(folder).is_dir():
        raise FileNotFoundError(f"--folder {folder}: no such folder")
    if exp_id == 0:
        latest = get_latest_run_id(log_path, env_name)
        if latest == 0:
            raise FileNotFoundError(f"no run of {ALGO} on {env_name} under {log_path} (expected {env_name}_<N> folders)")
        skipped = []
        for candidate in range(latest, 0, -1):
            run = log_path / f"{env_name}_{candidate}"
            if not run.is_dir():
                continue
            status = run_status(run)
            if status == "finished":
                exp_id = candidate
                break
            skipped.append(f"{run.name} ({status})")
        if exp_id == 0:
            raise FileNotFoundError(
                f"no finished run of {ALGO} on {env_name} under {log_path}: {', '.join(skipped)}; pick one with --exp-id N"
            )
    run = log_path / f"{env_name}_{exp_id}"
    if not run.is_dir():
        raise FileNotFoundError(f"--exp-id {exp_id}: {run} does not exist")
    model = run / ("best_model.zip" if load_best else f"{env_name}.zip")
    if not model.is_file():
        raise FileNotFoundError(f"{model} does not exist" + ("" if load_best else " (try --load-best)"))
    return run, model


def write_yaml(path: Path, data: dict[str, Any]) -> None:
    """rl-zoo3 writes its yml files as sorted lists of (key, value) pairs (nested mappings keep their order)."""
    with open(path, "w") as f:
        yaml.dump([[key, _plain(data[key])] for key in sorted(data)], f, sort_keys=False)


def read_yaml(path: Path) -> dict[str, Any]:
    """A yml file of this layout as a mapping: rl-zoo3's list of (key, value) pairs, or a mapping; anything else
    (empty, a scalar, not YAML) is a one-line ``ValueError`` that names the file."""
    try:
        loaded = safe_yaml(read_text_bounded(path), str(path))
    except yaml.YAMLError as err:
        where = getattr(err, "problem_mark", None)
        at = f" (line {where.line + 1})" if where is not None else ""
        problem = getattr(err, "problem", None)
        why = (
            "it uses a YAML alias (*name), which a record never needs"
            if problem and "alias" in problem
            else "allowed a mapping or a list of [key, value] pairs"
        )
        raise ValueError(f"{path} is not valid YAML{at}: {why}") from None
    if isinstance(loaded, dict):
        return loaded
    if isinstance(loaded, list) and all(isinstance(p, (list, tuple)) and len(p) == 2 for p in loaded):
        return {key: value for key, value in loaded}
    kind = "empty" if loaded is None else f"a {type(loaded).__name__}"
    raise ValueError(f"{path} is {kind}: allowed a mapping or a list of [key, value] pairs")


# What resume reads of a run's records, by file: (type, low, high) for numbers, a tuple of choices for strings.
_COUNT = (int, 0, 10**12)
RECORDS: dict[str, dict[str, Any]] = {
    "args.yml": {"seed": (int, 0, 2**32 - 1), "eval_every": (int, 0, 10**7), "eval_episodes": (int, 0, 10**5),
                 "checkpoint_every": (int, 0, 10**7)},
    "config.yml": {"n_timesteps": (int, 1, 10**12), "num_envs": (int, 1, 4096)},
    "latest.yml": {"timesteps": _COUNT, "monitor_bytes": (int, 0, 2**40), "evaluations": (int, 0, 10**9),
                   "best_mean_reward": (float, -np.inf, np.inf), "folder": "step_<timesteps>"},
    "status.yml": {"status": STATUSES, "timesteps": _COUNT, "n_timesteps": _COUNT, "checkpoint": _COUNT},
}  # fmt: skip
OPTIONAL = {"latest.yml": ("monitor_bytes", "evaluations", "best_mean_reward"), "status.yml": ("checkpoint",)}


def read_record(path: Path) -> dict[str, Any]:
    """One of a run's records (:data:`RECORDS`, by file name) read with :func:`read_yaml`, each field it names checked
    by type and range; a missing field (unless :data:`OPTIONAL`) or a bad one is a one-line error naming both."""
    optional = OPTIONAL.get(path.name, ())
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: the run folder is incomplete")
    record = read_yaml(path)
    for name, rule in RECORDS[path.name].items():
        if name not in record:
            if name in optional:
                continue
            raise ValueError(f"{path}: its field {name!r} is missing")
        value, bad = record[name], False
        if rule == "step_<timesteps>":
            bad = value != f"step_{record.get('timesteps')}"
            allowed = f"'step_<timesteps>' ('step_{record.get('timesteps')}')"
        elif isinstance(rule, tuple) and isinstance(rule[0], str):
            bad, allowed = value not in rule, f"one of {rule}"
        else:
            kind, low, high = rule
            number = (int,) if kind is int else (int, float)
            bad = isinstance(value, bool) or not isinstance(value, number) or not (low <= value <= high)
            allowed = f"{'an integer' if kind is int else 'a number'} in [{low}, {high}]"
        if bad:
            raise ValueError(f"{path}: its {name}={short_repr(value)} is invalid: allowed {allowed}")
    return record


LOCK = ".lock"  # a run folder's writer lock: the holder's PID


@contextmanager
def run_lock(run: Path) -> Iterator[None]:
    """Hold ``<run>/.lock`` (``fcntl.flock``) while training or resuming the run: a second writer is a one-line
    error naming the holder's PID. The kernel drops the lock of a process that dies, so a lock file left by a
    killed run is simply taken over."""
    import fcntl

    path = run / LOCK
    with open(path, "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read(32).strip() or "unknown"
            raise RunLocked(
                f"{run} is being written by process {holder} (it holds {path}): allowed one writer per run; wait for "
                "it to finish or stop it"
            ) from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        try:
            yield
        finally:
            f.seek(0)
            f.truncate()
            fcntl.flock(f, fcntl.LOCK_UN)


def remove_orphans(run: Path) -> list[Path]:
    """Remove the temporary files that an interrupted write left in a run folder (``.<name>.<random>.tmp`` of
    :func:`~sb3_mat.common.files.atomic_path`, ``.evaluations.tmp.npz``); call it holding :func:`run_lock`."""
    orphans = [*run.rglob(".*.tmp"), *run.rglob(".evaluations.tmp.npz")]
    for path in orphans:
        path.unlink(missing_ok=True)
    return orphans


class RunLocked(OSError):
    """Another process trains or resumes this run folder (an ``OSError``: the folder is busy)."""


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def save_env_config(run: Path, env_name: str, config: MecConfig) -> None:
    write_yaml(run / env_name / "env_config.yml", config.to_dict())


def load_env_config(run: Path, env_name: str) -> MecConfig:
    path = run / env_name / "env_config.yml"
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: the run does not say how to rebuild its env")
    return MecConfig.from_dict(read_yaml(path))


def run_env_name(run: Path) -> str:
    """The env id of a run folder ``.../<env_id>_<N>``."""
    match = re.match(r"^(.*)_(\d+)$", run.name)
    if match is None:
        raise ValueError(f"{run} is not a run folder (<env_id>_<N>)")
    return match.group(1)


__all__ = [
    "ALGO",
    "STATUSES",
    "get_latest_run_id",
    "get_model_path",
    "how_it_ended",
    "load_env_config",
    "new_run_folder",
    "read_status",
    "read_yaml",
    "run_env_name",
    "run_status",
    "save_env_config",
    "write_status",
    "write_yaml",
]
