"""MAT's exploration: the default decaying Gaussian noise, parameter noise on each env copy's actor, and the
per-copy episode count their schedules follow (a mixin of :class:`~sb3_mat.mat.MAT`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import DDPG
from stable_baselines3.common.noise import ActionNoise, VectorizedActionNoise

from sb3_mat.common.noise import DecayingNormalNoise, ParameterNoise


class ExplorationMixin(DDPG):
    """The exploration half of MAT's rollouts; it reads MAT's ``noise_*``, ``parameter_noise``, ``policy``,
    ``agent_layout`` and SB3's rollout state (as :class:`~sb3_mat.mat.saving.SavingMixin`, a DDPG mixin)."""

    noise_sigma: float
    noise_decay: float
    noise_decay_unit: str
    noise_min_sigma: float
    parameter_noise: bool
    agent_layout: Any
    policy: Any
    _copy_episodes: int
    _team_returns: Any

    def _setup_noise(self) -> None:
        """The default exploration noise (unless ``action_noise`` was given) and the parameter noise."""
        if self.action_noise is None:
            # SB3 gives each of the n_envs sub-envs its own copy (VectorizedActionNoise).
            action_dim = int(np.prod(self.action_space.shape))  # type: ignore[arg-type]
            self.action_noise = DecayingNormalNoise(
                action_dim, self.noise_sigma, self.noise_decay, self.noise_decay_unit, self.noise_min_sigma
            )
        self._parameter_noise: ParameterNoise | None = None
        if self.parameter_noise:
            if not self._decaying_noises():
                raise ValueError(
                    f"parameter_noise=True is invalid with action_noise={self.action_noise!r}: allowed only with the "
                    "default noise (action_noise=None), whose sigma schedule sets the perturbed actions' distance"
                )
            self._parameter_noise = ParameterNoise()

    def _decaying_noises(self) -> list[DecayingNormalNoise]:
        noise = self.action_noise
        noises = noise.noises if isinstance(noise, VectorizedActionNoise) else [noise]
        return [n for n in noises if isinstance(n, DecayingNormalNoise)]

    @property
    def exploration_sigma(self) -> float | None:
        """The current sigma of the default exploration noise (None for other noise)."""
        noises = self._decaying_noises()
        return noises[0].sigma if noises else None

    def _on_step(self) -> None:
        """After each VecEnv step: advance the exploration-noise schedule (as DQN does its epsilon)."""
        super()._on_step()
        steps = self.num_timesteps // self.n_envs  # steps of each env copy
        episodes = self._copy_episodes / self.agent_layout.num_copies  # episodes of each env copy
        for noise in self._decaying_noises():
            noise.update(steps, episodes)

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        """SB3's exploration action, or with ``parameter_noise`` each env copy's perturbed actor's action."""
        noise = self._parameter_noise
        if noise is None or self.num_timesteps < learning_starts:
            return super()._sample_action(learning_starts, action_noise, n_envs)
        obs, _ = self.policy.obs_to_tensor(self._last_obs)  # type: ignore[arg-type]
        assert isinstance(obs, th.Tensor)
        policy, layout = self.policy, self.agent_layout
        m = layout.num_agents
        noise.observations.append(obs)
        with th.no_grad():
            redraw = noise.due(layout.num_copies)
            if redraw:  # the copies end their episodes together: one reference for all of this step's draws
                history = policy.agent_major(th.cat(list(noise.observations)))
                reference = policy.actor(history)
            for k in redraw:
                perturbed = noise.perturb(policy.actor, k)
                # the paper's adaption: how far this draw's actions lie from the actor's, for the next draw's std
                distance = th.sqrt(th.mean((perturbed(history) - reference) ** 2))
                noise.adapt(float(distance), float(self.exploration_sigma))  # type: ignore[arg-type]
            actions = [noise.actors[k](policy.agent_major(obs[k * m : (k + 1) * m]))[:, 0] for k in range(layout.num_copies)]
        scaled = np.clip(th.cat(actions).cpu().numpy(), -1.0, 1.0)  # copy-major rows, as the VecEnv's
        return policy.unscale_action(scaled), scaled

    def _update_info_buffer(self, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
        """SB3's episode statistics, plus the episodes of each env copy (for the noise schedule) and their team
        returns (the sum of the copy's agents' returns, from VecMonitor)."""
        super()._update_info_buffer(infos, dones)
        layout = self.agent_layout
        for first in layout.first_agents():  # each copy's agent 0: all agents of a copy end together
            if dones is None or not bool(dones[first]):
                continue
            self._copy_episodes += 1
            if self._parameter_noise is not None:
                self._parameter_noise.episode_ended(layout.copy(first))
            agent_returns = [infos[first + j].get("episode", {}).get("r") for j in range(layout.num_agents)]
            if all(r is not None for r in agent_returns):
                self._team_returns.append(float(sum(agent_returns)))

    def dump_logs(self) -> None:
        if self._team_returns:
            self.logger.record("rollout/team_return", float(np.mean(self._team_returns)))
        if self._parameter_noise is not None and self._parameter_noise.distance is not None:
            self.logger.record("rollout/parameter_noise_std", self._parameter_noise.std)
            self.logger.record("rollout/parameter_noise_distance", self._parameter_noise.distance)
        super().dump_logs()
