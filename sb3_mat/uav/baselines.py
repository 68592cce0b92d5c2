"""Non-learned baselines: the paper's RANDOM and CIRCLE, a GREEDY planner and a ROLLOUT planner on top of it, by name
(:data:`BASELINES`, :func:`make_baseline`), and GREEDY planned for each layout of a random-layout env.

Each has an SB3-like ``predict(observation, state=None, episode_start=None, deterministic=True)``
that takes the VecEnv's per-agent observations (K * M rows, row i = agent i % M of copy i // M)
and returns ``(actions, state)``. ``state`` carries the slot index of each copy, as SB3's
recurrent policies carry theirs; ``episode_start`` (K * M flags) resets it.
Positions and served counts are read back from the observations (docs/MODEL.md's layout).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_mat.envs.config import MecConfig
from sb3_mat.uav.planners import CirclePolicy, GreedyPlanner, RandomPolicy, _Baseline
from sb3_mat.uav.rollout import RolloutPlanner


class PlannerPerLayout:
    """A layout planner (GREEDY or ROLLOUT) for each env copy's own UE layout, reading the state from the env.

    For random-layout scenarios, where each reset draws new UE positions: each call reads every copy's UE
    positions, UAV positions, S_n and slots flown from ``env`` (:func:`sb3_mat.envs.make_vec_env`'s VecEnv,
    through ``get_attr``), builds the planner of that layout when the layout is new (ROLLOUT then plans it:
    30-55 s), and flies each copy toward its planner's next points. The observation is only checked against
    the env (the UAV positions must match), so the planner works with any view of the scenario, including one
    without the S_n block (``obs_served=False``). It has SB3's ``predict`` signature, like the baselines.

    :param name: ``"GREEDY"`` or ``"ROLLOUT"``.
    :param env: the VecEnv whose copies are flown.
    :param seed: the planners' seed.
    :param kwargs: the planner's keyword arguments (``fairness``, ``position_noise``, ...).
    """

    PLANNERS = ("GREEDY", "ROLLOUT")

    def __init__(self, name: str, env: Any, seed: int | None = None, **kwargs: Any) -> None:
        if name not in self.PLANNERS:
            raise ValueError(f"planner {name!r} cannot plan per layout: allowed one of {self.PLANNERS}")
        self.name = name
        self.env = env
        self.seed = seed
        self.kwargs = kwargs
        self.config: MecConfig = env.get_attr("config", indices=0)[0]
        self._planners: dict[int, tuple[bytes, GreedyPlanner]] = {}  # copy -> (its layout, its planner)

    def _planner(self, copy: int, ue_positions: np.ndarray) -> GreedyPlanner:
        key = ue_positions.tobytes()
        if copy not in self._planners or self._planners[copy][0] != key:
            planner = BASELINES[self.name](self.config, ue_positions, seed=self.seed, **self.kwargs)
            self._planners[copy] = (key, planner)
        return self._planners[copy][1]

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        m = self.config.num_uavs
        copies = range(0, self.env.num_envs, m)  # one sub-env per copy: the M agents of a copy share its env
        layouts, positions, served, flown = (
            self.env.get_attr(attr, indices=copies) for attr in ("ue_positions", "positions", "served", "t")
        )
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape[0] != self.env.num_envs or not np.allclose(
            obs[:, :2].reshape(len(copies), m, 2) * self.config.side_length, np.stack(positions), atol=1e-3
        ):
            raise ValueError(
                f"{self.name} per layout: the observations (shape {obs.shape}) are not the current state of the env's "
                f"{len(positions)} copies: pass the observations of the env it was built with"
            )
        planners = [self._planner(k, layout) for k, layout in enumerate(layouts)]
        targets = np.stack([p.next_points(positions[k], served[k], int(flown[k])) for k, p in enumerate(planners)])
        return planners[0].to_actions(np.stack(positions), targets), state


BASELINES = {"RANDOM": RandomPolicy, "CIRCLE": CirclePolicy, "GREEDY": GreedyPlanner, "ROLLOUT": RolloutPlanner}


def make_baseline(name: str, config: MecConfig, ue_positions: np.ndarray, seed: int | None = None, **kwargs: Any) -> _Baseline:
    """A baseline by name (``RANDOM``, ``CIRCLE``, ``GREEDY``, ``ROLLOUT``) for a scenario and its UE layout;
    ``kwargs`` go to its constructor (e.g. ROLLOUT's ``position_noise``). RANDOM takes no layout."""
    if name not in BASELINES:
        raise ValueError(f"baseline {name!r} is unknown: allowed one of {sorted(BASELINES)}")
    cls = BASELINES[name]
    if cls is RandomPolicy:
        return RandomPolicy(config, seed=seed, **kwargs)
    return cls(config, ue_positions, seed=seed, **kwargs)


__all__ = ["BASELINES", "CirclePolicy", "GreedyPlanner", "PlannerPerLayout", "RandomPolicy", "RolloutPlanner", "make_baseline"]
