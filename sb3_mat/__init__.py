"""sb3_mat: multi-agent DDPG (MAT) for multi-UAV mobile edge computing, on Stable-Baselines3 and PettingZoo."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from sb3_mat.version import __version__

if TYPE_CHECKING:
    from sb3_mat.mat import MAT


def pretrained_path() -> Path:
    """The folder of the shipped checkpoints (package data: it is installed with the package), in rl-zoo3's layout:
    ``mat/`` (from demonstrations), ``rl/mat/`` (RL alone) and ``any/mat/`` (RL alone on random layouts).
    ``sb3-mat pretrained --path`` prints it."""
    return Path(__file__).resolve().parent / "pretrained"


def __getattr__(name: str) -> Any:
    """``sb3_mat.MAT`` is imported on first use (PEP 562), so that importing the package, and ``sb3-mat --help``,
    do not load torch."""
    if name == "MAT":
        from sb3_mat.mat import MAT

        return MAT
    raise AttributeError(f"module 'sb3_mat' has no attribute {name!r}")


__all__ = ["MAT", "__version__", "pretrained_path"]
