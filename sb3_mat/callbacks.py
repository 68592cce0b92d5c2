"""The paper's metrics in the training logs, as an SB3 callback (the algorithm itself knows no env)."""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_mat.envs.config import MecConfig


class PaperMetricsCallback(BaseCallback):
    """Logs, over the last ``window`` finished episodes of the UAV env's copies, the paper's metrics at T:
    ``rollout/fairness_ue`` (f^e), ``rollout/fairness_load`` (f^u) and ``rollout/ue_energy`` (the UE energy of the
    episode, J), from the env's ``info`` keys ``fairness_ue``, ``fairness_load`` and ``energy``. An env without
    those keys logs nothing. They appear in SB3's logs (progress.csv, TensorBoard) at each ``log_interval``.

    :param window: episodes averaged (SB3's ``stats_window_size`` is 100).
    """

    def __init__(self, window: int = 100, verbose: int = 0) -> None:
        super().__init__(verbose)
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"window={window!r} is invalid: allowed an integer >= 1")
        self.window = window
        self.episodes: deque[tuple[float, float, float]] = deque(maxlen=window)

    def _on_training_start(self) -> None:
        self._energy = np.zeros(self.model.agent_layout.num_copies)  # type: ignore[attr-defined]

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], self.locals["dones"]
        layout = self.model.agent_layout  # type: ignore[attr-defined]
        for copy, first in enumerate(layout.first_agents()):  # agent 0 of each copy reports the copy's slot
            info = infos[first]
            if "energy" not in info:
                continue
            self._energy[copy] += info["energy"]
            if dones[first]:
                self.episodes.append((info["fairness_ue"], info["fairness_load"], self._energy[copy]))
                self._energy[copy] = 0.0
        if self.episodes:
            metrics = np.array(self.episodes)
            self.logger.record("rollout/fairness_ue", float(metrics[:, 0].mean()))
            self.logger.record("rollout/fairness_load", float(metrics[:, 1].mean()))
            self.logger.record("rollout/ue_energy", float(metrics[:, 2].mean()))
        return True


