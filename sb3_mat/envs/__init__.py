"""Environments: the multi-UAV MEC scenario (PettingZoo) and its SB3 adapter (SuperSuit)."""

from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import JointMecEnv, env_id, scenario_config
from sb3_mat.envs.vec_env import MecVecEnv, make_vec_env, vec_env_from_parallel

__all__ = [
    "JointMecEnv",
    "MecConfig",
    "MecVecEnv",
    "env_id",
    "make_vec_env",
    "scenario_config",
    "uav_mec_v0",
    "vec_env_from_parallel",
]
