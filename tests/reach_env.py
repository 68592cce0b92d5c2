"""A tiny cooperative PettingZoo env for learning tests: two agents must each reach their own target."""

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

TARGETS = np.array([[0.5, 0.5], [-0.5, -0.5]], dtype=np.float32)


class ReachEnv(ParallelEnv):
    """Agent m starts uniformly in [-1, 1]^2 and moves 0.25 * a per step; both share the reward
    ``-(|p_0 - t_0| + |p_1 - t_1|) / 2``. Observation: own position, own target. 10 steps."""

    metadata = {"name": "reach_v0", "render_modes": []}

    def __init__(self, horizon: int = 10):
        self.possible_agents = ["a_0", "a_1"]
        self.agents = []
        self.horizon = horizon
        self.render_mode = None
        self._obs_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._rng = np.random.default_rng()

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    def _obs(self):
        return {a: np.concatenate((self.pos[i], TARGETS[i])).astype(np.float32) for i, a in enumerate(self.agents)}

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.agents = self.possible_agents[:]
        self.pos = self._rng.uniform(-1, 1, (2, 2)).astype(np.float32)
        self.t = 0
        return self._obs(), {a: {} for a in self.agents}

    def step(self, actions):
        a = np.clip(np.array([actions[x] for x in self.agents]), -1, 1)
        self.pos = np.clip(self.pos + 0.25 * a, -1, 1).astype(np.float32)
        self.t += 1
        reward = -float(np.linalg.norm(self.pos - TARGETS, axis=1).mean())
        done = self.t >= self.horizon
        obs = self._obs()
        agents = self.agents
        if done:
            self.agents = []
        return (
            obs,
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, done),
            {x: {} for x in agents},
        )
