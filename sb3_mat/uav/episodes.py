"""Seeded episodes of MAT or a baseline on the UAV scenario, with the per-slot metrics of the paper's figures, and the
layouts that training never sees."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_mat.common.evaluation import mean_ci
from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig


@dataclass
class EpisodeMetrics:
    """Per-slot metrics of E episodes: f^e_t, f^u_t and the UE energy of each slot, with trajectories.

    Shapes: ``fairness_ue``, ``fairness_load``, ``energy``, ``penalties``, ``reward``, ``flight_energy`` (the UAVs'
    propulsion energy, J, summed over the UAVs), ``offloaded`` (the share of the tasks offloaded): (E, T);
    ``trajectory``: (E, T + 1, M, 2); ``served``: (E, N), S_n after the last slot.
    """

    name: str
    fairness_ue: np.ndarray
    fairness_load: np.ndarray
    energy: np.ndarray
    penalties: np.ndarray
    reward: np.ndarray
    trajectory: np.ndarray
    served: np.ndarray
    ue_positions: np.ndarray
    flight_energy: np.ndarray
    offloaded: np.ndarray

    @property
    def total_energy(self) -> np.ndarray:
        """Total UE energy of each episode, J, (E,)."""
        return self.energy.sum(axis=1)

    def cumulative_energy(self) -> np.ndarray:
        """UE energy summed up to each slot, J, (E, T) (the paper's Figs 8c-9c)."""
        return self.energy.cumsum(axis=1)

    def summary(self) -> dict[str, Any]:
        """Means and 95% intervals at the last slot, fit for JSON."""
        out: dict[str, Any] = {"episodes": int(self.energy.shape[0])}
        for key, values in (
            ("fairness_ue", self.fairness_ue[:, -1]),
            ("fairness_load", self.fairness_load[:, -1]),
            ("total_energy_j", self.total_energy),
            ("return_per_agent", self.reward.sum(axis=1)),
            ("penalties", self.penalties.sum(axis=1)),
            ("flight_energy_j", self.flight_energy.sum(axis=1)),
            ("offloaded", self.offloaded.mean(axis=1)),
        ):
            mean, half = mean_ci(values)
            out[key] = {"mean": mean, "ci95": half}
        return out


def run_episodes(
    policy: Any, config: MecConfig, episodes: int, seed: int = 0, name: str = "policy", deterministic: bool = True
) -> EpisodeMetrics:
    """Fly ``episodes`` episodes (reset seeds ``seed``, ``seed + 1``, ...) under ``policy``.

    :param policy: anything with SB3's ``predict(obs, state, episode_start, deterministic)`` on the
        VecEnv's per-agent observations: a :class:`~sb3_mat.MAT` or a baseline.
    :param config: the scenario.
    :param episodes: E.
    :param seed: the first reset seed.
    :param name: the label of the results.
    :param deterministic: passed to ``predict``.
    """
    if episodes < 1:
        raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
    env = uav_mec_v0.parallel_env(config=config)
    t, m = config.num_slots, config.num_uavs
    shape = (episodes, t)
    fe, fu, energy, penalties, reward, flight, offloaded = (np.zeros(shape) for _ in range(7))
    trajectory = np.zeros((episodes, t + 1, m, 2))
    served = np.zeros((episodes, config.num_ues))
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        agents = env.possible_agents
        state = None
        episode_start = np.ones(m, dtype=bool)
        for slot in range(t):
            stacked = np.stack([obs[a] for a in agents])
            actions, state = policy.predict(stacked, state=state, episode_start=episode_start, deterministic=deterministic)
            episode_start = np.zeros(m, dtype=bool)
            obs, rewards, _, _, infos = env.step(dict(zip(agents, actions, strict=True)))
            info = infos[agents[0]]
            fe[e, slot], fu[e, slot], energy[e, slot] = info["fairness_ue"], info["fairness_load"], info["energy"]
            penalties[e, slot] = sum(infos[a]["penalty"] > 0 for a in agents)
            reward[e, slot] = float(np.mean([rewards[a] for a in agents]))
            flight[e, slot] = sum(infos[a]["flight_energy"] for a in agents)
            offloaded[e, slot] = float((info["offload"] > 0).mean())
        trajectory[e] = np.array(env.trajectory)
        served[e] = env.served
    return EpisodeMetrics(
        name, fe, fu, energy, penalties, reward, trajectory, served, env.ue_positions.copy(), flight, offloaded
    )


# Layouts that training never sees: the reset seeds of the held-out UE layouts of a random-layout scenario
# (each seed draws one layout, then that episode's tasks). Training refuses seeds from HELDOUT_SEED_FLOOR on.
HELDOUT_LAYOUT_SEEDS: tuple[int, ...] = tuple(range(1_000_000, 1_000_020))
HELDOUT_SEED_FLOOR = 900_000
VALIDATION_SEED_OFFSET = 10_000  # reset seeds of a training run's validation episodes: its seed + this
# Layouts for choosing the knobs of what flies a trained policy (e.g. the refinement at flight time): neither the
# held-out ones nor those of training's validation episodes, so that the held-out figures stay unseen by any choice.
TUNING_LAYOUT_SEEDS: tuple[int, ...] = tuple(range(500_000, 500_040))


def layout_for_seed(config: MecConfig, seed: int) -> np.ndarray:
    """The UE positions (N, 2) that a reset with ``seed`` gives (a random layout is drawn from the reset seed)."""
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=seed)
    return env.ue_positions.copy()


