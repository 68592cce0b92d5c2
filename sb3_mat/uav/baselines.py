"""Non-learned baselines: the paper's RANDOM and CIRCLE, a GREEDY planner and a ROLLOUT planner on top of it.

Each has an SB3-like ``predict(observation, state=None, episode_start=None, deterministic=True)``
that takes the VecEnv's per-agent observations (K * M rows, row i = agent i % M of copy i // M)
and returns ``(actions, state)``. ``state`` carries the slot index of each copy, as SB3's
recurrent policies carry theirs; ``episode_start`` (K * M flags) resets it.
Positions and served counts are read back from the observations (docs/MODEL.md's layout).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import special
from tqdm.auto import tqdm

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
            points[:, m], reached = self.choose(positions[:, m], np.where(covered, 0.0, weights), points[:, :m])
            covered |= reached
        return points, covered

    def choose(self, position: np.ndarray, open_weights: np.ndarray, chosen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One UAV's step of GREEDY for B copies: from ``position`` (B, 2), the candidate point of highest score
        under the UE weights ``open_weights`` (B, N; 0 for a UE covered already), at least R^u from the points
        ``chosen`` (B, J, 2) (none allowed: hover). Returns the points (B, 2) and the UEs they cover (B, N)."""
        c = self.config
        cand = position[:, None, :] + self.offsets[None]  # (B, C, 2)
        ok = self.allowed(cand, chosen)
        ok[:, 0] |= ~ok.any(axis=1)  # nowhere to go: hover
        delta = self.ue_positions[None, None, :, :] - cand[:, :, None, :]
        dist2 = (delta * delta).sum(axis=-1)  # (B, C, N)
        in_range = dist2 <= c.coverage_radius**2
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


