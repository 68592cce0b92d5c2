"""Evaluation statistics, and team returns on any env behind :func:`sb3_mat.common.vec_env.vec_env_from_parallel`."""

from __future__ import annotations

from collections.abc import Mapping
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


def role_of(agent: str, roles: Mapping[str, str] | None = None) -> str:
    """An agent's role: ``roles[agent]`` where given, else its name up to the last ``_`` (MPE's ``adversary_0`` and
    ``agent_1``: roles ``adversary`` and ``agent``)."""
    if roles is not None and agent in roles:
        return roles[agent]
    return agent.rsplit("_", 1)[0] if "_" in agent else agent


def evaluate_parallel(
    model: Any,
    par_env: Any,
    episodes: int,
    seed: int = 0,
    deterministic: bool = True,
    roles: Mapping[str, str] | None = None,
    team: str | None = None,
) -> dict[str, Any]:
    """Fly ``model`` (anything with ``predict({agent: obs})``, as :meth:`sb3_mat.MAT.predict`) on a PettingZoo
    ``ParallelEnv`` itself, reset seeds ``seed, seed + 1, ...``: each agent's, each role's (the sum over its agents)
    and the team's episode returns, each as ``{"mean", "ci", "returns"}`` (a normal 95% interval over episodes).

    :param roles: agent -> role (default: :func:`role_of`, the name's prefix).
    :param team: the role whose agents cooperate, whose summed return is ``team`` (default: the one role, or
        the role with the most agents); other roles, as MPE's adversary, are reported apart and never added in.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
    agents = list(par_env.possible_agents)
    role = {a: role_of(a, roles) for a in agents}
    counts = {r: sum(1 for a in agents if role[a] == r) for r in dict.fromkeys(role.values())}
    team = team if team is not None else max(counts, key=lambda r: counts[r])
    if team not in counts:
        raise ValueError(f"team={team!r} is invalid: allowed one of the roles {sorted(counts)}")
    per_agent = {a: np.zeros(episodes) for a in agents}
    for episode in range(episodes):
        observations, _ = par_env.reset(seed=seed + episode)
        while par_env.agents:
            actions, _ = model.predict(observations, deterministic=deterministic)
            observations, rewards, _, _, _ = par_env.step({a: actions[a] for a in par_env.agents})
            for agent, reward in rewards.items():
                per_agent[agent][episode] += float(reward)

    def stats(values: np.ndarray) -> dict[str, Any]:
        mean, ci = mean_ci(values)
        return {"mean": mean, "ci": ci, "returns": values}

    per_role = {r: sum(per_agent[a] for a in agents if role[a] == r) for r in counts}
    return {
        "agents": {a: stats(v) for a, v in per_agent.items()},
        "roles": {r: stats(np.asarray(v)) for r, v in per_role.items()},
        "team": stats(np.asarray(per_role[team])),
        "team_role": team,
    }


__all__ = [
    "evaluate_parallel",
    "mean_ci",
    "role_of",
    "seed_interval",
    "team_returns",
]
