"""Hyperparameter presets of MAT and the registered scenarios.

``paper`` is the paper's Section IV / Table III exactly; ``fast`` is this project's default for
training on a CPU (see the README for how it was chosen and what each change measured).
"""

from __future__ import annotations

import copy
from typing import Any

PAPER_EPISODES = 3000  # e^max

# The paper: hidden [400, 300, 200, 200] for actor and critic, actor lr 3e-5, critic lr 1e-4,
# Adam, gamma 0.95, batch 256, tau 0.01, buffer 1e5, PER (0.6, 0.4, 0.001), N(0, 1) noise
# decaying by 0.9995, one env, one update per slot.
PAPER: dict[str, Any] = {
    "num_envs": 1,
    "learning_rate": 1e-4,
    "actor_learning_rate": 3e-5,
    "buffer_size": 100_000,
    "batch_size": 256,
    "tau": 0.01,
    "gamma": 0.95,
    "learning_starts": 256,
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_sigma": 1.0,
    "noise_decay": 0.9995,
    "noise_decay_unit": "step",
    "prioritized": True,
    "replay_buffer_kwargs": {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3},
    "policy_kwargs": {"net_arch": [400, 300, 200, 200]},
}

# This project's default: 4 env copies (the paper's 3000 episodes are 15,000 VecEnv steps and as
# many updates), [256, 256] networks, the usual DDPG learning rates, rewards scaled into O(1) in the
# replay, and less exploration noise (sigma 0.5, x 0.999 per step). It is what measured best among
# the variants tried (README, "Training"), not a tuned optimum.
FAST: dict[str, Any] = {
    "num_envs": 4,
    "learning_rate": 1e-3,
    "actor_learning_rate": 1e-3,
    "buffer_size": 100_000,
    "batch_size": 256,
    "tau": 0.01,
    "gamma": 0.95,
    "learning_starts": 2000,
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_sigma": 0.5,
    "noise_decay": 0.999,
    "noise_decay_unit": "step",
    "prioritized": True,
    "replay_buffer_kwargs": {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3, "reward_scale": 0.01},
    "policy_kwargs": {"net_arch": [256, 256]},
}

PRESETS: dict[str, dict[str, Any]] = {"paper": PAPER, "fast": FAST}
DEFAULT_PRESET = "fast"


def preset(name: str) -> dict[str, Any]:
    """A deep copy of preset ``name``: ``num_envs`` for :func:`~sb3_mat.envs.make_vec_env`, the rest for ``MAT``."""
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is unknown: allowed one of {sorted(PRESETS)}")
    return copy.deepcopy(PRESETS[name])


def paper_kwargs() -> dict[str, Any]:
    """MAT's keyword arguments of the paper preset (without ``num_envs``)."""
    kwargs = preset("paper")
    kwargs.pop("num_envs")
    return kwargs


def total_timesteps(episodes: int, num_uavs: int, num_slots: int = 20) -> int:
    """SB3 timesteps for ``episodes`` episodes over all env copies: one episode is T slots of M sub-envs."""
    return episodes * num_slots * num_uavs


__all__ = ["DEFAULT_PRESET", "FAST", "PAPER", "PAPER_EPISODES", "PRESETS", "paper_kwargs", "preset", "total_timesteps"]
