"""``uav_mec_v0`` as MAT's VecEnv (:func:`sb3_mat.common.vec_env.vec_env_from_parallel`, through SuperSuit)."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.vec_env import VecMonitor

from sb3_mat.common.vec_env import vec_env_from_parallel
from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig

# what VecMonitor records of each episode's end in the run's monitor CSV (the training curves of the report)
MONITOR_KEYS = ("fairness_ue", "fairness_load")


def make_vec_env(
    num_envs: int = 1,
    seed: int | None = None,
    horizon: str = "terminal",
    monitor_file: str | None = None,
    config: MecConfig | None = None,
    **fields: Any,
) -> VecMonitor:
    """``num_envs`` copies of ``uav_mec_v0`` as one SB3 ``VecEnv`` of ``num_envs * M`` sub-envs.

    Sub-env ``i`` is agent ``i % M`` of copy ``i // M``. The result is wrapped in SB3's ``VecMonitor`` (per-agent
    episode returns and f^e, f^u at each episode's end; ``monitor_file`` for rl-zoo3's CSVs).

    :param num_envs: the number of env copies (>= 1).
    :param seed: the seed of the first reset (copy ``k`` gets ``seed + k``); ``None`` draws one.
    :param horizon: ``"terminal"`` (default): the paper's objective (problem P1) is a finite sum over the ``T`` slots,
        so the last slot ends the problem and nothing is bootstrapped past it; or ``"truncated"``.
    :param monitor_file: where ``VecMonitor`` writes its CSV, or ``None``.
    :param config: the scenario; or give its fields as keywords.
    """
    config = MecConfig.resolve(config, **fields)
    return vec_env_from_parallel(
        uav_mec_v0.parallel_env(config=config), num_envs, seed=seed, horizon=horizon, monitor_file=monitor_file,
        info_keywords=MONITOR_KEYS,
    )  # fmt: skip


__all__ = ["MONITOR_KEYS", "make_vec_env"]
