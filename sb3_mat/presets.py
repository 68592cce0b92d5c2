"""Hyperparameter presets of MAT and the registered scenarios.

``paper`` is the paper's Section IV / Table III exactly; ``fast`` is this project's RL-only setting for
training on a CPU; ``demo`` is ``fast`` learning from the ROLLOUT planner's demonstrations first;
``robust`` is ``demo`` with ROLLOUT planning for its imitator's position errors; ``waypoint``, the default,
is ``robust`` with actors that output the point to fly to, which imitate their teacher to a few decimetres;
``energy`` is ``waypoint`` with a teacher that weights the UE energy more (see the README for how each was
chosen and what each change measured).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sb3_mat.envs.config import MecConfig
    from sb3_mat.mat import MAT

PAPER_EPISODES = 3000  # e^max

# The paper: hidden [400, 300, 200, 200] for actor and critic, actor lr 3e-5, critic lr 1e-4,
# Adam, gamma 0.95, batch 256, tau 0.01, buffer 1e5, PER (0.6, 0.4, 0.001), N(0, 1) noise
# decaying by 0.9995, one env, one update per slot.
PAPER: dict[str, Any] = {
    "num_envs": 1,
    "learning_rate": 1e-4,
    "actor_learning_rate": 3e-5,
    "buffer_size": 100_000,
    "batch_size": 256,
    "tau": 0.01,
    "gamma": 0.95,
    "learning_starts": 256,
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_sigma": 1.0,
    "noise_decay": 0.9995,
    "noise_decay_unit": "step",
    "prioritized": True,
    "replay_buffer_kwargs": {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3},
    "policy_kwargs": {"net_arch": [400, 300, 200, 200]},
}

# The RL-only setting: 4 env copies (the paper's 3000 episodes are 15,000 VecEnv steps and as
# many updates), [256, 256] networks, the usual DDPG learning rates, rewards scaled into O(1) in the
# replay, and less exploration noise (sigma 0.5, x 0.999 per step). It is what measured best among
# the variants tried (README, "Training"), not a tuned optimum.
FAST: dict[str, Any] = {
    "num_envs": 4,
    "learning_rate": 1e-3,
    "actor_learning_rate": 1e-3,
    "buffer_size": 100_000,
    "batch_size": 256,
    "tau": 0.01,
    "gamma": 0.95,
    "learning_starts": 2000,
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_sigma": 0.5,
    "noise_decay": 0.999,
    "noise_decay_unit": "step",
    "prioritized": True,
    "replay_buffer_kwargs": {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3, "reward_scale": 0.01},
    "policy_kwargs": {"net_arch": [256, 256]},
}

# ``fast`` plus learning from demonstrations of the ROLLOUT planner (not in the paper; DDPGfD, Nair et al.
# 2018; DART, Laskey et al. 2017; DAgger, Ross et al. 2011): the planner's episodes, clean and with
# N(0, noise) on the flown actions, fill the replay and a demonstration set; the actors are pretrained by
# behaviour cloning (the critics by TD on the replay), then ``dagger_rounds`` times the model flies with
# the planner labelling the states it visits and pretraining goes on, and the stage whose deterministic
# policy scores the highest validation return is kept; the RL phase starts learning at once (the replay
# is full of demonstrations), keeps a behaviour-cloning term (``demo_coef``) in the actor loss and
# explores with a constant sigma.
DEMO: dict[str, Any] = {
    **copy.deepcopy(FAST),
    "learning_starts": 0,
    "actor_learning_rate": 1e-4,
    "demo_coef": 5.0,
    "noise_sigma": 0.1,
    "noise_decay": 1.0,
    "target_policy_noise": 0.2,
    "target_noise_clip": 0.5,
    "demonstrations": {
        "planner": "ROLLOUT",
        "clean_episodes": 5,
        "noisy_episodes": 15,
        "noise": 0.05,
        "pretrain_steps": 3000,
        "pretrain_learning_rate": 1e-3,
        "dagger_rounds": 15,
        "dagger_episodes": 10,
        "dagger_steps": 1500,
        "select_episodes": 2,
    },
}
# ``demo`` with a teacher planned for an imitator's position errors: ROLLOUT counts a UE as served with
# the probability that a UAV missing its point by N(0, 1.5^2) m per axis still covers it (README,
# "Training"), so its plan keeps UEs off the edge of coverage, where the imitator's 1-3 m errors lose them.
ROBUST: dict[str, Any] = copy.deepcopy(DEMO)
ROBUST["demonstrations"]["planner_kwargs"] = {"position_noise": 1.5}
# ``robust`` with waypoint actors (``policy_kwargs`` ``waypoint_reach`` = d^max / L of the paper scenario): each
# actor outputs the point to fly to and the move toward it is the action, so an actor off its path needs no
# other output to get back, and the cloning loss is the squared error of the moves (``demo_loss="move"``).
# They fly within 0.2-0.4 m of their teacher's points after a few DAgger rounds (the polar actors 1-3 m), so
# the teacher plans for errors of 0.5 m and 8 rounds are enough.
WAYPOINT: dict[str, Any] = copy.deepcopy(ROBUST)
WAYPOINT["demo_loss"] = "move"
WAYPOINT["waypoint"] = True  # the head's reach d^max / L and encoding come from the scenario (Preset.mat_kwargs)
WAYPOINT["demonstrations"]["dagger_rounds"] = 8
WAYPOINT["demonstrations"]["planner_kwargs"] = {"position_noise": 0.5}
# ``waypoint`` with a teacher whose objective weights the UE energy more, (f^e)^3 f^u / E^4, over a finer
# candidate set (6 rings of 36 headings): a little less f^e, less UE energy.
ENERGY: dict[str, Any] = copy.deepcopy(WAYPOINT)
ENERGY["demonstrations"]["planner_kwargs"].update(fairness_weight=3.0, energy_weight=4.0, rings=6, directions=36)
# The learner of reinforcement learning alone, no demonstrations and no planner (docs/experiments.md, "RL alone"; the
# ``rl`` preset is it with the two changes below). The scenario
# gains the coverage observation (what each UAV would cover from probe points around it, and where the other
# UAVs are), the slot t / T (the horizon is fixed, so values depend on the slots left) and Cartesian actions
# (the move itself, no heading seam). One parameter-shared relative waypoint actor: its output shifts the own
# position in logit space (0 hovers), so every point it picks lies in the area and no move is refused at a
# wall; twin layer-normalized critics of [128, 128] with target smoothing (MATD3, Ackermann et al. 2019);
# 4 env copies, batch 128; sigma 0.3 decaying per episode to a floor of 0.05; gamma 0.99, not the paper's 0.95:
# the last of the 20 slots then weighs 0.83 of the first in a value (0.38 at 0.95), and a move whose gain comes
# slots later, as flying on to UEs served less, is worth learning (docs/experiments.md, "A longer horizon").
_RL_PLAIN: dict[str, Any] = {
    **copy.deepcopy(FAST),
    "num_envs": 4,
    "batch_size": 128,
    "gamma": 0.99,
    "env_kwargs": {"obs_coverage": True, "obs_time": True, "action_encoding": "cartesian"},
    "noise_sigma": 0.3,
    "noise_decay": 0.995,
    "noise_decay_unit": "episode",
    "noise_min_sigma": 0.05,
    "policy_delay": 2,
    "target_policy_noise": 0.2,
    "target_noise_clip": 0.5,
    "policy_kwargs": {
        "net_arch": {"pi": [256, 256], "qf": [128, 128]},
        "share_actor": True,
        "n_critics": 2,
        "critic_layer_norm": True,
        "waypoint_relative": True,
    },
    "waypoint": True,
}
# ``rl`` adds two changes to that learner (docs/experiments.md, "Reward centering"). Reward centering (Naik et al.
# 2024): the critics learn r - r_bar, so the values lose their large slot-dependent part (its spread over the visited
# states drops ninefold, to 7 times the critic's action gap); alone it lifts the paper's return above GREEDY's but
# lands on a policy that hovers over dense UEs (f^e 0.68, energy 0.64x RANDOM's). And a reward that weights fairness
# more, f^u (f^e)^2 / mean(E) (``fairness_exponent`` 2, opt-in, not the paper's eq. 26).
RL: dict[str, Any] = copy.deepcopy(_RL_PLAIN)
RL["reward_centering"] = 1e-3
RL["env_kwargs"]["fairness_exponent"] = 2.0
# The ``rl`` learner before reward centering and the fairness exponent, for any UE layout (train it on a random-layout
# scenario, e.g. ``UavMec-M3-random-v0``): the observation
# leaves out the paper's S_n / T block of one entry per UE (``obs_served=False``), so what a UAV sees, its own
# position and slot, the coverage sums around it and the other UAVs, has the same size for any N and does not
# change when the UEs are listed in another order (docs/experiments.md, "Layouts never seen"). It keeps the paper's
# gamma 0.95, with which it was first trained and measured (at 0.99, rl_sweep's rl-any-gamma99, f^e on held-out
# layouts is about 0.03 higher: docs/experiments.md, "A longer horizon on random layouts").
RL_ANY: dict[str, Any] = copy.deepcopy(_RL_PLAIN)
RL_ANY["env_kwargs"]["obs_served"] = False
RL_ANY["gamma"] = 0.95
# The ``rl`` preset's learner for any layout and any number of UAVs (train it on ``UavMec-M<M>-random-v0``): no S_n
# block (``obs_served=False``) and the other UAVs seen as sums over the probe points (``obs_others="probes"``: how
# crowded each probe is by the other UAVs, and the own load's f^u weight) instead of one entry per UAV, and a shared
# actor that sees no agent id (``actor_agent_id=False``): nothing it sees or holds depends on N or M, so a policy
# trained with 3 UAVs flies 4 (``sb3-mat evaluate --heldout 20 --num-uavs 4``; docs/experiments.md, "Any number of
# UAVs").
RL_ANY_M: dict[str, Any] = copy.deepcopy(RL)
RL_ANY_M["env_kwargs"].update(obs_served=False, obs_others="probes")
RL_ANY_M["policy_kwargs"]["actor_agent_id"] = False
# ``rl`` whose critics see what each move reaches (docs/experiments.md, "Critics that see what a move reaches, and
# fairness weighted more"): the 24 nearest UEs as tokens (``obs_nearest_ues``: offset, S_n / T, f^e weight, covered by
# another UAV), seen by the actor through a DeepSets encoder (``set_encoder``) and by the critics as how many of them
# each agent's move ends within R^max of, and what they hold (``critic_reach``, smooth in the action). With that the
# UAVs cover nearly as many UEs a slot as GREEDY, and ``fairness_exponent`` 4 buys the fairness back.
RL_REACH: dict[str, Any] = copy.deepcopy(RL)
RL_REACH["env_kwargs"].update(obs_nearest_ues=24, fairness_exponent=4.0)
RL_REACH["policy_kwargs"].update(set_encoder="nearest_ues", critic_reach="nearest_ues")
# ``rl-reach`` learning what evaluation scores (docs/experiments.md, "What the learned reward ranks" and "The episode's
# objective as the reward"): each slot's reward is what it adds to the episode's objective, ``f^u_T (f^e_T)^4`` over
# the episode's mean UE energy squared (``reward_horizon="episode"``, ``reward_energy_exponent`` 2, made dimensionless
# by a mean task's local energy), so an episode's rewards sum to that objective. Its rewards are smaller than the
# slot-level ones (about 1 / T, times (E_ref / E) for the square), so the replay scales them by 0.08, not 0.01.
RL_EPISODE: dict[str, Any] = copy.deepcopy(RL_REACH)
RL_EPISODE["env_kwargs"].update(reward_horizon="episode", fairness_exponent=4.0, reward_energy_exponent=2.0)
RL_EPISODE["replay_buffer_kwargs"]["reward_scale"] = 0.08
# ``rl-episode`` with the mean UE energy cubed, ``f^u_T (f^e_T)^4 / E^3``: the 4-UAV RL-only checkpoints (f^e 0.909 at
# 0.60x RANDOM's energy over 5 seeds; docs/experiments.md, "The M = 4 bar over 5 seeds").
RL_EPISODE_E3: dict[str, Any] = copy.deepcopy(RL_EPISODE)
RL_EPISODE_E3["env_kwargs"]["reward_energy_exponent"] = 3.0
RL_EPISODE_E3["replay_buffer_kwargs"]["reward_scale"] = 0.04
# ``rl-episode`` on the objective of the ``energy`` preset's teacher, ``(f^e_T)^3 f^u_T / E^4``: the UE energy weighted
# more (GREEDY's with 3 UAVs), f^e less.
RL_EPISODE_ENERGY: dict[str, Any] = copy.deepcopy(RL_EPISODE)
RL_EPISODE_ENERGY["env_kwargs"].update(fairness_exponent=3.0, reward_energy_exponent=4.0)
RL_EPISODE_ENERGY["replay_buffer_kwargs"]["reward_scale"] = 0.04
# ``rl-episode-energy`` exploring with noise on the actors' weights (``parameter_noise``, Plappert et al. 2018) and two
# gradient steps per env step: the shipped M = 3 RL-only checkpoints. It raises the learned objective on 4 of 5 seeds,
# and 4 of 5 seeds now serve a southern corner, one still leaves both unserved (f^e 0.846 at 0.68x RANDOM's energy over
# 5 seeds); docs/experiments.md, "Parameter noise and two gradient steps".
RL_EPISODE_ENERGY_PN: dict[str, Any] = copy.deepcopy(RL_EPISODE_ENERGY)
RL_EPISODE_ENERGY_PN.update(parameter_noise=True, gradient_steps=2)
# ``rl-episode-energy-pn`` whose fairness exponent starts at 4 and falls to 2.95 over each env copy's first 125
# episodes (``fairness_schedule``: the kind of path that serves every UE is found at 4, the energy weighted more
# within it), flying a running average of the actors' weights when deterministic (``policy_average`` 0.001, about
# each copy's last 25 episodes): the shipped M = 3 RL-only checkpoints, 3000 episodes (docs/experiments.md, "A running
# average of the actors' weights").
RL_EPISODE_ENERGY_AVG: dict[str, Any] = copy.deepcopy(RL_EPISODE_ENERGY_PN)
RL_EPISODE_ENERGY_AVG["env_kwargs"].update(fairness_exponent=2.95, fairness_schedule=(4.0, 125))
RL_EPISODE_ENERGY_AVG["policy_average"] = 0.001
# ``rl-reach``'s tokens and critics with ``rl-any-m``'s view (nothing per UE or per UAV beyond the tokens, no agent id):
# one policy for any layout, any N and any M; train it on ``UavMec-M<M>-random-v0``.
RL_ANY_REACH: dict[str, Any] = copy.deepcopy(RL_ANY_M)
RL_ANY_REACH["env_kwargs"].update(obs_nearest_ues=24, fairness_exponent=4.0)
RL_ANY_REACH["policy_kwargs"].update(set_encoder="nearest_ues", critic_reach="nearest_ues")
# ``rl-any-reach`` learning the episode's objective ``f^u_T (f^e_T)^4 / E^3`` (``reward_horizon="episode"``, as
# ``rl-episode-e3``), exploring with noise on the actors' weights and taking two gradient steps per env step (as
# ``rl-episode-energy-pn``), 2000 episodes: the random-layout RL-only checkpoints shipped before ``rl-any-episode-n8``'s.
# On the 20 held-out layouts it flies fairer than GREEDY planned per layout (f^e 0.922 against 0.915 over 3 seeds) at
# 0.86x RANDOM's energy (GREEDY: 0.73x); docs/experiments.md, "Parameter noise and two gradient steps on random layouts".
RL_ANY_EPISODE: dict[str, Any] = copy.deepcopy(RL_ANY_REACH)
RL_ANY_EPISODE["env_kwargs"].update(reward_horizon="episode", fairness_exponent=4.0, reward_energy_exponent=3.0)
RL_ANY_EPISODE["replay_buffer_kwargs"]["reward_scale"] = 0.04
RL_ANY_EPISODE.update(parameter_noise=True, gradient_steps=2)
# ``rl-any-episode`` over 8 env copies, not 4: twice the samples per update (train it for twice the episodes, 4000, for
# the same updates): the shipped random-layout RL-only checkpoints (``anym/``). Refined at flight time
# (``CoverageRefined``) they fly the held-out layouts fairer than GREEDY planned per layout at less energy, f^e 0.928 at
# 0.724x RANDOM's against 0.915 at 0.732x (docs/experiments.md, "The 8-copy recipe, shipped").
RL_ANY_EPISODE_N8: dict[str, Any] = copy.deepcopy(RL_ANY_EPISODE)
RL_ANY_EPISODE_N8["num_envs"] = 8
# ``rl-any`` with pointer actors over the coverage observation's probe points (``policy_kwargs`` ``pointer``, filled
# in from the scenario by Preset.mat_kwargs): one small network scores each probe from its two sums, its offset, the
# slot and the other UAVs' offsets, and the UAV flies toward the softmax-weighted mean of the probes.
RL_POINTER: dict[str, Any] = copy.deepcopy(RL_ANY)
RL_POINTER["waypoint"] = False
del RL_POINTER["policy_kwargs"]["waypoint_relative"]
RL_POINTER["policy_kwargs"].update(
    net_arch={"pi": [64, 64], "qf": [128, 128]}, pointer="coverage", action_encoding="cartesian"
)

# ``rl-any``'s observation and actors, taught by GREEDY on random layouts (train it on ``UavMec-M<M>-random-v0``):
# every demonstration episode is a new layout, GREEDY planned for it from the env's state
# (:class:`~sb3_mat.baselines.PlannerPerLayout`), so the planner needs no S_n in the observation; cloning with the
# moves' squared error, DART noise, 8 DAgger rounds (the imitator flies, GREEDY labels), the validated stage kept;
# then RL at gamma 0.99 with a cloning term, as ``demo``. Measured on the held-out layouts, the cloned policy is
# the better one (400 RL episodes lowered f^e by 0.003-0.039 in 5 of 6 runs), so the shipped runs validate only at
# the start of RL and keep that policy as best_model (docs/experiments.md, "GREEDY's demonstrations").
DEMO_ANY: dict[str, Any] = copy.deepcopy(RL_ANY)
DEMO_ANY.update(
    gamma=0.99,
    learning_starts=0,
    actor_learning_rate=1e-4,
    demo_coef=5.0,
    demo_loss="move",
    noise_sigma=0.1,
    noise_decay=1.0,
    demonstrations={
        "planner": "GREEDY",
        "clean_episodes": 10,
        "noisy_episodes": 30,
        "noise": 0.05,
        "pretrain_steps": 3000,
        "pretrain_learning_rate": 1e-3,
        "dagger_rounds": 8,
        "dagger_episodes": 10,
        "dagger_steps": 1000,
        "select_episodes": 5,
    },
)
# ``demo-any``'s recipe (GREEDY on every training layout, DAgger, then RL with a cloning term) for ``rl-any-reach``'s
# view, actors and critics: the tokens hold what GREEDY decides on (each nearby UE's exact offset, S_n and whether
# another UAV covers it), which ``rl-any``'s probe sums blur (docs/experiments.md, "GREEDY's demonstrations for an
# actor that sees the UEs"). Flies any N and M.
DEMO_ANY_REACH: dict[str, Any] = copy.deepcopy(RL_ANY_REACH)
DEMO_ANY_REACH.update({k: copy.deepcopy(v) for k, v in DEMO_ANY.items() if k not in ("env_kwargs", "policy_kwargs")})

# ``policy_kwargs`` that a preset names and :meth:`Preset.mat_kwargs` builds for the scenario: key -> (the name, the
# builder in :mod:`sb3_mat.envs.uav_mec_v0`).
FROM_SCENARIO = {
    "pointer": ("coverage", "coverage_pointer"),
    "set_encoder": ("nearest_ues", "nearest_ue_encoder"),
    "critic_reach": ("nearest_ues", "nearest_ue_reach"),
    "critic_probes": ("coverage", "coverage_probes"),
}
# The fields of a preset's flat form that are not MAT keywords.
PRESET_FIELDS = ("num_envs", "env_kwargs", "demonstrations", "waypoint")


@dataclass(frozen=True)
class Preset:
    """A training recipe, typed: what :func:`sb3_mat.training.train` builds a run from.

    :param name: the preset's name.
    :param num_envs: env copies (:func:`~sb3_mat.envs.make_vec_env`).
    :param mat: keyword arguments of the algorithm (``policy_kwargs`` included).
    :param env_kwargs: the scenario's view (``MecConfig`` fields: observation blocks, action encoding).
    :param demonstrations: the recipe of :func:`sb3_mat.imitation.learn_from_demonstrations`, or None (RL alone).
    :param waypoint: the actors are waypoint actors whose geometry (reach d^max / L, action encoding) is the
        scenario's (:func:`sb3_mat.envs.geometry.waypoint_kwargs`), filled in by :meth:`mat_kwargs`.
    """

    name: str
    num_envs: int
    mat: Mapping[str, Any]
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    demonstrations: Mapping[str, Any] | None = None
    waypoint: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.num_envs, bool) or not isinstance(self.num_envs, int) or self.num_envs < 1:
            raise ValueError(f"preset {self.name!r}: num_envs={self.num_envs!r} is invalid: allowed an integer >= 1")
        for key in ("mat", "env_kwargs"):
            if not isinstance(getattr(self, key), Mapping):
                raise ValueError(f"preset {self.name!r}: {key}={getattr(self, key)!r} is invalid: allowed a mapping")
        if self.demonstrations is not None and not isinstance(self.demonstrations, Mapping):
            raise ValueError(f"preset {self.name!r}: demonstrations={self.demonstrations!r} is invalid: allowed a mapping")
        if not isinstance(self.waypoint, bool):
            raise ValueError(f"preset {self.name!r}: waypoint={self.waypoint!r} is invalid: allowed True or False")

    @classmethod
    def from_dict(cls, name: str, mapping: Mapping[str, Any]) -> Preset:
        """From the flat form: MAT keywords plus :data:`PRESET_FIELDS` (``num_envs`` required)."""
        flat: dict[str, Any] = copy.deepcopy(dict(mapping))
        if "num_envs" not in flat:
            raise ValueError(f"preset {name!r} has no num_envs: allowed a mapping with num_envs and MAT's keywords")
        return cls(
            name=name,
            num_envs=flat.pop("num_envs"),
            env_kwargs=flat.pop("env_kwargs", None) or {},
            demonstrations=flat.pop("demonstrations", None),
            waypoint=flat.pop("waypoint", False),
            mat=flat,
        )

    def to_dict(self) -> dict[str, Any]:
        """The flat form (a deep copy): MAT keywords plus the preset fields that are set."""
        flat: dict[str, Any] = {**copy.deepcopy(dict(self.mat)), "num_envs": self.num_envs}
        if self.env_kwargs:
            flat["env_kwargs"] = copy.deepcopy(dict(self.env_kwargs))
        if self.demonstrations is not None:
            flat["demonstrations"] = copy.deepcopy(dict(self.demonstrations))
        if self.waypoint:
            flat["waypoint"] = True
        return flat

    def with_overrides(self, overrides: Mapping[str, Any] | None) -> Preset:
        """A copy with ``overrides`` (flat: a key replaces the preset's, a whole mapping at a time)."""
        return Preset.from_dict(self.name, {**self.to_dict(), **copy.deepcopy(dict(overrides or {}))})

    @property
    def algorithm(self) -> type[MAT]:
        """:class:`~sb3_mat.imitation.MATfD` for a preset with demonstrations or a cloning term, else MAT."""
        if self.demonstrations is not None or "demo_coef" in self.mat:
            from sb3_mat.imitation import MATfD

            return MATfD
        from sb3_mat.mat import MAT

        return MAT

    def cost(self, episodes: int) -> str:
        """What training with this preset costs, in words: ``episodes`` counts the RL episodes; a demonstration
        preset flies its planner's episodes and DAgger rounds first."""
        line = f"{self.name}: {episodes} RL episodes over {self.num_envs} env copies"
        demos = self.demonstrations
        if demos is None:
            return line + " (no demonstrations)"
        per_copy = demos["clean_episodes"] + demos["noisy_episodes"] + demos["dagger_rounds"] * demos["dagger_episodes"]
        updates = demos["pretrain_steps"] + demos["dagger_rounds"] * demos["dagger_steps"]
        return (
            f"{line}, after learning from {demos['planner']}'s demonstrations: {self.num_envs * per_copy} more episodes "
            f"(planned, then {demos['dagger_rounds']} DAgger rounds) and {updates} cloning updates, not counted in "
            "--episodes"
        )

    def mat_kwargs(self, config: MecConfig) -> dict[str, Any]:
        """The algorithm's keyword arguments for a scenario: a waypoint head gets the scenario's geometry, and the policy
        the env's ``action_encoding``, unless ``policy_kwargs`` set them explicitly (then they must fit)."""
        kwargs = copy.deepcopy(dict(self.mat))
        policy = kwargs.setdefault("policy_kwargs", {})
        if self.waypoint:
            from sb3_mat.envs.geometry import waypoint_kwargs

            for key, value in waypoint_kwargs(config).items():
                policy.setdefault(key, value)
        from sb3_mat.envs import uav_mec_v0

        for key, (name, builder) in FROM_SCENARIO.items():  # a name in a preset -> the scenario's geometry
            if policy.get(key) == name:
                policy[key] = getattr(uav_mec_v0, builder)(config)
        # how the actions write moves (waypoint and pointer actors, the critics' probes and reach): the env's own, never
        # the policy's default where the scenario writes them otherwise
        encoding = policy.setdefault("action_encoding", config.action_encoding)
        if encoding != config.action_encoding:
            raise ValueError(
                f"policy_kwargs action_encoding={encoding!r} does not fit the scenario: allowed {config.action_encoding!r}, "
                "the env's action_encoding"
            )
        reach = policy.get("waypoint_reach")
        if reach is not None and abs(reach - config.max_flight / config.side_length) > 1e-9:
            raise ValueError(
                f"policy_kwargs waypoint_reach={reach!r} does not fit the scenario: allowed d^max / L = "
                f"{config.max_flight / config.side_length:g}"
            )
        return kwargs


PRESETS: dict[str, Preset] = {
    name: Preset.from_dict(name, flat)
    for name, flat in {
        "paper": PAPER,
        "fast": FAST,
        "demo": DEMO,
        "robust": ROBUST,
        "waypoint": WAYPOINT,
        "energy": ENERGY,
        "rl": RL,
        "rl-plain": _RL_PLAIN,
        "rl-any": RL_ANY,
        "rl-pointer": RL_POINTER,
        "rl-any-m": RL_ANY_M,
        "rl-reach": RL_REACH,
        "rl-episode": RL_EPISODE,
        "rl-episode-e3": RL_EPISODE_E3,
        "rl-episode-energy": RL_EPISODE_ENERGY,
        "rl-episode-energy-pn": RL_EPISODE_ENERGY_PN,
        "rl-episode-energy-avg": RL_EPISODE_ENERGY_AVG,
        "rl-any-reach": RL_ANY_REACH,
        "rl-any-episode": RL_ANY_EPISODE,
        "rl-any-episode-n8": RL_ANY_EPISODE_N8,
        "demo-any-reach": DEMO_ANY_REACH,
        "demo-any": DEMO_ANY,
    }.items()
}
DEFAULT_PRESET = "waypoint"


def get_preset(name: str) -> Preset:
    """The typed preset ``name``."""
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is unknown: allowed one of {sorted(PRESETS)}")
    return PRESETS[name]


def preset(name: str) -> dict[str, Any]:
    """Preset ``name`` in its flat form, a deep copy: ``num_envs`` for :func:`~sb3_mat.envs.make_vec_env`,
    ``env_kwargs`` for the scenario, ``demonstrations`` (if any) for :func:`~sb3_mat.imitation.learn_from_demonstrations`,
    ``waypoint`` (if set) for :meth:`Preset.mat_kwargs`, the rest for ``MAT``."""
    return get_preset(name).to_dict()


def paper_kwargs() -> dict[str, Any]:
    """MAT's keyword arguments of the paper preset (without ``num_envs``)."""
    return copy.deepcopy(dict(get_preset("paper").mat))


def total_timesteps(episodes: int, num_uavs: int, num_slots: int = 20) -> int:
    """SB3 timesteps for ``episodes`` episodes over all env copies: one episode is T slots of M sub-envs."""
    return episodes * num_slots * num_uavs


__all__ = [
    "DEFAULT_PRESET",
    "DEMO",
    "DEMO_ANY",
    "ENERGY",
    "FAST",
    "PAPER",
    "PAPER_EPISODES",
    "PRESETS",
    "PRESET_FIELDS",
    "RL",
    "RL_ANY",
    "RL_POINTER",
    "ROBUST",
    "WAYPOINT",
    "Preset",
    "get_preset",
    "paper_kwargs",
    "preset",
    "total_timesteps",
]
