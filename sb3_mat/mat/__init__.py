"""MAT, the algorithm (a Stable-Baselines3 ``DDPG`` subclass), its saving and its safe loading."""

from sb3_mat.mat.mat import MAT
from sb3_mat.policies.mat_policy import MATPolicy, MlpPolicy

__all__ = ["MAT", "MATPolicy", "MlpPolicy"]
