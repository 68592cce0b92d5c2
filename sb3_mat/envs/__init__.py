"""The multi-UAV MEC scenario: a PettingZoo env family (``uav_mec_v0``), its system model and its SB3 adapter.

Importing it registers the gymnasium ids (``UavMec-M3-v0``, ...); the SB3 adapter (:func:`make_vec_env`, which
loads torch) is imported on first use (PEP 562), so that the command line checks its arguments in well under a
second."""

from __future__ import annotations

from typing import Any

from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import JointMecEnv, env_id, scenario_config


def __getattr__(name: str) -> Any:
    if name == "make_vec_env":
        from sb3_mat.envs.vec_env import make_vec_env

        return make_vec_env
    raise AttributeError(f"module 'sb3_mat.envs' has no attribute {name!r}")


__all__ = ["JointMecEnv", "MecConfig", "env_id", "make_vec_env", "scenario_config", "uav_mec_v0"]
