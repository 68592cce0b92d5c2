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
from typing import Any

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
WAYPOINT["policy_kwargs"]["waypoint_reach"] = 0.2
WAYPOINT["demonstrations"]["dagger_rounds"] = 8
WAYPOINT["demonstrations"]["planner_kwargs"] = {"position_noise": 0.5}
# ``waypoint`` with a teacher whose objective weights the UE energy more, (f^e)^3 f^u / E^4, over a finer
# candidate set (6 rings of 36 headings): a little less f^e, less UE energy.
ENERGY: dict[str, Any] = copy.deepcopy(WAYPOINT)
ENERGY["demonstrations"]["planner_kwargs"].update(fairness_weight=3.0, energy_weight=4.0, rings=6, directions=36)
# Reinforcement learning alone, no demonstrations and no planner (docs/experiments.md, "RL alone"). The scenario
# gains the coverage observation (what each UAV would cover from probe points around it, and where the other
# UAVs are), the slot t / T (the horizon is fixed, so values depend on the slots left) and Cartesian actions
# (the move itself, no heading seam). One parameter-shared relative waypoint actor: its output shifts the own
# position in logit space (0 hovers), so every point it picks lies in the area and no move is refused at a
# wall; twin layer-normalized critics of [128, 128] with target smoothing (MATD3, Ackermann et al. 2019);
# 4 env copies, batch 128; sigma 0.3 decaying per episode to a floor of 0.05.
RL: dict[str, Any] = {
    **copy.deepcopy(FAST),
    "num_envs": 4,
    "batch_size": 128,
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
        "waypoint_reach": 0.2,
        "waypoint_relative": True,
        "action_encoding": "cartesian",
    },
}
RL_EPISODES = 2000  # training episodes over the 4 copies

DEMO_EPISODES = 1000  # RL episodes after the demonstrations (680 episodes over the 4 copies)

PRESETS: dict[str, dict[str, Any]] = {
    "paper": PAPER,
    "fast": FAST,
    "demo": DEMO,
    "robust": ROBUST,
    "waypoint": WAYPOINT,
    "energy": ENERGY,
    "rl": RL,
}
DEFAULT_PRESET = "waypoint"


def preset(name: str) -> dict[str, Any]:
    """A deep copy of preset ``name``: ``num_envs`` for :func:`~sb3_mat.envs.make_vec_env`, ``demonstrations`` (if
    any) for :func:`~sb3_mat.training.learn_from_demonstrations`, the rest for ``MAT``."""
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is unknown: allowed one of {sorted(PRESETS)}")
    return copy.deepcopy(PRESETS[name])


def paper_kwargs() -> dict[str, Any]:
    """MAT's keyword arguments of the paper preset (without ``num_envs``)."""
    kwargs = preset("paper")
    kwargs.pop("num_envs")
    return kwargs


def total_timesteps(episodes: int, num_uavs: int, num_slots: int = 20) -> int:
    """SB3 timesteps for ``episodes`` episodes over all env copies: one episode is T slots of M sub-envs."""
    return episodes * num_slots * num_uavs


__all__ = [
    "DEFAULT_PRESET",
    "DEMO",
    "DEMO_EPISODES",
    "ENERGY",
    "FAST",
    "PAPER",
    "PAPER_EPISODES",
    "PRESETS",
    "RL",
    "RL_EPISODES",
    "ROBUST",
    "WAYPOINT",
    "paper_kwargs",
    "preset",
    "total_timesteps",
]