def run_layouts(
    make_policy: Any, config: MecConfig, seeds: tuple[int, ...] = HELDOUT_LAYOUT_SEEDS, name: str = "policy"
) -> list[EpisodeMetrics]:
    """One episode on each layout of ``seeds`` (a random-layout ``config``): the per-layout results, in order.

    :param make_policy: ``make_policy(ue_positions)`` gives the policy for one layout (a planner built for it;
        a learned policy ignores the argument).
    """
    if config.ue_layout != "random":
        raise ValueError(f"run_layouts needs a random-layout scenario: config.ue_layout={config.ue_layout!r}")
    return [run_episodes(make_policy(layout_for_seed(config, s)), config, 1, seed=s, name=name) for s in seeds]


__all__ = [
    "HELDOUT_LAYOUT_SEEDS",
    "HELDOUT_SEED_FLOOR",
    "TUNING_LAYOUT_SEEDS",
    "VALIDATION_SEED_OFFSET",
    "EpisodeMetrics",
    "layout_for_seed",
    "random_rollout",
    "run_episodes",
    "run_layouts",
]


def random_rollout(num_uavs: int, num_ues: int, seed: int, out: Path) -> tuple[dict[str, Any], float]:
    """One episode under uniform random actions: ``out/rollout.png`` (the rendered last slot) and ``out/metrics.csv``
    (per slot: f^e, f^u, UE energy, UEs offloaded, mean reward, refused moves); returns the last row and the total
    UE energy (J)."""
    import csv

    import matplotlib.pyplot as plt

    env = uav_mec_v0.parallel_env(render_mode="rgb_array", num_uavs=num_uavs, num_ues=num_ues)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rows = []
    while env.agents:
        actions = {agent: rng.uniform(-1, 1, 2).astype(np.float32) for agent in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        info = infos[env.possible_agents[0]]
        rows.append(
            {
                "slot": env.t,
                "fairness_ue": info["fairness_ue"],
                "fairness_load": info["fairness_load"],
                "energy_j": info["energy"],
                "offloaded": int((info["offload"] > 0).sum()),
                "mean_reward": float(np.mean(list(rewards.values()))),
                "penalties": sum(i["penalty"] > 0 for i in infos.values()),
            }
        )
    out.mkdir(parents=True, exist_ok=True)
    image = env.render()
    assert image is not None
    plt.imsave(out / "rollout.png", image)
    with open(out / "metrics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return rows[-1], float(sum(r["energy_j"] for r in rows))
