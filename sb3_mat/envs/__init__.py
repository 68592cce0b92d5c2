"""The multi-UAV MEC scenario: a PettingZoo env family (``uav_mec_v0``), its system model and its SB3 adapter.

The env and its SB3 adapter are imported on first use (PEP 562): checking a :class:`MecConfig` (as the command line
does before anything else) loads neither PettingZoo nor torch."""

from __future__ import annotations

import importlib
from typing import Any

from sb3_mat.envs.config import MecConfig

_LAZY = {
    "uav_mec_v0": "sb3_mat.envs.uav_mec_v0",
    "JointMecEnv": "sb3_mat.envs.registration",
    "env_id": "sb3_mat.envs.registration",
    "scenario_config": "sb3_mat.envs.registration",
    "make_vec_env": "sb3_mat.envs.vec_env",
}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'sb3_mat.envs' has no attribute {name!r}")
    module = importlib.import_module(_LAZY[name])
    return module if name == "uav_mec_v0" else getattr(module, name)


__all__ = ["JointMecEnv", "MecConfig", "env_id", "make_vec_env", "scenario_config", "uav_mec_v0"]
