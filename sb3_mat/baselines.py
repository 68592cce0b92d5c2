"""Non-learned baselines: the paper's RANDOM and CIRCLE, and a GREEDY planner.

Each has an SB3-like ``predict(observation, state=None, episode_start=None, deterministic=True)``
that takes the VecEnv's per-agent observations (K * M rows, row i = agent i % M of copy i // M)
and returns ``(actions, state)``. ``state`` carries the slot index of each copy, as SB3's
recurrent policies carry theirs; ``episode_start`` (K * M flags) resets it.
Positions and served counts are read back from the observations (MODEL.md's layout).
"""

from __future__ import annotations

import numpy as np

from sb3_mat.envs.config import MecConfig


class _Baseline:
    """Shared plumbing: observation decoding, slot counters, target points to actions."""

    name = "baseline"

    def __init__(self, config: MecConfig, seed: int | None = None) -> None:
        self.config = config
        self.rng = np.random.default_rng(seed)

    def _split(self, observation: np.ndarray) -> np.ndarray:
        m = self.config.num_uavs
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[0] % m != 0:
            raise ValueError(
                f"{self.name}.predict expects the VecEnv's per-agent observations: shape {obs.shape} is not "
                f"(K * {m}, obs_dim) (row i is agent i % M of env copy i // M)"
            )
        return obs.reshape(obs.shape[0] // m, m, -1)

    def positions(self, obs: np.ndarray) -> np.ndarray:
        """UAV positions (K, M, 2) in metres from obs (K, M, obs_dim)."""
        return obs[:, :, :2] * self.config.side_length

    def served(self, obs: np.ndarray) -> np.ndarray:
        """S_n (K, N) from obs (K, M, obs_dim)."""
        m, n = self.config.num_uavs, self.config.num_ues
        return np.rint(obs[:, 0, m + 1 : m + 1 + n] * self.config.num_slots)

    def _slots(self, copies: int, state: np.ndarray | None, episode_start: np.ndarray | None) -> np.ndarray:
        slots = np.zeros(copies, dtype=np.int64) if state is None else np.asarray(state, dtype=np.int64).copy()
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(copies, -1)[:, 0]
            slots[starts] = 0
        return slots

    def to_actions(self, positions: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Actions (K * M, 2) that fly from ``positions`` toward ``targets`` (both (K, M, 2)), at most d^max."""
        delta = targets - positions
        # A hair short of the target, so that a point planned on the area's edge is not lost to rounding.
        distance = np.minimum(np.hypot(delta[..., 0], delta[..., 1]) * (1 - 1e-9), self.config.max_flight)
        alpha = np.mod(np.arctan2(delta[..., 1], delta[..., 0]), 2 * np.pi)
        actions = np.stack((alpha / np.pi - 1.0, 2.0 * distance / self.config.max_flight - 1.0), axis=-1)
        return np.clip(actions, -1.0, 1.0).reshape(-1, 2).astype(np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        raise NotImplementedError


class RandomPolicy(_Baseline):
    """RANDOM: each UAV flies a random direction in [0, 2 pi) and distance in [0, d^max].

    A draw that would leave the area is drawn again (up to ``tries`` times, then the UAV hovers),
    so the UAVs stay in the area as the paper says.
    """

    name = "RANDOM"

    def __init__(self, config: MecConfig, seed: int | None = None, tries: int = 20) -> None:
        super().__init__(config, seed)
        self.tries = tries

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self._split(observation)
        pos = self.positions(obs)
        side = self.config.side_length
        targets = pos.copy()
        pending = np.ones(pos.shape[:2], dtype=bool)
        for _ in range(self.tries):
            alpha = self.rng.uniform(0, 2 * np.pi, pos.shape[:2])
            d = self.rng.uniform(0, self.config.max_flight, pos.shape[:2])
            cand = pos + d[..., None] * np.stack((np.cos(alpha), np.sin(alpha)), axis=-1)
            ok = pending & ((cand >= 0) & (cand <= side)).all(axis=-1)
            targets[ok] = cand[ok]
            pending &= ~ok
            if not pending.any():
                break
        return self.to_actions(pos, targets), self._slots(obs.shape[0], state, episode_start) + 1


class CirclePolicy(_Baseline):
    """CIRCLE: all UAVs fly twice around the UE centroid on a circle of radius R^max within the T slots.

    The circle's point of UAV m at slot t is ``c + R^max (cos(phi_m + w t), sin(phi_m + w t))`` with
    ``w = 2 * 2 pi / T`` (two laps in T slots) and ``phi_m`` the angle of UAV m's start seen from the
    centroid ``c``, so each UAV joins the circle near where it starts and the UAVs keep the spread of
    their starts (the paper's corner starts put them about a quarter turn apart). Each slot a UAV flies
    straight toward its moving point, at most d^max: from the paper's starts it catches its point within
    6 slots and then follows the circle exactly (a chord of 2 R^max sin(w / 2) = 12.4 m < d^max), so the
    laps flown are a little under two.

    :param ue_positions: the UE positions (N, 2) whose centroid is the centre.
    """

    name = "CIRCLE"

    def __init__(self, config: MecConfig, ue_positions: np.ndarray, seed: int | None = None) -> None:
        super().__init__(config, seed)
        self.center = np.asarray(ue_positions, dtype=np.float64).mean(axis=0)
        starts = config.start_positions - self.center
        self.phase = np.arctan2(starts[:, 1], starts[:, 0])
        self.omega = 4 * np.pi / config.num_slots

    def circle_point(self, slot: np.ndarray) -> np.ndarray:
        """The circle points (K, M, 2) for slot indices ``slot`` (K,), the slot being flown (1..T)."""
        angle = self.phase[None, :] + self.omega * slot[:, None]
        return self.center + self.config.coverage_radius * np.stack((np.cos(angle), np.sin(angle)), axis=-1)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self._split(observation)
        slots = self._slots(obs.shape[0], state, episode_start) + 1
        return self.to_actions(self.positions(obs), self.circle_point(slots)), slots


class GreedyPlanner(_Baseline):
    """GREEDY: a centralized planner that knows the UE positions.

    Slot by slot it moves the UAVs in turn (uav_0 first). Each takes, among its reachable candidate
    points (hovering, and ``rings`` rings of ``directions`` points up to d^max, inside the area and at
    least R^u from the points already chosen), the one of highest score

    ``sum over UEs in range and not yet covered this slot of w_n``, with ``w_n = (1 + S_n)^-fairness``,

    so it serves the most uncovered UEs, weighted toward those served least so far (``fairness`` = 0
    counts UEs; larger values favour the rarely served). Ties are broken by a look-ahead term: the same
    weights summed over the UEs within ``R^max + d^max`` (reachable next slot), times ``lookahead``.

    :param ue_positions: the UE positions (N, 2).
    :param fairness: the exponent of the weights.
    :param lookahead: the weight of the next-slot term (small: it only breaks ties).
    :param rings: candidate distances (d^max / rings, ..., d^max).
    :param directions: candidate headings per ring.
    """

    name = "GREEDY"

    def __init__(
        self,
        config: MecConfig,
        ue_positions: np.ndarray,
        fairness: float = 2.0,
        lookahead: float = 0.05,
        rings: int = 4,
        directions: int = 24,
        seed: int | None = None,
    ) -> None:
        super().__init__(config, seed)
        if not (np.isfinite(fairness) and fairness >= 0):
            raise ValueError(f"fairness={fairness!r} is invalid: allowed a finite number >= 0")
        if rings < 1 or directions < 1:
            raise ValueError(f"rings={rings}, directions={directions} are invalid: allowed integers >= 1")
        self.ue_positions = np.asarray(ue_positions, dtype=np.float64)
        self.fairness = fairness
        self.lookahead = lookahead
        radii = config.max_flight * np.arange(1, rings + 1) / rings
        angles = 2 * np.pi * np.arange(directions) / directions
        ring = radii[:, None, None] * np.stack((np.cos(angles), np.sin(angles)), axis=-1)[None]
        self.offsets = np.concatenate((np.zeros((1, 2)), ring.reshape(-1, 2)))  # (C, 2), hover first

    def candidates(self, position: np.ndarray, taken: list[np.ndarray]) -> np.ndarray:
        """Reachable candidate points (C', 2) of a UAV at ``position``, given the points already chosen."""
        cand = position + self.offsets
        side = self.config.side_length
        ok = ((cand >= 0) & (cand <= side)).all(axis=1)
        for point in taken:
            ok &= np.hypot(*(cand - point).T) >= self.config.min_separation
        return cand[ok] if ok.any() else position[None]

    def plan(self, positions: np.ndarray, served: np.ndarray) -> np.ndarray:
        """Next points (M, 2) for one copy, from its UAV positions (M, 2) and S_n (N,)."""
        c = self.config
        weights = (1.0 + served) ** -self.fairness
        covered = np.zeros(c.num_ues, dtype=bool)
        taken: list[np.ndarray] = []
        for m in range(c.num_uavs):
            cand = self.candidates(positions[m], taken)
            dist = np.hypot(
                self.ue_positions[None, :, 0] - cand[:, None, 0], self.ue_positions[None, :, 1] - cand[:, None, 1]
            )  # (C', N)
            in_range = dist <= c.coverage_radius
            score = (in_range & ~covered) @ weights
            score = score + self.lookahead * ((dist <= c.coverage_radius + c.max_flight) & ~covered) @ weights
            best = int(np.argmax(score))
            taken.append(cand[best])
            covered |= in_range[best]
        return np.array(taken)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self._split(observation)
        pos = self.positions(obs)
        served = self.served(obs)
        targets = np.stack([self.plan(pos[k], served[k]) for k in range(obs.shape[0])])
        return self.to_actions(pos, targets), self._slots(obs.shape[0], state, episode_start) + 1


BASELINES = {"RANDOM": RandomPolicy, "CIRCLE": CirclePolicy, "GREEDY": GreedyPlanner}


def make_baseline(name: str, config: MecConfig, ue_positions: np.ndarray, seed: int | None = None) -> _Baseline:
    """A baseline by name (``RANDOM``, ``CIRCLE``, ``GREEDY``) for a scenario and its UE layout."""
    if name == "RANDOM":
        return RandomPolicy(config, seed=seed)
    if name == "CIRCLE":
        return CirclePolicy(config, ue_positions, seed=seed)
    if name == "GREEDY":
        return GreedyPlanner(config, ue_positions, seed=seed)
    raise ValueError(f"baseline {name!r} is unknown: allowed one of {sorted(BASELINES)}")


__all__ = ["BASELINES", "CirclePolicy", "GreedyPlanner", "RandomPolicy", "make_baseline"]
