"""Replay buffers of joint transitions for MAT (paper Section III-B): the uniform one and what both share; prioritized
replay is :mod:`sb3_mat.common.prioritized`.

The VecEnv of :func:`sb3_mat.envs.make_vec_env` has ``K * M`` sub-envs, sub-env ``i`` being
agent ``i % M`` of copy ``i // M``. These buffers regroup each step into ``K`` joint
transitions ``(s_t, a_t, r_t, s_{t+1}, done)``: the state is all ``M`` observations, the
action all ``M`` actions, and the reward one entry per agent.

Samples come per agent, with a leading agent dimension ``M``: agent ``m``'s batch is drawn
from its own priorities (the paper's buffer ``B_m``), or with ``joint=True`` one batch from
priorities shared by all agents; the uniform buffer draws one batch of joint transitions and
gives it to every agent.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecNormalize

from sb3_mat.common.agents import AgentLayout
from sb3_mat.common.files import short_repr


class MultiAgentReplayBufferSamples(NamedTuple):
    """A batch per agent. ``M`` agents, ``B`` samples each, ``D`` = M * obs_dim, ``A`` = M * act_dim.

    The first five fields keep SB3's ``ReplayBufferSamples`` names, with an agent dimension in front.
    """

    observations: th.Tensor  # (M, B, D): the joint state s_t
    actions: th.Tensor  # (M, B, A): the joint action a_t
    next_observations: th.Tensor  # (M, B, D): s_{t+1}
    dones: th.Tensor  # (M, B, 1): 1 where nothing is bootstrapped past this transition
    rewards: th.Tensor  # (M, B, 1): agent m's own reward r_{m,t}
    discounts: th.Tensor | None = None  # SB3's n-step field; always None here (one-step returns)
    weights: th.Tensor | None = None  # (M, B, 1): importance weights, None when uniform
    indices: np.ndarray | None = None  # (M, B): flat buffer slots, for priority updates


class MultiAgentReplayBuffer(ReplayBuffer):
    """Uniform replay of joint transitions.

    :param buffer_size: the number of joint transitions kept (over all env copies).
    :param observation_space: one agent's observation space (a flat ``Box``).
    :param action_space: one agent's action space (a flat ``Box``).
    :param device: PyTorch device.
    :param n_envs: the VecEnv's sub-envs, ``K * M``.
    :param optimize_memory_usage: not supported (must be False).
    :param handle_timeout_termination: bootstrap past ``TimeLimit.truncated`` transitions.
    :param num_agents: M.
    :param reward_scale: rewards are stored multiplied by this (the critic learns the scaled return).
    :param gamma: the discount of ``normalize_reward``'s returns (MAT passes its own).
    :param normalize_reward: divide each sampled reward by a running standard deviation of its agent's discounted
        return, as SB3's ``VecNormalize(norm_reward=True)`` does for a single agent (the multi-agent buffer cannot take
        a ``VecNormalize``): the stored rewards stay as they came, times ``reward_scale``, and every sample uses the
        current scale, so the critics learn returns of order 1 whatever the reward's units and ``reward_scale``
        cancels out.
    """

    rewards: np.ndarray  # (buffer_size, K, M)

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        num_agents: int = 1,
        reward_scale: float = 1.0,
        gamma: float = 0.99,
        normalize_reward: bool = False,
    ) -> None:
        if not isinstance(normalize_reward, (bool, np.bool_)):
            raise ValueError(f"normalize_reward={normalize_reward!r} is invalid: allowed True or False")
        if not (np.isfinite(reward_scale) and reward_scale > 0):
            raise ValueError(f"reward_scale={reward_scale!r} is invalid: allowed a finite number > 0")
        if not (np.isfinite(gamma) and 0 <= gamma <= 1):
            raise ValueError(f"gamma={gamma!r} is invalid: allowed a number in [0, 1]")
        self.gamma = float(gamma)
        if optimize_memory_usage:
            raise ValueError("optimize_memory_usage=True is not supported by MultiAgentReplayBuffer: allowed False")
        if (
            not isinstance(observation_space, spaces.Box)
            or len(observation_space.shape) != 1
            or not isinstance(action_space, spaces.Box)
        ):
            raise ValueError(f"observation_space={observation_space} is not supported: allowed a flat Box")
        self.layout = AgentLayout.of(n_envs, num_agents, what="the replay buffer's n_envs has")
        self.num_agents = num_agents
        self.reward_scale = reward_scale
        self.num_copies = self.layout.num_copies
        self.agent_obs_dim = int(observation_space.shape[0])
        self.agent_action_dim = int(np.prod(action_space.shape))
        joint_obs = spaces.Box(
            np.tile(observation_space.low, num_agents),
            np.tile(observation_space.high, num_agents),
            dtype=observation_space.dtype,
        )
        joint_action = spaces.Box(
            np.tile(np.ravel(action_space.low), num_agents), np.tile(np.ravel(action_space.high), num_agents), dtype=np.float32
        )
        super().__init__(
            buffer_size,
            joint_obs,
            joint_action,
            device=device,
            n_envs=self.num_copies,
            optimize_memory_usage=False,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.rewards = np.zeros((self.buffer_size, self.num_copies, num_agents), dtype=np.float32)
        self.normalize_reward = bool(normalize_reward)
        # normalize_reward: each copy's and agent's running discounted return, and their statistics per agent
        self.running_returns = np.zeros((self.num_copies, num_agents))
        self.return_rms = RunningMeanStd(shape=(num_agents,))

    @property
    def shared_sample(self) -> bool:
        """Whether every agent's batch is the same sample (then the samples' agent dimension is a broadcast)."""
        return True

    @property
    def num_slots(self) -> int:
        """The number of filled flat slots (row ``pos`` and copy ``k`` is slot ``pos * K + k``)."""
        return (self.buffer_size if self.full else self.pos) * self.num_copies

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store one VecEnv step (arrays over the ``K * M`` sub-envs) as ``K`` joint transitions."""
        layout, k = self.layout, self.num_copies
        self.observations[self.pos] = layout.by_copy(np.asarray(obs)).reshape(k, -1)  # the joint state of each copy
        self.next_observations[self.pos] = layout.by_copy(np.asarray(next_obs)).reshape(k, -1)
        self.actions[self.pos] = layout.by_copy(np.asarray(action)).reshape(k, -1)
        self.rewards[self.pos] = layout.by_copy(np.asarray(reward)) * self.reward_scale
        # All agents of a copy end together; agent 0's flags stand for the copy.
        self.dones[self.pos] = layout.by_copy(np.asarray(done))[:, 0]
        if self.normalize_reward:  # as VecNormalize: the return so far, its statistics, then a reset where it ended
            self.running_returns = self.running_returns * self.gamma + self.rewards[self.pos]
            self.return_rms.update(self.running_returns)
            self.running_returns[self.dones[self.pos] > 0] = 0.0
        if self.handle_timeout_termination:
            self.timeouts[self.pos] = [infos[i].get("TimeLimit.truncated", False) for i in layout.first_agents()]
        self._on_add(self.pos)
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True
            self.pos = 0

    def _on_add(self, row: int) -> None:
        """Hook for subclasses: row ``row`` was just written."""

    def reward_std(self) -> np.ndarray:
        """Each agent's divisor of the sampled rewards, shape (M,): the running standard deviation of its discounted
        return with ``normalize_reward``, else 1."""
        if not self.normalize_reward:
            return np.ones(self.num_agents)
        return np.sqrt(self.return_rms.var + 1e-8)

    # The arrays of SB3's ReplayBuffer that hold transitions, one row per VecEnv step.
    _ROWS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")

    def state_dict(self) -> dict[str, np.ndarray]:
        """The buffer's contents as plain arrays (the filled rows only), for :meth:`load_state_dict`: ``np.savez``
        writes them and ``np.load(allow_pickle=False)`` reads them back, so loading runs no code."""
        filled = self.buffer_size if self.full else self.pos
        state = {name: getattr(self, name)[:filled] for name in self._ROWS}
        layout = [self.num_agents, self.num_copies, self.agent_obs_dim, self.agent_action_dim, self.buffer_size]
        state["layout"] = np.array(layout, dtype=np.int64)
        state["position"] = np.array([self.pos, int(self.full)], dtype=np.int64)
        state["reward_scale"] = np.array(self.reward_scale)
        if self.normalize_reward:
            state["running_returns"] = self.running_returns
            rms = self.return_rms
            state["return_rms"] = np.stack([rms.mean, rms.var, np.full(self.num_agents, rms.count)])
        return state

    def entry_limits(self) -> dict[str, int]:
        """The most bytes each ``.npy`` entry of a saved :meth:`state_dict` may hold for this buffer (a full one)."""
        arrays = {**self.state_dict(), **{name: getattr(self, name) for name in self._ROWS}}
        return {f"{name}.npy": np.asarray(a).nbytes + 4096 for name, a in arrays.items()}  # 4096: the .npy header

    def _check_arrays(self, state: Any) -> None:
        """Each saved array has this buffer's row shape, a numeric dtype and finite values, and the position lies
        within the capacity, with as many rows as it says: one-line ``ValueError``s."""
        pos_full = np.asarray(state["position"])
        if pos_full.shape != (2,) or pos_full.dtype.kind not in "iu":
            raise ValueError(f"the replay buffer's position has shape {pos_full.shape} ({pos_full.dtype}): allowed 2 integers")
        pos, full = (int(v) for v in pos_full)
        if not (0 <= pos < self.buffer_size and full in (0, 1)):
            raise ValueError(
                f"the replay buffer's position {pos} (full={full}) is invalid: allowed 0 <= position < {self.buffer_size}"
            )
        rows_expected = self.buffer_size if full else pos
        for name in self._ROWS:
            rows, own = np.asarray(state[name]), getattr(self, name)
            if rows.shape != (rows_expected, *own.shape[1:]) or rows.dtype.kind not in "fiub":
                raise ValueError(
                    f"the replay buffer's {name} have shape {rows.shape} ({rows.dtype}): allowed "
                    f"{(rows_expected, *own.shape[1:])} numbers (position {pos}, full={bool(full)})"
                )
            if rows.dtype.kind == "f" and not np.isfinite(rows).all():
                raise ValueError(f"the replay buffer's {name} hold NaN or inf: allowed finite values")

    def check_layout(self, state: Any) -> None:
        """A one-line ``ValueError`` unless :meth:`state_dict`'s ``state`` has this buffer's shape."""
        names = ("num_agents", "num_copies", "agent_obs_dim", "agent_action_dim", "buffer_size")
        layout = np.asarray(state["layout"])
        if layout.shape != (len(names),) or layout.dtype.kind not in "iu":
            raise ValueError(
                f"the replay buffer's layout has shape {layout.shape} ({layout.dtype}): allowed {len(names)} integers"
            )
        saved = dict(zip(names, layout.tolist(), strict=True))
        own = {name: getattr(self, name) for name in names}
        if saved != own:
            diff = ", ".join(f"{k} {saved[k]} (this buffer: {own[k]})" for k in names if saved[k] != own[k])
            raise ValueError(f"the replay buffer does not fit this model: it has {diff}")

    def load_state_dict(self, state: Any) -> None:
        """Restore :meth:`state_dict`'s arrays; a buffer of another shape is a one-line ``ValueError``."""
        self.check_layout(state)
        self._check_arrays(state)
        if np.shape(state["reward_scale"]) != () or float(state["reward_scale"]) != self.reward_scale:
            raise ValueError(
                f"the replay buffer's rewards are scaled by {short_repr(state['reward_scale'])}: this model's "
                f"reward_scale is {self.reward_scale!r}"
            )
        if ("return_rms" in state) != self.normalize_reward:
            saved_flag = "return_rms" in state
            raise ValueError(
                f"the replay buffer was filled with normalize_reward={saved_flag}: this model's normalize_reward is "
                f"{self.normalize_reward}"
            )
        if self.normalize_reward:
            rms, running = np.asarray(state["return_rms"]), np.asarray(state["running_returns"])
            if rms.shape != (3, self.num_agents) or running.shape != self.running_returns.shape:
                raise ValueError(f"the replay buffer's return statistics have shapes {rms.shape}, {running.shape}: "
                                 f"allowed (3, {self.num_agents}), {self.running_returns.shape}")  # fmt: skip
            if not (np.isfinite(rms).all() and np.isfinite(running).all() and (rms[1:] >= 0).all()):
                raise ValueError("the replay buffer's return statistics hold NaN, inf or a negative variance")
            mean, var, count = rms.astype(np.float64)
            self.return_rms.mean, self.return_rms.var, self.return_rms.count = mean.copy(), var.copy(), float(count[0])
            self.running_returns = np.array(state["running_returns"], dtype=np.float64)
        pos, full = (int(v) for v in state["position"])
        for name in self._ROWS:
            rows = np.asarray(state[name])
            getattr(self, name)[: len(rows)] = rows
        self.pos, self.full = pos, bool(full)

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> MultiAgentReplayBufferSamples:  # type: ignore[override]
        """One uniform batch of joint transitions, given to every agent."""
        slots = np.random.randint(0, self.num_slots, size=batch_size)
        return self._get_samples(np.broadcast_to(slots, (self.num_agents, batch_size)), env=env)

    def _get_samples(  # type: ignore[override]
        self, slots: np.ndarray, env: VecNormalize | None = None, weights: np.ndarray | None = None
    ) -> MultiAgentReplayBufferSamples:
        """Gather the flat ``slots`` (M, B) into per-agent tensors."""
        if env is not None:
            raise ValueError("VecNormalize is not supported by MultiAgentReplayBuffer: allowed env=None")
        m = self.num_agents
        obs = self.observations.reshape(-1, self.observations.shape[-1])
        next_obs = self.next_observations.reshape(-1, self.next_observations.shape[-1])
        actions = self.actions.reshape(-1, self.actions.shape[-1])
        rewards = self.rewards.reshape(-1, m)[slots, np.arange(m)[:, None]]  # agent m's own reward
        dones = (self.dones.reshape(-1) * (1 - self.timeouts.reshape(-1)))[slots]
        if self.normalize_reward:
            rewards = (rewards / self.reward_std()[:, None]).astype(np.float32)
        # Fancy indexing already made fresh arrays: no second copy.
        return MultiAgentReplayBufferSamples(
            observations=self.to_torch(obs[slots], copy=False),
            actions=self.to_torch(actions[slots], copy=False),
            next_observations=self.to_torch(next_obs[slots], copy=False),
            dones=self.to_torch(dones[..., None], copy=False),
            rewards=self.to_torch(rewards[..., None], copy=False),
            weights=None if weights is None else self.to_torch(weights[..., None], copy=False),
            indices=np.array(slots),
        )


def __getattr__(name: str) -> object:
    """Checkpoints saved before the prioritized buffer moved to :mod:`sb3_mat.common.prioritized` name its class here
    (SB3's full load unpickles ``replay_buffer_class`` by module and name): the same class."""
    if name == "PrioritizedMultiAgentReplayBuffer":
        from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer

        return PrioritizedMultiAgentReplayBuffer
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["MultiAgentReplayBuffer", "MultiAgentReplayBufferSamples"]
