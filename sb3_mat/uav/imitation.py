"""MAT that also learns from demonstrations: collecting them, behaviour cloning, and a cloning term in the actor loss.

DDPGfD (Nair et al. 2018) for MADDPG: a demonstrator's episodes fill the replay and a demonstration set; the actors
are pretrained by behaviour cloning while the critics learn by TD (:meth:`MATfD.pretrain`); the RL phase keeps a
cloning term (``demo_coef``) in the actor loss, the Q term scaled by ``1 / mean |Q|`` as TD3+BC (Fujimoto and Gu
2021) so that the weight is scale-free. Demonstrations are collected through SB3's ``_store_transition``, the
path ``learn`` stores its own steps by, with the demonstrator's action flown (or, for DAgger, another policy's).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from tqdm.auto import tqdm

from sb3_mat.common.buffers import MultiAgentReplayBufferSamples
from sb3_mat.envs.geometry import decode_moves_t, polar_move_error
from sb3_mat.mat.mat import MAT
from sb3_mat.uav.policy import UavPolicy, WaypointActor

DEMO_LOSSES = ("polar", "action", "move")


class MATfD(MAT):
    """:class:`~sb3_mat.mat.MAT` with demonstrations (module docstring), for uav_mec_v0: its ``"MlpPolicy"`` is
    :class:`~sb3_mat.uav.policy.UavPolicy`. Every argument of MAT, and:

    :param demo_coef: weight of the behaviour-cloning term in the actor loss (0: none, MAT's own loss).
    :param demo_batch_size: demonstration samples per agent per update (None: ``batch_size``).
    :param demo_loss: ``"polar"``: :func:`~sb3_mat.envs.geometry.polar_move_error`, the error in uav_mec_v0's polar
        encoding (the heading compared wrapped, weighted by the target distance); ``"action"``: squared distance
        between the actions; ``"move"``: squared distance between the moves, in units of d^max (for waypoint
        actors, whose moves are linear in the point they output, so this loss has no seam and no stall); the
        demonstrator's actions are read in the actors' ``action_encoding``.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {**MAT.policy_aliases, "MlpPolicy": UavPolicy}

    policy: UavPolicy  # type: ignore[assignment]

    def __init__(
        self,
        *args: Any,
        demo_coef: float = 0.0,
        demo_batch_size: int | None = None,
        demo_loss: str = "polar",
        **kwargs: Any,
    ) -> None:
        self.demo_coef = demo_coef
        self.demo_batch_size = demo_batch_size
        self.demo_loss = demo_loss
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        if not (np.isfinite(self.demo_coef) and self.demo_coef >= 0):
            raise ValueError(f"demo_coef={self.demo_coef!r} is invalid: allowed a finite number >= 0")
        if self.demo_loss not in DEMO_LOSSES:
            raise ValueError(f"demo_loss={self.demo_loss!r} is invalid: allowed one of {DEMO_LOSSES}")
        if self.demo_batch_size is not None and (isinstance(self.demo_batch_size, bool) or self.demo_batch_size < 1):
            raise ValueError(f"demo_batch_size={self.demo_batch_size!r} is invalid: allowed None or an integer >= 1")
        super()._setup_model()
        if self.demo_loss == "polar" and self.policy.action_encoding != "polar":
            raise ValueError(
                f"demo_loss='polar' is invalid for actors of action_encoding={self.policy.action_encoding!r}: the polar "
                "loss compares headings; allowed 'move' or 'action'"
            )
        self.demo_observations: th.Tensor | None = None  # (M, D, obs_dim): o_m of each demonstrated step
        self.demo_actions: th.Tensor | None = None  # (M, D, act_dim): the demonstrator's a_m there
        self._demo_losses: list[th.Tensor] = []  # the cloning loss of the RL phase's actor steps, until logged

    def _record(self, logs: dict[str, list[th.Tensor]]) -> None:
        super()._record(logs)
        if self._demo_losses:
            self.logger.record("train/demo_loss", float(th.stack(self._demo_losses).mean()))
            self._demo_losses = []

    def actor_loss(self, data: MultiAgentReplayBufferSamples) -> th.Tensor:
        """MAT's actor loss, or with demonstrations and ``demo_coef > 0``: ``-Q / mean |Q|`` plus ``demo_coef`` times
        the cloning loss (and ``action_reg``'s term)."""
        if self.demo_observations is None or self.demo_coef == 0:
            return super().actor_loss(data)
        demo = self.cloning_loss()
        self._demo_losses.append(demo.detach().mean())
        q, pre_squash = self.actor_q(data)
        loss = -q.mean(dim=(1, 2)) / q.detach().abs().mean(dim=(1, 2)).clamp_min(1e-6) + self.demo_coef * demo
        if self.action_reg > 0:
            loss = loss + self.action_reg * (pre_squash**2).mean(dim=(1, 2))
        return loss

    def cloning_loss(self) -> th.Tensor:
        """Behaviour cloning on a random batch of the demonstrations: per agent (M,)."""
        assert self.demo_observations is not None and self.demo_actions is not None
        size = self.demo_observations.shape[1]
        idx = th.randint(0, size, (self.demo_batch_size or self.batch_size,), device=self.device)
        target = self.demo_actions[:, idx]
        if self.demo_loss == "move":
            error = self._moves(self.demo_observations[:, idx]) - decode_moves_t(target, self.policy.action_encoding)
            return (error * error).sum(dim=-1).mean(dim=1)
        predicted = self.actor(self.demo_observations[:, idx])
        if self.demo_loss == "polar":
            return polar_move_error(predicted, target).mean(dim=1)
        return ((predicted - target) ** 2).sum(dim=-1).mean(dim=1)

    def _moves(self, obs: th.Tensor) -> th.Tensor:
        """The actors' moves (M, B, 2) in units of d^max: a waypoint actor's own, else its actions decoded."""
        if isinstance(self.actor, WaypointActor):
            return self.actor.moves(obs)
        return decode_moves_t(self.actor(obs), self.policy.action_encoding)

    def add_demonstrations(
        self, policy: Any, episodes: int, noise: float = 0.0, seed: int | None = None, executor: Any = None
    ) -> int:
        """Fly ``policy`` for ``episodes`` episodes of every env copy and keep what it did.

        Each step the demonstrator's action ``a`` (its ``predict`` on the VecEnv's per-agent observations, as a
        baseline of :mod:`sb3_mat.uav.baselines` takes them) is flown with ``N(0, noise)`` added and clipped (DART,
        Laskey et al. 2017: the demonstrator is seen recovering from the states its imitator will drift into).
        With an ``executor`` (``self`` for DAgger, Ross et al. 2011) the executor's action is flown instead and the
        demonstrator only labels the states visited. The flown transitions go to the replay buffer through SB3's
        ``_store_transition``; each agent's observation and the demonstrator's clean action go to the
        demonstrations. The env is reset first and at the end (``learn`` starts afresh). Returns the joint steps
        stored.

        :param policy: anything with SB3's ``predict(observation, state, episode_start, deterministic)``.
        :param episodes: episodes of each env copy (>= 1).
        :param noise: std of the execution noise on each action component (>= 0).
        :param seed: seed of the env resets and the noise.
        :param executor: None (fly the demonstrator) or a policy with ``predict`` whose actions are flown.
        """
        if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) or episodes < 1:
            raise ValueError(f"episodes={episodes!r} is invalid: allowed an integer >= 1")
        if not (np.isfinite(noise) and noise >= 0):
            raise ValueError(f"noise={noise!r} is invalid: allowed a finite number >= 0")
        env = self.env
        assert env is not None, "add_demonstrations needs an env: pass one to MATfD or set_env first"
        layout = self.agent_layout
        rng = np.random.default_rng(seed)
        if seed is not None:
            env.seed(seed)
        self._last_obs = np.asarray(env.reset())  # type: ignore[assignment]
        state, episode_start = None, np.ones(env.num_envs, dtype=bool)
        seen, labels, finished = [], [], 0
        while finished < episodes:
            obs = np.asarray(self._last_obs)
            action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
            action = np.asarray(action, dtype=np.float32).reshape(env.num_envs, -1)
            flown = action if executor is None else np.asarray(executor.predict(obs, deterministic=True)[0], np.float32)
            flown = np.clip(flown + noise * rng.standard_normal(action.shape), -1.0, 1.0).astype(np.float32)
            new_obs, rewards, dones, infos = env.step(flown)
            self._store_transition(self.replay_buffer, flown, new_obs, rewards, dones, infos)  # type: ignore[arg-type]
            seen.append(layout.by_copy(obs))
            labels.append(layout.by_copy(action))
            finished += int(layout.by_copy(dones)[:, 0].all())  # the copies run in lockstep (T slots each)
            episode_start = dones
        self._last_obs = None  # type: ignore[assignment]  # learn() resets the env
        new_obs_t = th.as_tensor(np.concatenate(seen).transpose(1, 0, 2), device=self.device)
        new_actions = th.as_tensor(np.concatenate(labels).transpose(1, 0, 2), device=self.device)
        if self.demo_observations is None or self.demo_actions is None:
            self.demo_observations, self.demo_actions = new_obs_t, new_actions
        else:
            self.demo_observations = th.cat((self.demo_observations, new_obs_t), dim=1)
            self.demo_actions = th.cat((self.demo_actions, new_actions), dim=1)
        env.reset()
        return int(new_obs_t.shape[1])

    def pretrain(self, gradient_steps: int, learning_rate: float | None = None, progress_bar: bool = False) -> list[float]:
        """Updates before :meth:`learn`: behaviour cloning of the demonstrations for the actors (every update),
        TD on the replay for the critics. Needs :meth:`add_demonstrations` first (its transitions fill the replay).
        Returns the cloning loss of every update (the mean over agents).

        :param gradient_steps: the updates.
        :param learning_rate: the actors' learning rate meanwhile (None: ``actor_learning_rate``); cloning
            wants a larger one than fine-tuning with RL afterwards.
        :param progress_bar: show a tqdm bar with the loss.
        """
        if learning_rate is not None and not (np.isfinite(learning_rate) and learning_rate > 0):
            raise ValueError(f"learning_rate={learning_rate!r} is invalid: allowed None or a finite number > 0")
        if self.demo_observations is None:
            raise ValueError("pretrain needs demonstrations: call add_demonstrations first")
        if isinstance(gradient_steps, bool) or not isinstance(gradient_steps, (int, np.integer)) or gradient_steps < 1:
            raise ValueError(f"gradient_steps={gradient_steps!r} is invalid: allowed an integer >= 1")
        self.policy.set_training_mode(True)
        self._update_learning_rates(actor_learning_rate=learning_rate)
        logs: dict[str, list[th.Tensor]] = {"critic_loss": [], "q_mean": [], "actor_loss": []}
        with tqdm(total=gradient_steps, desc="pretraining", unit="update", disable=not progress_bar) as bar:
            for step in range(gradient_steps):
                self._n_updates += 1
                data: MultiAgentReplayBufferSamples = self.replay_buffer.sample(self.batch_size)  # type: ignore[assignment]
                self._critic_step(data, logs)
                self._actor_step(self.cloning_loss(), logs)
                self._update_targets()
                bar.update(1)
                if (step + 1) % 100 == 0:
                    bar.set_postfix(demo_loss=f"{np.mean([x.mean().item() for x in logs['actor_loss'][-100:]]):.4f}")
        return [float(x.mean()) for x in logs["actor_loss"]]

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "demo_observations", "demo_actions", "_demo_losses"]


__all__ = ["DEMO_LOSSES", "MATfD"]
