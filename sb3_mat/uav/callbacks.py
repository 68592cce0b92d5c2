"""The paper's metrics in the training logs, as an SB3 callback (the algorithm itself knows no env)."""

from __future__ import annotations

from collections import deque

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback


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


__all__ = ["PaperMetricsCallback"]
