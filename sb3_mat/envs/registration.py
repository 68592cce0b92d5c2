"""Scenario ids (``UavMec-M3-v0``, ``UavMec-M4-v0``, ...), registered with gymnasium.

An id names a scenario: the paper's defaults with ``M`` UAVs. ``gymnasium.make(id)`` gives the
centralized single-agent view :class:`JointMecEnv` (joint observation and action, mean reward),
for single-agent tools; MAT trains on :func:`sb3_mat.envs.make_vec_env`, the per-agent VecEnv.
"""

from __future__ import annotations

import re
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig

ENV_ID = re.compile(r"^UavMec-M(\d+)(-random)?-v0$")
REGISTERED_UAV_COUNTS = tuple(range(1, 9))  # what the scenario ids name (a MecConfig takes any M)


def env_id(num_uavs: int, random_layout: bool = False) -> str:
    """The scenario id of the paper's setting with ``num_uavs`` UAVs (``-random``: a new UE layout every reset)."""
    return f"UavMec-M{num_uavs}{'-random' if random_layout else ''}-v0"


def layout_of(config: MecConfig) -> np.ndarray:
    """The UE positions (N, 2) of a scenario's layout (its fixed layout; for ``"random"``, that of reset seed 0)."""
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=0)
    return env.ue_positions.copy()


def scenario_config(env_id: str, **overrides: Any) -> MecConfig:
    """The :class:`MecConfig` an id names, with ``overrides`` applied.

    ``UavMec-M<M>-v0`` is the paper's scenario with M UAVs (the fixed layout of ``layout_seed`` 0);
    ``UavMec-M<M>-random-v0`` draws a new UE layout at every reset from the env's seeded RNG.
    """
    match = ENV_ID.match(env_id)
    if match is None:
        raise ValueError(
            f"env id {env_id!r} is unknown: allowed 'UavMec-M<M>-v0' or 'UavMec-M<M>-random-v0', e.g. 'UavMec-M3-v0'"
        )
    m = int(match.group(1))
    if m not in REGISTERED_UAV_COUNTS:
        raise ValueError(
            f"env id {env_id!r} names M={m} UAVs: allowed M in {REGISTERED_UAV_COUNTS[0]}..{REGISTERED_UAV_COUNTS[-1]} "
            "(larger scenarios: build a MecConfig(num_uavs=...) yourself and mind the memory of its critics)"
        )
    layout = {"ue_layout": "random"} if match.group(2) else {}
    return MecConfig.from_kwargs(**{"num_uavs": m, **layout, **overrides})


class JointMecEnv(gymnasium.Env):
    """All M UAVs as one gymnasium agent: observation ``s_t`` (all observations), action all M actions, reward the mean."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **config: Any) -> None:
        self.par_env = uav_mec_v0.parallel_env(render_mode=render_mode, **config)
        self.render_mode = render_mode
        m = self.par_env.config.num_uavs
        self.observation_space = self.par_env.state_space
        self.action_space = spaces.Box(-1.0, 1.0, (2 * m,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self.par_env.reset(seed=seed, options=options)
        return self.par_env.state(), {}

    def step(self, action):
        agents = self.par_env.possible_agents
        action = np.asarray(action, np.float32).reshape(len(agents), 2)
        _, rewards, _, truncations, infos = self.par_env.step(dict(zip(agents, action, strict=True)))
        info = dict(infos[agents[0]])
        info.pop("penalty")
        info.pop("position")
        info.pop("flight_energy")
        return self.par_env.state(), float(np.mean(list(rewards.values()))), False, truncations[agents[0]], info

    def render(self):
        return self.par_env.render()


def register_scenarios() -> None:
    """Register ``UavMec-M<M>-v0`` and ``UavMec-M<M>-random-v0`` for M in 1..8 (idempotent)."""
    for m in REGISTERED_UAV_COUNTS:
        for random_layout in (False, True):
            name = env_id(m, random_layout)
            if name not in gymnasium.registry:
                gymnasium.register(
                    id=name,
                    entry_point="sb3_mat.envs.registration:JointMecEnv",
                    kwargs={"num_uavs": m, "ue_layout": "random" if random_layout else "fixed"},
                    max_episode_steps=None,
                )


register_scenarios()

__all__ = ["ENV_ID", "JointMecEnv", "env_id", "layout_of", "register_scenarios", "scenario_config"]
