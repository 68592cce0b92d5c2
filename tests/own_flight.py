"""A policy flown by the tests' own loop over the PettingZoo env, with f^e at T from Jain's formula written out: the
independent figure that the held-out and sweep tests compare the package's scoring with."""

from __future__ import annotations

import numpy as np

from sb3_mat.envs import MecConfig, uav_mec_v0


def own_fairness(policy, config: MecConfig, seed: int) -> float:
    """One deterministic episode from ``reset(seed=seed)``: ``(sum S_n)^2 / (N sum S_n^2)`` after the last slot, S_n
    the slots in which UE n offloaded (counted here from each step's ``offload``)."""
    env = uav_mec_v0.parallel_env(config=config)
    obs, _ = env.reset(seed=seed)
    served = np.zeros(config.num_ues)
    start = np.ones(config.num_uavs, bool)
    for _ in range(config.num_slots):
        actions, _ = policy.predict(np.stack([obs[a] for a in env.possible_agents]), episode_start=start, deterministic=True)
        start = np.zeros(config.num_uavs, bool)
        obs, _, _, _, infos = env.step(dict(zip(env.possible_agents, actions, strict=True)))
        served += infos["uav_0"]["offload"] > 0
    return float(served.sum() ** 2 / (config.num_ues * (served**2).sum())) if served.any() else 0.0
