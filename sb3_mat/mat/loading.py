"""Loading MAT checkpoints without running code from them.

An SB3 zip keeps some of its ``data`` entries as base64 cloudpickle (the policy class, the spaces, the
schedules, ...), and ``MAT.load`` unpickles them: a crafted file runs whatever it holds. :func:`load_mat`
reads ``data`` as JSON only, rebuilds every pickled entry it knows from the plain entries and the env, and
hands them to SB3's own ``custom_objects``, which then skips their pickles; tensors are read with
``torch.load(weights_only=True)`` (as SB3 reads them). A pickled entry it does not know is refused.

What is rebuilt rather than read (it affects further training, not prediction): the train frequency
(``(1, "step")``), the exploration noise's state (built anew from ``noise_sigma`` and its schedule), the
episode-info buffers and the last observation.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch as th
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.utils import FloatSchedule

from sb3_mat.common.buffers import MultiAgentReplayBuffer
from sb3_mat.common.files import check_zip_sizes
from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer
from sb3_mat.mat.mat import MAT
from sb3_mat.policies.mat_policy import MATPolicy

# The policy classes a checkpoint may name (its plain ``policy_name`` entry), by name: nothing is imported or
# unpickled from the file. An application registers its own (:func:`register_policy`).
POLICIES: dict[str, type[MATPolicy]] = {}


def policy_name(cls: type) -> str:
    """The name a checkpoint records for a policy class."""
    return f"{cls.__module__}.{cls.__qualname__}"


def register_policy(cls: type[MATPolicy]) -> type[MATPolicy]:
    """Let :func:`load_mat` rebuild checkpoints of the policy class ``cls`` (a :class:`MATPolicy` subclass), and let
    ``MAT("<its class name>", env)`` name it, as SB3's ``"MlpPolicy"``."""
    if not (isinstance(cls, type) and issubclass(cls, MATPolicy)):
        raise ValueError(f"register_policy({cls!r}) is invalid: allowed a MATPolicy subclass")
    POLICIES[policy_name(cls)] = cls
    MAT.policy_aliases.setdefault(cls.__name__, cls)
    return cls


register_policy(MATPolicy)


MAX_DATA_BYTES = 2**24  # a checkpoint's JSON 'data' entry (its hyperparameters)


class UnsafeCheckpoint(ValueError):
    """A checkpoint that holds pickled objects :func:`load_mat` does not rebuild (or is not a MAT zip)."""


class CorruptCheckpoint(ValueError):
    """A checkpoint that loads but holds weights no policy can fly with (NaN or inf)."""


def _schedule(data: dict[str, Any], key: str) -> FloatSchedule:
    """The constant schedule of ``data[key]``, a number (SB3 pickles the schedule itself)."""
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UnsafeCheckpoint(f"its {key} is not a number (a pickled schedule)")
    return FloatSchedule(float(value))


# How each pickled entry of a MAT zip is rebuilt without its pickle.
def _policy_class(data: dict[str, Any], env: Any) -> type[MATPolicy]:
    name = data.get("policy_name", _legacy_policy_name(data))
    if name not in POLICIES:
        raise UnsafeCheckpoint(
            f"its policy_name {str(name)[:80]!r} is not a registered policy: allowed {sorted(POLICIES)} (import the "
            "module that defines it first, as sb3_mat.uav.policy, which calls sb3_mat.mat.loading.register_policy)"
        )
    return POLICIES[name]


def _legacy_policy_name(data: dict[str, Any]) -> str:
    """The policy a checkpoint saved before ``policy_name`` was recorded (sb3_mat < 0.9) names by its pickle's module:
    the UAV policy when its kwargs hold the UAV's keys, else MATPolicy (then the only policy class)."""
    uav = {"waypoint_reach", "critic_reach", "action_encoding", "waypoint_relative"}
    kwargs = data.get("policy_kwargs")
    if isinstance(kwargs, dict) and uav & set(kwargs):
        return "sb3_mat.uav.policy.UavPolicy"
    return policy_name(MATPolicy)


REBUILT: dict[str, Callable[[dict[str, Any], Any], Any]] = {
    "policy_class": _policy_class,
    "observation_space": lambda data, env: env.observation_space,
    "action_space": lambda data, env: env.action_space,
    "replay_buffer_class": lambda data, env: (
        PrioritizedMultiAgentReplayBuffer if data.get("prioritized", True) else MultiAgentReplayBuffer
    ),
    "train_freq": lambda data, env: TrainFreq(1, TrainFrequencyUnit.STEP),
    "lr_schedule": lambda data, env: _schedule(data, "learning_rate"),
    "actor_lr_schedule": lambda data, env: _schedule(data, "actor_learning_rate"),
    "action_noise": lambda data, env: None,  # MAT builds its default noise from noise_sigma, noise_decay, ...
    "_last_obs": lambda data, env: None,
    "_last_episode_starts": lambda data, env: None,
    "_last_original_obs": lambda data, env: None,
    "ep_info_buffer": lambda data, env: None,
    "ep_success_buffer": lambda data, env: None,
}


def read_data(path: str | Path) -> dict[str, Any]:
    """The ``data`` entry of an SB3 zip, parsed as JSON (nothing unpickled)."""
    try:
        check_zip_sizes(path)
        with zipfile.ZipFile(path) as archive:
            if archive.getinfo("data").file_size > MAX_DATA_BYTES:
                raise ValueError(f"its 'data' entry is over {MAX_DATA_BYTES} bytes (a few kB in a MAT checkpoint)")
            raw = archive.read("data")
        data = json.loads(raw)
    except (zipfile.BadZipFile, KeyError, ValueError, OSError) as err:
        raise UnsafeCheckpoint(
            f"{path} is not an SB3 checkpoint (a zip with a JSON 'data' entry; truncated or not a zip?): {err}"
        ) from None
    if not isinstance(data, dict):
        raise UnsafeCheckpoint(f"{path} is not an SB3 checkpoint: its 'data' entry is not a mapping")
    return data


def load_mat(path: str | Path, env: Any, device: str = "cpu", trusted: bool = False) -> MAT:
    """Load a MAT checkpoint for ``env`` without unpickling anything from it (``trusted=False``, the default).

    ``trusted=True`` is SB3's full ``MAT.load``, which unpickles the file's objects: only for files you trust.
    """
    model = _load(path, env, device, trusted)
    for name, tensor in model.policy.state_dict().items():
        if tensor.is_floating_point() and not bool(th.isfinite(tensor).all()):
            raise CorruptCheckpoint(
                f"{path}: its weights {name!r} hold NaN or inf (saved from a run that diverged?): allowed finite weights"
            )
    return model


def _load(path: str | Path, env: Any, device: str, trusted: bool) -> MAT:
    if trusted:
        return MAT.load(path, env=env, device=device)
    data = read_data(path)
    custom: dict[str, Any] = {}
    for key, value in data.items():
        if not (isinstance(value, dict) and ":serialized:" in value):
            continue
        if key not in REBUILT:
            raise UnsafeCheckpoint(
                f"{path}: its {key!r} entry is a pickled object that sb3_mat does not rebuild; load it with "
                "trusted=True (sb3-mat --trusted) only if you trust the file"
            )
        try:
            custom[key] = REBUILT[key](data, env)
        except UnsafeCheckpoint as err:
            raise UnsafeCheckpoint(f"{path}: {err}; load it with trusted=True only if you trust the file") from err
    return MAT.load(path, env=env, device=device, custom_objects=custom)


__all__ = ["POLICIES", "REBUILT", "CorruptCheckpoint", "UnsafeCheckpoint", "load_mat", "read_data", "register_policy"]
