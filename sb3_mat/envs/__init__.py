"""The multi-UAV MEC scenario: a PettingZoo env family (``uav_mec_v0``), its system model and its SB3 adapter."""

from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import JointMecEnv, env_id, scenario_config
from sb3_mat.envs.vec_env import make_vec_env

__all__ = ["JointMecEnv", "MecConfig", "env_id", "make_vec_env", "scenario_config", "uav_mec_v0"]
