"""Periodic checkpoints of a training run, and what resuming one restores (``sb3-mat train --resume``).

Every ``save_freq`` VecEnv steps, at the end of an episode of every copy, :class:`RunCheckpointCallback` writes
``<run>/checkpoints/step_<t>/``:

* ``model.zip``: the model with its optimizers (atomic, as every save);
* ``replay_buffer.npz``: the replay buffer's arrays and priorities (:meth:`MAT.save_replay_buffer`, no pickle);
* ``rng.npz``: torch's and numpy's global random states (exploration noise, replay sampling);
* ``best_model.zip``: the run's best model so far, if any;

and then, atomically, ``checkpoints/latest.yml``, which names that folder and records the timestep, the bytes of
``0.monitor.csv`` written so far and the evaluations made. Only then is the older folder removed, so a kill at
any moment leaves one complete checkpoint that ``latest.yml`` points to.

Resuming restores all of that; the monitor CSV is cut back to the checkpoint and the evaluations record too.
What it does not restore is the envs' own random streams (each copy's task draws and its resets): the resumed run
reseeds its envs from ``seed + t``, so it continues the same training, with the same counters, schedules and
buffer, on other draws of the tasks. A resumed run is therefore not bit-identical to one that was never stopped
(the envs sit behind SuperSuit's and SB3's wrappers, and this project saves no pickled env state).
"""

from __future__ import annotations

import shutil
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback

from sb3_mat.common.files import atomic_path, check_zip_sizes
from sb3_mat.zoo.runs import read_record, write_status, write_yaml

MAX_CHECKPOINT_INTERVAL_S = 600.0  # a run checkpoints at least every 10 minutes (at an episode's end)
CHECKPOINTS = "checkpoints"
LATEST = "latest.yml"


def save_random_state(path: Path) -> None:
    """torch's and numpy's global random states as plain arrays."""
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    assert kind == "MT19937"
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, torch=th.get_rng_state().numpy(), numpy_keys=keys, numpy_rest=np.array([pos, has_gauss, cached]))


def load_random_state(path: Path) -> None:
    with np.load(path, allow_pickle=False) as saved:
        th.set_rng_state(th.from_numpy(saved["torch"].copy()))
        pos, has_gauss, cached = saved["numpy_rest"].tolist()
        np.random.set_state(("MT19937", saved["numpy_keys"], int(pos), int(has_gauss), float(cached)))


class RunCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` with the replay buffer, for a run folder: each checkpoint replaces the last one
    (module docstring), and ``status.yml`` records its timestep.

    :param save_freq: VecEnv steps between checkpoints (a multiple of the episode length: checkpoints fall
        between episodes).
    :param run: the run folder.
    :param env_name: its env id.
    :param n_timesteps: the run's total timesteps, for ``status.yml``.
    :param eval_callback: the run's ``EvalCallback``, whose record goes into the checkpoint.
    :param episode_steps: VecEnv steps per episode: with ``max_interval_s``, a checkpoint also falls at the first
        episode boundary after ``max_interval_s`` seconds without one (a wall-clock floor for long intervals).
    """

    def __init__(
        self,
        save_freq: int,
        run: Path,
        env_name: str,
        n_timesteps: int,
        eval_callback: EvalCallback | None = None,
        episode_steps: int | None = None,
        max_interval_s: float = MAX_CHECKPOINT_INTERVAL_S,
    ) -> None:
        super().__init__(save_freq, str(run / CHECKPOINTS), name_prefix="step", save_replay_buffer=True)
        self.run, self.env_name, self.n_timesteps = run, env_name, n_timesteps
        self.eval_callback = eval_callback
        self.episode_steps, self.max_interval_s = episode_steps, max_interval_s
        self._last_time = time.monotonic()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        """Checkpoints are written here, not in ``_on_step``: SB3 calls ``on_step`` before it stores the step's
        transition and trains on it, while at the start of the next rollout both are done."""
        self.num_timesteps = self.model.num_timesteps
        steps = self.num_timesteps // self.model.n_envs
        due = steps % self.save_freq == 0
        if self.episode_steps and steps % self.episode_steps == 0:
            due = due or time.monotonic() - self._last_time >= self.max_interval_s
        if steps > 0 and due and self.num_timesteps != self._last_saved:
            self.save()

    def _init_callback(self) -> None:
        super()._init_callback()
        self._last_saved = self.num_timesteps  # a resumed run does not checkpoint its starting point again

    def save(self) -> Path:
        """Write a checkpoint now (between two rollouts); returns its folder."""
        self._last_saved, self._last_time = self.num_timesteps, time.monotonic()
        root = Path(self.save_path)
        folder = root / f"step_{self.num_timesteps}"
        folder.mkdir(parents=True, exist_ok=True)
        self.model.save_replay_buffer(folder / "replay_buffer.npz")  # type: ignore[attr-defined]
        self.model.save(folder / "model.zip")
        save_random_state(folder / "rng.npz")
        best = self.run / "best_model.zip"
        if best.is_file():
            with atomic_path(folder / "best_model.zip") as tmp:
                shutil.copyfile(best, tmp)
        monitor = self.run / "0.monitor.csv"
        record: dict[str, Any] = {
            "folder": folder.name,
            "timesteps": int(self.num_timesteps),
            "monitor_bytes": monitor.stat().st_size if monitor.is_file() else 0,
        }
        if self.eval_callback is not None:
            record["evaluations"] = len(self.eval_callback.evaluations_timesteps)
            record["best_mean_reward"] = float(self.eval_callback.best_mean_reward)
        with atomic_path(root / LATEST) as tmp:
            write_yaml(tmp, record)
        for old in root.glob("step_*"):  # only now: latest.yml no longer names them
            if old != folder:
                shutil.rmtree(old, ignore_errors=True)
        write_status(self.run, self.env_name, "running", self.num_timesteps, self.n_timesteps, checkpoint=self.num_timesteps)
        return folder


def latest_checkpoint(run: Path) -> tuple[Path, dict[str, Any]]:
    """The folder of a run's last complete checkpoint and its record; a one-line error when there is none."""
    pointer = run / CHECKPOINTS / LATEST
    if not pointer.is_file():
        raise FileNotFoundError(
            f"{run} has no checkpoint to resume from ({pointer} does not exist): allowed a run trained with "
            "--checkpoint-every > 0 that got past its first checkpoint"
        )
    record = read_record(pointer)
    folder = run / CHECKPOINTS / str(record["folder"])  # step_<timesteps>: no path of the file's choosing
    missing = [name for name in ("model.zip", "replay_buffer.npz", "rng.npz") if not (folder / name).is_file()]
    if missing:
        raise FileNotFoundError(f"{pointer} names {folder}, which lacks {missing}: the checkpoint is incomplete")
    return folder, record


def restore_run_files(run: Path, folder: Path, record: dict[str, Any], eval_callback: EvalCallback | None) -> None:
    """Cut the run's monitor CSV and evaluations record back to the checkpoint, and put its best model back; all
    read and checked before anything is cut (a torn or crafted file is a one-line error that changes nothing)."""
    evaluations, monitor = run / "evaluations.npz", run / "0.monitor.csv"
    saved: dict[str, Any] = {}
    if eval_callback is not None and evaluations.is_file():
        count = int(record.get("evaluations", 0))
        try:
            check_zip_sizes(evaluations)
            with np.load(evaluations, allow_pickle=False) as npz:
                saved = {key: npz[key][:count].tolist() for key in ("timesteps", "results", "ep_lengths")}
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
            raise ValueError(f"{evaluations} is unreadable (torn by a kill, or not SB3's record): {err}") from None
    if monitor.is_file():
        size, kept = monitor.stat().st_size, int(record.get("monitor_bytes", 0))
        if kept > size:
            raise ValueError(f"{run / CHECKPOINTS / LATEST}: its monitor_bytes={kept} is invalid: allowed at most the "
                             f"monitor's {size} bytes")  # fmt: skip
        with open(monitor, "r+b") as f:
            f.truncate(kept)
    if (folder / "best_model.zip").is_file():
        with atomic_path(run / "best_model.zip") as tmp:
            shutil.copyfile(folder / "best_model.zip", tmp)
    if eval_callback is not None and saved:
        eval_callback.evaluations_timesteps = saved["timesteps"]
        eval_callback.evaluations_results = saved["results"]
        eval_callback.evaluations_length = saved["ep_lengths"]
    if eval_callback is not None:
        eval_callback.best_mean_reward = float(record.get("best_mean_reward", -np.inf))


def remove_checkpoints(run: Path) -> None:
    """Delete a finished run's checkpoints (the replay buffer is large; the final model is in the run folder)."""
    root = run / CHECKPOINTS
    if root.is_dir():
        shutil.rmtree(root)


__all__ = [
    "CHECKPOINTS",
    "RunCheckpointCallback",
    "latest_checkpoint",
    "load_random_state",
    "remove_checkpoints",
    "restore_run_files",
    "save_random_state",
]
