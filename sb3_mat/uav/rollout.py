"""The ROLLOUT planner: GREEDY's candidate moves scored by flying the rest of the episode (:mod:`sb3_mat.uav.planners`)."""

from __future__ import annotations

import numpy as np
from scipy import special
from tqdm.auto import tqdm

from sb3_mat.envs import system_model as sm
from sb3_mat.envs.config import MecConfig
from sb3_mat.uav.planners import GreedyPlanner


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
        if position_noise > 0 and self._mean_task is not None:
            raise ValueError(f"position_noise={position_noise!r} is invalid with uav_cpu_hz: allowed 0 (not modelled)")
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
        if self._mean_task is not None:  # finite capacity: the scenario's offloading rule (sb3_mat.uav.capacity)
            return self._mean_task.outcome(dist2)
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