class EnergyBudgetCallback(BaseCallback):
    """Holds a run's UE energy at a budget, a share ``b`` of RANDOM's, by adapting the reward's fairness exponent k
    (``MecConfig.energy_budget``; docs/MODEL.md "An energy budget").

    The budget is a constraint on the objective ``f^u (f^e)^k / E^j``: maximize fairness subject to ``E <= b E_R``.
    Its Lagrangian in logs, ``k ln f^e + ln f^u - j ln E``, weighs energy by ``j / k``, so the dual step raising that
    weight when the energy is over budget lowers k (dual ascent on a Lagrange multiplier, as in RCPO, Tessler et al.
    2019, and in the log-space temperature step of SAC's entropy target, Haarnoja et al. 2018)::

        ln k <- clip(ln k - step * (ln(E / E_R) - ln b), ln k_min, ln k_max)

    Every ``every`` episodes of each env copy (and once at the start) it flies the deterministic policy for
    ``episodes`` episodes of the scenario as validation flies it (reset seeds ``seed``, ``seed + 1``, ...), takes
    their mean UE energy E, f^e and f^u at T, and, once each copy has finished ``config.fairness_schedule``, makes
    the step and sets the new k in every env copy (``env_method("set_fairness_exponent", k)``) for their next
    episodes. E_R is RANDOM's mean UE energy over 10 episodes of the same seeds, flown once at the start.

    ``best_model.zip`` in ``save_path`` is the policy of the probe with the highest ``f^e f^u`` within the budget;
    until a probe is within it, the one with the least energy. Each probe is a row of ``energy_budget.yml`` there
    (timesteps, the exponent the copies pay next, energy / RANDOM, f^e, f^u, whether it became the best); a resumed run
    takes its state from the rows up to its checkpoint. Logged as ``budget/fairness_exponent`` and ``budget/energy_ratio``.

    :param config: the training scenario (its ``energy_budget`` set).
    :param save_path: the run folder.
    :param seed: the probes' first reset seed.
    :param every: episodes of each copy between probes.
    :param episodes: episodes per probe.
    :param step: the dual step size on ln k per probe.
    :param bounds: ``(k_min, k_max)``; None: ``fairness_exponent`` divided and multiplied by 1.5 (at most 10).
    """

    FILE = "energy_budget.yml"

    def __init__(
        self,
        config: MecConfig,
        save_path: str | Path,
        seed: int = 0,
        every: int = 10,
        episodes: int = 3,
        step: float = 0.1,
        bounds: tuple[float, float] | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if config.energy_budget is None:
            raise ValueError("EnergyBudgetCallback: config.energy_budget is None: allowed a fraction in (0, 1]")
        for name, value in (("every", every), ("episodes", episodes)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"EnergyBudgetCallback {name}={value!r} is invalid: allowed an integer >= 1")
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not (math.isfinite(step) and step > 0):
            raise ValueError(f"EnergyBudgetCallback step={step!r} is invalid: allowed a number > 0")
        k = config.fairness_exponent
        lo, hi = bounds if bounds is not None else (k / 1.5, min(1.5 * k, 10.0))
        if not 0 < lo <= k <= hi <= 10:
            raise ValueError(
                f"EnergyBudgetCallback bounds={bounds!r} is invalid: allowed 0 < k_min <= fairness_exponent={k:g} "
                "<= k_max <= 10"
            )
        self.config, self.budget = config, float(config.energy_budget)
        self.save_path, self.seed, self.every, self.episodes, self.step = Path(save_path), seed, every, episodes, step
        self.bounds = (float(lo), float(hi))
        self.exponent = float(k)
        self.random_energy = math.nan
        self.rows: list[dict[str, Any]] = []
        self._best: tuple[int, float] = (-1, -math.inf)
        self._episodes = 0  # finished episodes of each copy (the copies run in lockstep)
        self._next_probe = 0

    @property
    def controlling(self) -> bool:
        """Whether the probes move k: once every copy has finished ``fairness_schedule``."""
        return self._episodes >= self.config.schedule_episodes

    def _on_training_start(self) -> None:
        from sb3_mat.baselines import make_baseline
        from sb3_mat.evaluation import run_episodes
        from sb3_mat.experiments import paper_view
        from sb3_mat.zoo import read_yaml

        self._evaluated = self.config.as_evaluated()
        layout = self.model.agent_layout  # type: ignore[attr-defined]
        self._copies = layout.num_copies
        self._episodes = self.model.num_timesteps // (self.model.n_envs * self.config.num_slots)
        path = self.save_path / self.FILE
        if self.model.num_timesteps > 0 and path.is_file():  # resumed: the state at the checkpoint
            state = read_yaml(path)
            self.random_energy = float(state["random_energy"])
            self.rows = [row for row in state["probes"] if row["timesteps"] <= self.model.num_timesteps]
            for row in self.rows:
                self._best = max(self._best, self._key(row))
            if self.rows:
                last = self.rows[-1]
                if last["episodes"] >= self.config.schedule_episodes:  # a step was made: k is the last one
                    self.exponent = float(last["exponent"])
                self._next_probe = last["episodes"] + self.every
        else:
            base = paper_view(self._evaluated)
            random = make_baseline("RANDOM", base, np.zeros((0, 2)), seed=self.seed)
            self.random_energy = float(run_episodes(random, base, 10, seed=self.seed).total_energy.mean())
        if self.controlling and self.rows:
            self.training_env.env_method("set_fairness_exponent", self.exponent)

    def _on_step(self) -> bool:
        dones = self.locals["dones"]
        first = self.model.agent_layout.first_agents()  # type: ignore[attr-defined]
        self._episodes += int(np.asarray(dones)[first].sum()) // self._copies  # lockstep: all copies end together
        if self._episodes >= self._next_probe:
            self._probe()
            self._next_probe = self._episodes + self.every
        return True

    def _key(self, row: dict[str, Any]) -> tuple[int, float]:
        if row["energy_ratio"] <= self.budget:
            return 1, row["fairness_ue"] * row["fairness_load"]
        return 0, -row["energy_ratio"]

    def _probe(self) -> None:
        from sb3_mat.evaluation import run_episodes
        from sb3_mat.files import atomic_path
        from sb3_mat.zoo import write_yaml

        metrics = run_episodes(self.model, self._evaluated, self.episodes, seed=self.seed)
        ratio = float(metrics.total_energy.mean()) / self.random_energy
        if self.controlling:
            log_k = math.log(self.exponent) - self.step * (math.log(ratio) - math.log(self.budget))
            self.exponent = float(np.clip(math.exp(log_k), *self.bounds))
            self.training_env.env_method("set_fairness_exponent", self.exponent)
        row: dict[str, Any] = {
            "timesteps": int(self.model.num_timesteps),
            "episodes": int(self._episodes),
            "exponent": self.exponent if self.controlling else self.config.fairness_exponent_at(self._episodes),
            "energy_ratio": ratio,
            "fairness_ue": float(metrics.fairness_ue[:, -1].mean()),
            "fairness_load": float(metrics.fairness_load[:, -1].mean()),
        }
        row["best"] = self._key(row) > self._best
        if row["best"]:
            self._best = self._key(row)
            with atomic_path(self.save_path / "best_model.zip") as tmp, open(tmp, "wb") as f:
                self.model.save(f)
        self.rows.append(row)
        with atomic_path(self.save_path / self.FILE) as tmp:
            write_yaml(tmp, {"budget": self.budget, "random_energy": self.random_energy, "probes": self.rows})
        self.logger.record("budget/fairness_exponent", row["exponent"])
        self.logger.record("budget/energy_ratio", ratio)


__all__ = ["EnergyBudgetCallback", "PaperMetricsCallback"]
