"""sb3_mat: multi-agent DDPG (MAT) for multi-UAV mobile edge computing."""

from sb3_mat.version import __version__

__all__ = ["__version__"]
