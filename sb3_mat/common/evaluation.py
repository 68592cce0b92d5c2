"""Evaluation statistics, and team returns on any env behind :func:`sb3_mat.common.vec_env.vec_env_from_parallel`."""

from __future__ import annotations

from typing import Any

import numpy as np


def mean_ci(values: np.ndarray) -> tuple[float, float]:
    """Mean and the half-width of a normal 95% interval of the mean."""
    values = np.asarray(values, dtype=np.float64)
    if values.size < 2:
        return float(values.mean()), 0.0
    return float(values.mean()), float(1.96 * values.std(ddof=1) / np.sqrt(values.size))


def seed_interval(values: Any) -> tuple[float, float]:
    """Mean and the half-width of a t-based 95% interval over training seeds (few samples: Student's t, not the
    normal 1.96); NaN half-width for one seed."""
    from scipy import stats

    x = np.asarray(values, dtype=np.float64)
    if x.size < 2:
        return float(x.mean()), float("nan")
    return float(x.mean()), float(stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))


def team_returns(policy: Any, venv: Any, episodes: int, deterministic: bool = True, seed: int | None = None) -> np.ndarray:
    """The team return (the sum over a copy's agents of their episode returns) of ``episodes`` episodes, (episodes,).

    For any env behind :func:`sb3_mat.envs.vec_env_from_parallel` (``venv.num_agents`` agents per copy; the
    copies run in lockstep). SB3's ``evaluate_policy`` counts each agent's episode apart instead.
    """
    if episodes < 1:
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
    m = venv.num_agents
    if seed is not None:
        venv.seed(seed)
    obs = venv.reset()
    total = np.zeros(venv.num_envs)
    out: list[float] = []
    while len(out) < episodes:
        actions, _ = policy.predict(obs, deterministic=deterministic)
        obs, rewards, dones, _ = venv.step(actions)
        total += rewards
        for copy in np.flatnonzero(np.asarray(dones).reshape(-1, m)[:, 0]):
            out.append(float(total[copy * m : (copy + 1) * m].sum()))
            total[copy * m : (copy + 1) * m] = 0.0
    return np.array(out[:episodes])


__all__ = ["mean_ci", "seed_interval", "team_returns"]
