"""MAT: multi-agent DDPG with centralized critics and prioritized replay (paper Algorithm 1)."""

from __future__ import annotations

import inspect
import warnings
from collections import deque
from collections.abc import Mapping
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from stable_baselines3 import DDPG
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule

from sb3_mat.common.agents import AgentLayout
from sb3_mat.common.buffers import MultiAgentReplayBuffer
from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer
from sb3_mat.mat.exploration import ExplorationMixin
from sb3_mat.mat.saving import SavingMixin
from sb3_mat.mat.update import UpdateMixin
from sb3_mat.policies.mat_policy import MATPolicy, MultiAgentActor, MultiAgentCritic

SelfMAT = TypeVar("SelfMAT", bound="MAT")
PRECISIONS = ("fp32", "bf16")


def native_bf16() -> bool:
    """Whether this CPU multiplies bfloat16 matrices natively (oneDNN's check: avx512_bf16, or AMX)."""
    try:
        return bool(th.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


# the replay buffer's arguments that MAT fills in itself, not replay_buffer_kwargs
_BUFFER_ARGUMENTS = {"self", "args", "kwargs", "buffer_size", "observation_space", "action_space", "device", "n_envs",
                     "num_agents", "gamma"}  # fmt: skip


class MAT(UpdateMixin, ExplorationMixin, SavingMixin, DDPG):
    """
    MAT: multi-agent DDPG (MADDPG) with centralized critics and prioritized replay.

    Wang et al., "Multi-Agent Deep Reinforcement Learning Based Trajectory Planning for
    Multi-UAV Assisted Mobile Edge Computing", IEEE TCCN 2021, https://arxiv.org/abs/2009.11277
    (Algorithm 1); MADDPG: Lowe et al., 2017, https://arxiv.org/abs/1706.02275.

    It trains on a VecEnv of ``K * M`` sub-envs where sub-env ``i`` is agent ``i % M`` of env copy
    ``i // M`` (:class:`sb3_mat.common.agents.AgentLayout`; :func:`sb3_mat.common.vec_env.vec_env_from_parallel`
    builds it from any PettingZoo env). Each VecEnv step becomes ``K`` joint transitions. Agent ``m`` has a
    decentralized actor ``pi_m(o_m)`` and a centralized critic ``Q_m(s, a)`` on the joint state (all observations)
    and the joint action, with target networks. Timesteps count sub-env steps, as SB3 counts them for any VecEnv:
    one VecEnv step is ``K * M`` timesteps; ``gradient_steps`` counts updates of all ``M`` agents. SB3's
    ``rollout/ep_rew_mean`` and ``evaluate_policy`` report per-agent episodes; ``rollout/team_return`` sums a copy's
    agents.

    With ``n_critics=2`` (in ``policy_kwargs``), ``policy_delay=2`` and a positive ``target_policy_noise`` it is
    MATD3. The defaults are common MADDPG practice for any env (lr 1e-3, constant N(0, 0.1) noise, [256, 256]
    networks).

    :param policy: ``"MlpPolicy"`` or a :class:`~sb3_mat.policies.MATPolicy` subclass.
    :param env: the VecEnv.
    :param learning_rate: the critics' learning rate (the paper: 1e-4), or a schedule.
    :param actor_learning_rate: the actors' learning rate (the paper: 3e-5); ``None``: as ``learning_rate``.
    :param buffer_size: joint transitions kept (the paper: 1e5).
    :param learning_starts: timesteps of uniform random actions before learning.
    :param batch_size: joint transitions per agent per update (the paper's K: 256).
    :param tau: the soft-update rate (the paper: 0.01).
    :param gamma: the discount (the paper: 0.95).
    :param train_freq: update every ``train_freq`` VecEnv steps (or ``(n, "episode")``).
    :param gradient_steps: updates after each rollout (-1: as many as VecEnv steps).
    :param action_noise: exploration noise; ``None`` builds :class:`~sb3_mat.common.noise.DecayingNormalNoise` from
        the four ``noise_*`` arguments.
    :param noise_sigma: sigma0 of the default noise (the paper: 1).
    :param noise_decay: its decay factor (the paper: 0.9995).
    :param noise_decay_unit: ``"step"`` or ``"episode"``: what the decay counts.
    :param noise_min_sigma: the floor of the default noise's sigma (0: none, as the paper).
    :param parameter_noise: explore by noise on the actor's weights instead of on its actions (Plappert et al. 2018;
        :class:`~sb3_mat.common.noise.ParameterNoise`): each env copy flies its own perturbed copy of the actor, drawn
        anew at each of its episode ends, whose weight std adapts so that its actions lie the default noise's sigma
        (the schedule above) from the actor's.
    :param prioritized: prioritized replay (:class:`~sb3_mat.common.prioritized.PrioritizedMultiAgentReplayBuffer`);
        False: uniform joint sampling.
    :param replay_buffer_class: overrides ``prioritized`` when given.
    :param replay_buffer_kwargs: e.g. ``alpha``, ``beta``, ``epsilon``, ``beta_anneal_steps``, ``joint``,
        ``reward_scale``, ``normalize_reward``.
    :param policy_delay: critic updates per actor and target update (1: MADDPG).
    :param target_policy_noise: std of the noise on target actions (0: none, as MADDPG).
    :param target_noise_clip: its clip.
    :param action_reg: weight of ``mean(u^2)`` added to the actor loss, ``u`` the actor's output before its squashing
        (:meth:`~sb3_mat.policies.networks.MultiAgentActor.forward_pre_squash`): it keeps the actor out of tanh's flat
        tails, where its gradient vanishes (0: off, as the paper).
    :param reward_centering: step size ``beta`` of reward centering (Naik et al. 2024, "Reward Centering",
        https://arxiv.org/abs/2405.09999); 0: off, as the paper. Each agent's critic learns from ``r - r_bar``,
        ``r_bar`` a running average of its rewards (set to the first batch's mean, then ``r_bar += beta (mean(r) -
        r_bar)`` each update), so it fits the values' differences instead of the large constant ``r_bar / (1 -
        gamma)``. It changes no policy's ranking when every episode has the same length, or when episodes end only
        by time limits (bootstrapped).
    :param policy_average: a rate ``eta`` in (0, 1] keeps a running average of the actors' weights, ``w_avg <- (1 -
        eta) w_avg + eta w`` after each actor update, which deterministic predictions (validation, evaluation,
        deployment) fly; exploration flies the actors themselves (Polyak averaging of the iterates, Polyak and
        Juditsky 1992; in deep RL, Nikishin et al. 2018). 0: off, as the paper.
    :param precision: ``"fp32"``, or ``"bf16"``: the networks' forward and backward passes of an update run under
        ``torch.autocast`` in bfloat16, while the weights, the optimizers' state, the TD targets' rewards and the
        priorities stay in float32 (mixed precision, Micikevicius et al. 2018).
    :param num_agents: M; taken from ``env.num_agents`` when omitted.
    :param stats_window_size: episodes averaged in the rollout logs.
    :param tensorboard_log: TensorBoard folder.
    :param policy_kwargs: ``net_arch``, ``share_actor``, ``share_critic``, ``n_critics``, ... of the policy.
    :param verbose: 0, 1 or 2.
    :param seed: seed of torch, numpy, the action space and the env.
    :param device: torch device.
    :param _init_setup_model: build the networks now.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MATPolicy}
    policy: MATPolicy  # type: ignore[assignment]
    actor: MultiAgentActor  # type: ignore[assignment]
    actor_target: MultiAgentActor  # type: ignore[assignment]
    critic: MultiAgentCritic  # type: ignore[assignment]
    critic_target: MultiAgentCritic  # type: ignore[assignment]
    replay_buffer: MultiAgentReplayBuffer
    num_agents: int

    def __init__(
        self,
        policy: str | type[MATPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 1e-3,
        actor_learning_rate: float | Schedule | None = None,
        buffer_size: int = 100_000,
        learning_starts: int = 1_000,
        batch_size: int = 256,
        tau: float = 0.01,
        gamma: float = 0.95,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        noise_sigma: float = 0.1,
        noise_decay: float = 1.0,
        noise_decay_unit: str = "step",
        noise_min_sigma: float = 0.0,
        parameter_noise: bool = False,
        prioritized: bool = True,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        policy_delay: int = 1,
        target_policy_noise: float = 0.0,
        target_noise_clip: float = 0.0,
        action_reg: float = 0.0,
        reward_centering: float = 0.0,
        policy_average: float = 0.0,
        precision: str = "fp32",
        num_agents: int | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if type(env).__module__.startswith("supersuit"):
            raise ValueError(
                f"env is SuperSuit's {type(env).__name__}, which SB3 cannot seed and which ends every episode as a true "
                "end (time limits are not bootstrapped): build it with sb3_mat.common.vec_env.vec_env_from_parallel("
                "parallel_env, num_envs) instead of pettingzoo_env_to_vec_env_v1 + concat_vec_envs_v1"
            )
        super().__init__(
            policy=policy,  # type: ignore[arg-type]
            env=env,  # type: ignore[arg-type]
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        # DDPG fixes these TD3 settings; MAT exposes them again (MATD3).
        self.policy_delay = policy_delay
        self.target_policy_noise = target_policy_noise
        self.target_noise_clip = target_noise_clip
        self.stats_window_size = stats_window_size
        self.action_reg = action_reg
        self.reward_centering = reward_centering
        self.policy_average = policy_average
        self.precision = precision
        self.reward_average: list[float] | None = None  # r_bar per agent (reward_centering), set by the first update
        self.save_optimizers = True
        self.save_critics = True
        self.critics_loaded = True
        self.actor_learning_rate = learning_rate if actor_learning_rate is None else actor_learning_rate
        self.noise_sigma = noise_sigma
        self.noise_decay = noise_decay
        self.noise_decay_unit = noise_decay_unit
        self.noise_min_sigma = noise_min_sigma
        self.parameter_noise = parameter_noise
        self.prioritized = prioritized
        if num_agents is None and self.env is not None:
            num_agents = getattr(self.env, "num_agents", None)
            if num_agents is None:
                raise ValueError(
                    "num_agents is required: the env has no num_agents attribute. Build the VecEnv with "
                    "sb3_mat.common.vec_env.vec_env_from_parallel(parallel_env, num_envs) (any PettingZoo env: it seeds "
                    "the copies, keeps time limits apart from true ends and tells MAT the agents)"
                )
        self.num_agents = num_agents  # type: ignore[assignment]  # None until load() restores it
        if _init_setup_model:
            self._setup_model()

    def _check_settings(self) -> None:
        """MAT's own settings, checked: a one-line error naming the first bad one."""
        m = self.num_agents
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise ValueError(f"num_agents={m!r} is invalid: allowed an integer >= 1")
        if self.policy_delay < 1:
            raise ValueError(f"policy_delay={self.policy_delay!r} is invalid: allowed an integer >= 1")
        for name in ("reward_centering", "policy_average"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= 1:
                raise ValueError(f"{name}={value!r} is invalid: allowed a rate in [0, 1] (0: off)")
        if not isinstance(self.parameter_noise, (bool, np.bool_)):
            raise ValueError(f"parameter_noise={self.parameter_noise!r} is invalid: allowed True or False")
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision={self.precision!r} is invalid: allowed one of {PRECISIONS}")
        if self.precision == "bf16" and self.device.type == "cpu" and not native_bf16():
            warnings.warn(
                "precision='bf16' on a CPU without native bfloat16 (avx512_bf16 or AMX): its matrix products run about "
                "15x slower than fp32 there (measured on an AMD EPYC without avx512); precision='fp32' is faster",
                stacklevel=3,
            )

    def predict(  # type: ignore[override]
        self, observation: Any, state: Any = None, episode_start: Any = None, deterministic: bool = False
    ) -> tuple[Any, Any]:
        """SB3's ``predict`` on per-sub-env rows (M rows per env copy), or PettingZoo's form: a dict ``{agent:
        observation}`` of one env copy gives ``{agent: action}``, each action cut back to its agent's own size where
        the env padded them (``vec_env_from_parallel(pad=True)``)."""
        if not isinstance(observation, Mapping):
            return super().predict(observation, state, episode_start, deterministic)
        names = getattr(self.env, "agent_names", None) if self.env is not None else None
        if names is None:
            raise ValueError("predict({agent: observation}) needs the model's env (vec_env_from_parallel) to name the agents")
        if set(observation) != set(names):
            raise ValueError(f"predict's observations are for {sorted(observation)}: allowed every agent of {names}")
        rows = np.stack([np.asarray(observation[a], dtype=np.float32).reshape(-1) for a in names])
        actions, state = super().predict(rows, state, episode_start, deterministic)
        sizes = getattr(self.env, "action_sizes", None) or {}
        return {a: act[: sizes.get(a, len(act))] for a, act in zip(names, actions, strict=True)}, state

    def _setup_model(self) -> None:
        self._check_settings()
        m = self.num_agents
        self.agent_layout = AgentLayout.of(self.n_envs, m)
        if self.replay_buffer_class is None:
            self.replay_buffer_class = PrioritizedMultiAgentReplayBuffer if self.prioritized else MultiAgentReplayBuffer
        if not issubclass(self.replay_buffer_class, MultiAgentReplayBuffer):
            name = self.replay_buffer_class.__name__
            raise ValueError(f"replay_buffer_class={name} is invalid: allowed a MultiAgentReplayBuffer subclass")
        accepted = set(inspect.signature(MultiAgentReplayBuffer.__init__).parameters)
        if issubclass(self.replay_buffer_class, PrioritizedMultiAgentReplayBuffer):
            accepted |= set(inspect.signature(PrioritizedMultiAgentReplayBuffer.__init__).parameters)
        unknown = sorted(set(self.replay_buffer_kwargs) - accepted)
        if unknown and self.replay_buffer_class in (MultiAgentReplayBuffer, PrioritizedMultiAgentReplayBuffer):
            hint = " (prioritized replay's settings: pass prioritized=True or drop them)" if not self.prioritized else ""
            raise ValueError(
                f"replay_buffer_kwargs {unknown} are invalid for {self.replay_buffer_class.__name__}{hint}: allowed "
                f"{sorted(accepted - _BUFFER_ARGUMENTS)}"
            )
        self.replay_buffer_kwargs.update(num_agents=m, gamma=self.gamma)  # gamma: normalize_reward's returns
        self.policy_kwargs["num_agents"] = m
        self.policy_kwargs.setdefault("n_critics", 1)
        names = getattr(self.env, "agent_names", None) if self.env is not None else None
        if names is not None and "actor_roles" not in self.policy_kwargs:  # roles from the names: adversary_0, agent_0
            from sb3_mat.common.evaluation import role_of

            roles = [role_of(name) for name in names]
            order = list(dict.fromkeys(roles))
            if len(order) > 1:
                self.policy_kwargs["actor_roles"] = [order.index(r) for r in roles]
        super()._setup_model()
        # a plain record of the policy class, by which sb3_mat.mat.loading rebuilds it without unpickling anything
        self.policy_name = f"{self.policy_class.__module__}.{self.policy_class.__qualname__}"
        self.actor_lr_schedule = FloatSchedule(self.actor_learning_rate)
        if self.policy_average > 0:  # the running average of the actors that deterministic predictions fly
            self.policy.add_average_actor()
        self._setup_noise()
        self._copy_episodes = getattr(self, "_copy_episodes", 0)
        self._team_returns: deque[float] = deque(maxlen=self.stats_window_size)  # sum of the agents' returns
        self._saturated, self._warned_saturation = [], False

    def with_agents(self, env: GymEnv) -> MAT:
        """This model's shared actor acting for ``env``'s agents, however many: a new MAT (for ``predict``, or
        to train on) whose actor and target actor hold this one's weights; its critics are new.

        Needs ``policy_kwargs`` ``share_actor=True`` and ``actor_agent_id=False`` (the actor's weights then do not
        depend on M) and the same per-agent observation and action spaces (an observation whose size does not
        depend on M).
        """
        policy = self.policy
        if not (policy.share_actor and not policy.actor_agent_id):
            raise ValueError(
                f"with_agents needs one shared actor that sees no agent id: share_actor={policy.share_actor}, "
                f"actor_agent_id={policy.actor_agent_id} is invalid: allowed share_actor=True, actor_agent_id=False"
            )
        new = type(self)(
            type(policy),
            env,
            buffer_size=1,
            learning_starts=0,
            prioritized=False,
            policy_average=self.policy_average,
            policy_kwargs={k: v for k, v in self.policy_kwargs.items() if k != "num_agents"},
            device=self.device,
        )
        for space in ("observation_space", "action_space"):
            theirs, ours = getattr(new, space), getattr(self, space)
            if theirs != ours:
                same_shape = getattr(theirs, "shape", None) == getattr(ours, "shape", None)
                raise ValueError(
                    f"env's {space} of shape {getattr(theirs, 'shape', theirs)} is invalid for this model: allowed "
                    f"shape {getattr(ours, 'shape', ours)}{' with the same bounds' if same_shape else ''} (an "
                    "observation whose size depends on M cannot serve another number of agents)"
                )
        for name in ("actor", "actor_target", "actor_average"):
            theirs, ours = getattr(new.policy, name), getattr(policy, name)
            if theirs is not None and ours is not None:
                theirs.load_state_dict(ours.state_dict())
        return new

    def learn(
        self: SelfMAT,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "MAT",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMAT:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
