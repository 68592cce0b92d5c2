"""sb3_mat: multi-agent DDPG (MAT) for multi-UAV mobile edge computing, on Stable-Baselines3 and PettingZoo."""

from sb3_mat.mat import MAT
from sb3_mat.version import __version__

__all__ = ["MAT", "__version__"]