class RolloutPlanner(GreedyPlanner):
    """ROLLOUT: multiagent rollout (Bertsekas, 2020) with GREEDY as its base policy; centralized, open loop.

    It plans the whole episode once, from the UAVs' starts over the known UE layout. Slot by slot, and
    within a slot UAV by UAV, each candidate point of the UAV (GREEDY's candidate set) is scored by
    completing the episode with GREEDY from there (the later UAVs of this slot, then every later slot)
    and evaluating the objective on the completed episode; the UAV takes the best and the next one is
    planned. Since GREEDY's own choice is always a candidate, the plan scores at least as well as GREEDY
    (the rollout's cost improvement property).

    The objective is the paper's reward (eq. 26) on the episode's outcome, with its terms weighted:
    ``(f^e_T)^fairness_weight f^u_T / E^energy_weight``, ``E`` the UEs' expected energy over all ``T``
    slots (each task at its mean size and cycles; coverage and the offloading decision exactly as in the
    env). With both weights 1 it is the reward's own balance; ``fairness_weight`` 2 (the default) prefers
    fairness and beats GREEDY on f^e; a larger ``energy_weight`` trades f^e for UE energy (README,
    "The baselines").

    ``predict`` flies each UAV toward its planned point of the slot (at most d^max), so a UAV knocked
    off the plan heads back to it. Planning takes about a minute for the paper scenario (M = 4).

    :param ue_positions: the UE positions (N, 2).
    :param fairness_weight: the exponent of f^e_T in the objective.
    :param energy_weight: the exponent of the energy in the objective.
    :param fairness: GREEDY's weight exponent in the base policy.
    :param lookahead: GREEDY's next-slot weight in the base policy.
    :param rings: candidate distances.
    :param directions: candidate headings per ring.
    :param margin: the planned points keep this far (m) inside the area, so that an imitator's small
        errors do not fly it out (and into the penalty).
    :param position_noise: plan for UAVs that miss their points by ``N(0, position_noise^2)`` (m) on
        each axis, as an imitator does: a UE at horizontal distance ``d`` from a point counts as served
        with probability ``Phi((R^max - d) / position_noise)`` in the objective (S_n, C_m and the energy
        become expectations), so the plan keeps UEs off the edge of coverage. 0 (the default): exact
        coverage.
    """

    name = "ROLLOUT"

    def __init__(
        self,
        config: MecConfig,
        ue_positions: np.ndarray,
        fairness_weight: float = 2.0,
        fairness: float = 2.0,
        lookahead: float = 0.05,
        rings: int = 4,
        directions: int = 24,
        margin: float = 2.0,
        energy_weight: float = 1.0,
        position_noise: float = 0.0,
        seed: int | None = None,
    ) -> None:
        super().__init__(config, ue_positions, fairness, lookahead, rings, directions, seed, margin)
        for field, value in (("fairness_weight", fairness_weight), ("energy_weight", energy_weight)):
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{field}={value!r} is invalid: allowed a finite number >= 0")
        if not (np.isfinite(position_noise) and position_noise >= 0):
            raise ValueError(f"position_noise={position_noise!r} is invalid: allowed a finite number >= 0 (m)")
        self.fairness_weight = fairness_weight
        self.energy_weight = energy_weight
        self.position_noise = float(position_noise)
        c = config
        self._rho = sm.snr_coefficient(c.g0, c.G0, c.noise_dbm)
        self._mean_bits = 1000.0 * float(np.mean(c.task_kbits))  # E[D_n]
        mean_cycles = self._mean_bits * float(np.mean(c.cycles_per_bit))  # E[F_n] = E[D_n] E[F_n / D_n]
        _, local_energy = sm.local_execution(np.array(mean_cycles), c.ue_cpu_hz, c.energy_coeff, c.energy_exponent)
        self._local_energy = float(local_energy)
        self._waypoints: np.ndarray | None = None

    def _offload_energy(self, dist2: np.ndarray) -> np.ndarray:
        """``E^Tr = P E[D] / r`` of a mean task offloaded over horizontal squared distances ``dist2``."""
        c = self.config
        rate = sm.uplink_rate(np.sqrt(dist2), c.bandwidth, c.tx_power, self._rho, c.altitude)
        return c.tx_power * self._mean_bits / rate

    def slot_outcome(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For UAV points (B, M, 2): the UEs served (B, N), the load counts (B, M) and the expected energy (B,).

        Each UE takes its option of least expected energy (eq. 31): the nearest UAV in range, else local.
        With ``position_noise`` the served UEs are probabilities (B, N) and the rest expectations.
        """
        c = self.config
        delta = self.ue_positions[None, None, :, :] - points[:, :, None, :]
        dist2 = (delta * delta).sum(axis=-1)  # (B, M, N)
        if self.position_noise > 0:
            return self._noisy_outcome(dist2)
        dist2 = np.where(dist2 <= c.coverage_radius**2, dist2, np.inf)
        nearest = dist2.argmin(axis=1)  # (B, N)
        best2 = np.take_along_axis(dist2, nearest[:, None, :], axis=1)[:, 0]
        served = np.isfinite(best2)
        offload = self._offload_energy(np.where(served, best2, 0.0))
        energy = np.where(served & (offload < self._local_energy), offload, self._local_energy).sum(axis=-1)
        load = np.stack([(served & (nearest == m)).sum(axis=-1) for m in range(c.num_uavs)], axis=-1)
        return served, load, energy

    def _noisy_outcome(self, dist2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`slot_outcome` in expectation over the UAVs' position errors (``position_noise``)."""
        c = self.config
        dist = np.sqrt(dist2)
        in_range = special.ndtr((c.coverage_radius - dist) / self.position_noise)  # P(served by m), (B, M, N)
        served = 1.0 - np.prod(1.0 - in_range, axis=1)  # P(served by any)
        nearest = dist2.argmin(axis=1)  # offloads to the nearest, in range
        offload = self._offload_energy(np.take_along_axis(dist2, nearest[:, None, :], axis=1)[:, 0])
        energy = (served * np.minimum(offload, self._local_energy) + (1.0 - served) * self._local_energy).sum(axis=-1)
        load = np.stack([(served * (nearest == m)).sum(axis=-1) for m in range(c.num_uavs)], axis=-1)
        return served, load, energy

    def objective(self, served: np.ndarray, load: np.ndarray, energy: np.ndarray) -> np.ndarray:
        """``(f^e)^w f^u / E^k`` from S_n (B, N), C_m (B, M) and the energy so far (B,)."""
        return sm.jain_index(served) ** self.fairness_weight * sm.jain_index(load) / energy**self.energy_weight

    def _advance(self, points, served, load, energy) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The state (positions, S_n, C_m, energy so far) after the UAVs fly to ``points`` (B, M, 2)."""
        now, count, spent = self.slot_outcome(points)
        return points, served + now, load + count, energy + spent

    def _complete(self, positions, served, load, energy, slot, first, taken, covered) -> np.ndarray:
        """The objective (B,) after finishing slot ``slot`` from UAV ``first`` on, then every later slot, with GREEDY."""
        for _ in range(slot, self.config.num_slots):
            points, _ = self.plan_batch(positions, served, first, taken, covered)
            first, taken, covered = 0, None, None  # later slots start afresh
            positions, served, load, energy = self._advance(points, served, load, energy)
        return self.objective(served, load, energy)

    def waypoints(self) -> np.ndarray:
        """The planned positions (T + 1, M, 2), the starts first (planned once per scenario and setting, then cached)."""
        if self._waypoints is None:
            key = (
                self.config, self.ue_positions.tobytes(), self.fairness_weight, self.energy_weight, self.fairness,
                self.lookahead, self.offsets.tobytes(), self.margin, self.position_noise,
            )  # fmt: skip
            if key not in _PLANS:
                _PLANS[key] = self._plan_episode()
            self._waypoints = _PLANS[key]
        return self._waypoints

    def _plan_episode(self) -> np.ndarray:
        c = self.config
        state = (c.start_positions[None].copy(), np.zeros((1, c.num_ues)), np.zeros((1, c.num_uavs)), np.zeros(1))
        path = [state[0][0]]
        # 30-55 s at the paper's size: a bar on a terminal (tqdm's disable=None: silent when stderr is not a TTY)
        for t in tqdm(range(c.num_slots), desc=f"{self.name} planning", unit="slot", leave=False, disable=None):
            points = state[0].copy()
            for m in range(c.num_uavs):
                cand = self.candidates(state[0][0, m], list(points[0, :m]))
                trial = np.repeat(points[:, : m + 1], len(cand), axis=0)  # the points chosen so far, then each candidate
                trial[:, m] = cand
                served_now, _, _ = self.slot_outcome(trial)
                covered = served_now > 0.5  # what GREEDY, finishing the slot, counts as covered
                positions, served, load, energy = (np.repeat(x, len(cand), axis=0) for x in state)
                value = self._complete(positions, served, load, energy, t, m + 1, trial, covered)
                points[0, m] = cand[int(np.argmax(value))]
            state = self._advance(points, *state[1:])
            path.append(state[0][0])
        return np.array(path)

    def next_points(self, positions: np.ndarray, served: np.ndarray, slots_flown: int) -> np.ndarray:
        """The planned points (M, 2) of the next slot (the plan is open loop: positions and S_n are not read)."""
        return self.waypoints()[min(slots_flown + 1, self.config.num_slots)]

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = self._split(observation)
        slots = self._slots(obs.shape[0], state, episode_start) + 1  # the slot being flown, 1..T
        targets = self.waypoints()[np.minimum(slots, self.config.num_slots)]
        return self.to_actions(self.positions(obs), targets), slots


_PLANS: dict[tuple, np.ndarray] = {}  # ROLLOUT's plans, deterministic in their key: planned once per process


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
