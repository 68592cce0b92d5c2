"""The paper's RANDOM and CIRCLE policies and the GREEDY planner (ROLLOUT, on top of it: :mod:`sb3_mat.uav.rollout`).

Each has an SB3-like ``predict(observation, state=None, episode_start=None, deterministic=True)``
that takes the VecEnv's per-agent observations (K * M rows, row i = agent i % M of copy i // M)
and returns ``(actions, state)``. ``state`` carries the slot index of each copy, as SB3's
recurrent policies carry theirs; ``episode_start`` (K * M flags) resets it.
Positions and served counts are read back from the observations (docs/MODEL.md's layout).
"""

from __future__ import annotations

import numpy as np

from sb3_mat.common.agents import AgentLayout
from sb3_mat.envs import system_model as sm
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
        return AgentLayout.of(obs.shape[0], m).by_copy(obs)

    def positions(self, obs: np.ndarray) -> np.ndarray:
        """UAV positions (K, M, 2) in metres from obs (K, M, obs_dim)."""
        return obs[:, :, :2] * self.config.side_length

    def served(self, obs: np.ndarray) -> np.ndarray:
        """S_n (K, N) from obs (K, M, obs_dim)."""
        if not self.config.obs_served:
            raise ValueError(
                f"{self.name} reads S_n from the observation: obs_served=False is invalid for it: allowed obs_served=True"
            )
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
        length = np.hypot(delta[..., 0], delta[..., 1])
        distance = np.minimum(length * (1 - 1e-9), self.config.max_flight)
        moves = delta * (distance / (np.maximum(length, 1e-300) * self.config.max_flight))[..., None]
        actions = sm.encode_moves(moves, self.config.action_encoding)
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
    :param margin: candidate points keep this far (m) inside the area.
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
        margin: float = 0.0,
    ) -> None:
        super().__init__(config, seed)
        if not (np.isfinite(fairness) and fairness >= 0):
            raise ValueError(f"fairness={fairness!r} is invalid: allowed a finite number >= 0")
        if not (np.isfinite(margin) and 0 <= 2 * margin < config.side_length):
            raise ValueError(f"margin={margin!r} is invalid: allowed a number in [0, side_length / 2)")
        if rings < 1 or directions < 1:
            raise ValueError(f"rings={rings}, directions={directions} are invalid: allowed integers >= 1")
        self.ue_positions = np.asarray(ue_positions, dtype=np.float64)
        self.fairness = fairness
        self.lookahead = lookahead
        self.margin = margin
        radii = config.max_flight * np.arange(1, rings + 1) / rings
        angles = 2 * np.pi * np.arange(directions) / directions
        ring = radii[:, None, None] * np.stack((np.cos(angles), np.sin(angles)), axis=-1)[None]
        self.offsets = np.concatenate((np.zeros((1, 2)), ring.reshape(-1, 2)))  # (C, 2), hover first
        self._mean_task = None  # finite capacity: the UEs each UAV takes, by the env's rule (sb3_mat.uav.capacity)
        if config.uav_cpu_hz is not None:
            from sb3_mat.uav.capacity import MeanTask

            self._mean_task = MeanTask(config)

    def allowed(self, cand: np.ndarray, chosen: np.ndarray) -> np.ndarray:
        """Which candidate points (..., C, 2) lie inside the area (less ``margin``) and at least R^u from
        every point already chosen this slot (..., J, 2): a mask (..., C)."""
        c = self.config
        ok = ((cand >= self.margin) & (cand <= c.side_length - self.margin)).all(axis=-1)
        for j in range(chosen.shape[-2]):
            ok &= ((cand - chosen[..., j, None, :]) ** 2).sum(axis=-1) >= c.min_separation**2
        return np.asarray(ok)

    def candidates(self, position: np.ndarray, taken: list[np.ndarray]) -> np.ndarray:
        """Reachable candidate points (C', 2) of a UAV at ``position``, given the points already chosen."""
        cand = position + self.offsets
        ok = self.allowed(cand, np.array(taken).reshape(-1, 2))
        return cand[ok] if ok.any() else position[None]

    def plan(self, positions: np.ndarray, served: np.ndarray) -> np.ndarray:
        """Next points (M, 2) for one copy, from its UAV positions (M, 2) and S_n (N,)."""
        return self.plan_batch(positions[None], served[None])[0][0]

    def plan_batch(
        self,
        positions: np.ndarray,
        served: np.ndarray,
        first: int = 0,
        taken: np.ndarray | None = None,
        covered: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One slot of GREEDY for B independent copies at once.

        :param positions: the UAV positions (B, M, 2) before the slot.
        :param served: S_n (B, N).
        :param first: the UAVs before ``first`` have already chosen their points this slot (``taken``).
        :param taken: the points (B, first, 2) chosen so far this slot.
        :param covered: the UEs (B, N) they cover.
        :return: the next points (B, M, 2) and the UEs covered (B, N).
        """
        c = self.config
        b = positions.shape[0]
        weights = (1.0 + served) ** -self.fairness  # (B, N)
        points = positions.copy()
        if first > 0:
            assert taken is not None and covered is not None
            points[:, :first] = taken
        covered = np.zeros((b, c.num_ues), dtype=bool) if covered is None else covered.copy()
        for m in range(first, c.num_uavs):
            points[:, m], reached = self.choose(positions[:, m], np.where(covered, 0.0, weights), points[:, :m], m)
            covered |= reached
        return points, covered

    def choose(
        self, position: np.ndarray, open_weights: np.ndarray, chosen: np.ndarray, m: int = 0
    ) -> tuple[np.ndarray, np.ndarray]:
        """UAV m's step of GREEDY for B copies: from ``position`` (B, 2), the candidate point of highest score
        under the UE weights ``open_weights`` (B, N; 0 for a UE covered already), at least R^u from the points
        ``chosen`` (B, J, 2) (none allowed: hover). Returns the points (B, 2) and the UEs they cover (B, N): under
        finite capacity, the open UEs in range that the UAV takes (:meth:`sb3_mat.uav.capacity.MeanTask.taken`)."""
        c = self.config
        cand = position[:, None, :] + self.offsets[None]  # (B, C, 2)
        ok = self.allowed(cand, chosen)
        ok[:, 0] |= ~ok.any(axis=1)  # nowhere to go: hover
        delta = self.ue_positions[None, None, :, :] - cand[:, :, None, :]
        dist2 = (delta * delta).sum(axis=-1)  # (B, C, N)
        in_range = dist2 <= c.coverage_radius**2
        if self._mean_task is not None:
            in_range = self._mean_task.taken(dist2, open_weights[:, None, :] > 0, m)
        reach2 = (c.coverage_radius + c.max_flight) ** 2
        weights = open_weights[:, None, :]
        score = (in_range * weights).sum(axis=-1) + self.lookahead * ((dist2 <= reach2) * weights).sum(axis=-1)
        best = np.where(ok, score, -np.inf).argmax(axis=1)
        rows = np.arange(len(position))
        return cand[rows, best], in_range[rows, best]

    def next_points(self, positions: np.ndarray, served: np.ndarray, slots_flown: int) -> np.ndarray:
        """The points (M, 2) to fly to next, from the UAV positions (M, 2), S_n (N,) and the slots flown so far."""
        return self.plan(positions, served)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self._split(observation)
        pos = self.positions(obs)
        targets, _ = self.plan_batch(pos, self.served(obs))
        return self.to_actions(pos, targets), self._slots(obs.shape[0], state, episode_start) + 1
