"""RL-only variants of MAT over training seeds: one table of f^e, f^u and UE energy / RANDOM at T.

Each variant is a preset plus MAT overrides (and ``env_kwargs`` for the scenario). Every (variant, seed)
run trains with :func:`sb3_mat.training.train` into ``<folder>/<variant>/mat/<env>_<N>``, validating every
``--eval-every`` episodes of each env copy for ``best_model.zip`` as ``sb3-mat train`` does, and its best
model (the final one without validation; the final one too, as ``final_*``) is then flown for
``--eval-episodes`` seeded deterministic episodes (reset seeds 0, 1, ...; the same as ``sb3-mat evaluate``).
RANDOM flies the same episodes for the energy ratio. The table gives, per
variant, the mean over training seeds and the half-width of a t-based 95% interval, and the median
wall time of one run. Runs go ``--jobs`` at a time in worker processes (one torch thread each).

    python scripts/rl_sweep.py --env UavMec-M3-v0 --variants rl --seeds 0 1 2 --episodes 1000
    python scripts/rl_sweep.py --list        # the variants

Results: ``<folder>/sweep_<env>.json`` (every run, rewritten as each run ends) and a markdown table on stdout.
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np


def _episode(
    preset: str,
    fairness: float,
    energy: float,
    reward_scale: float | None,
    env_kwargs: dict[str, Any] | None = None,
    **changes: Any,
) -> tuple[str, dict[str, Any]]:
    """A variant of ``preset`` learning ``f^u_T (f^e_T)^fairness / E^energy`` slot by slot (``reward_horizon``
    "episode"), its replay's rewards scaled by ``reward_scale``, or (None) divided by a running std of the return
    (``normalize_reward``); ``env_kwargs`` are further scenario settings, ``changes`` further MAT keywords."""
    env = {"reward_horizon": "episode", "fairness_exponent": fairness, "reward_energy_exponent": energy}
    env.update(env_kwargs or {})
    scale = {"normalize_reward": True} if reward_scale is None else {"reward_scale": reward_scale}
    replay = {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3, **scale}
    return preset, {"env_kwargs": env, "replay_buffer_kwargs": replay, **changes}


# Each variant: (preset, changes). A change replaces a MAT keyword of the preset; "env_kwargs" and "policy_kwargs"
# update the preset's mappings entry by entry, and an entry set to None removes it. A to H are the probes of
# docs/experiments.md ("RL alone"), written as ablations of the rl preset as it was then (H, now rl-gamma95: the
# paper's gamma 0.95, which every variant measured before rl-gamma99 keeps), on rl-plain: the rl preset before
# reward centering and the fairness exponent.
_NO_TIME = {"obs_time": None}
_G95 = {"gamma": 0.95}
_G2_PN = {"gradient_steps": 2, "parameter_noise": True}  # rl-episode-energy-pn's two changes
# GREEDY's demonstrations in the replay only: the critics learn from its transitions, the actors clone nothing
_GREEDY_REPLAY = {
    "planner": "GREEDY", "clean_episodes": 10, "noisy_episodes": 30, "noise": 0.05, "pretrain_steps": 0,
    "pretrain_learning_rate": 1e-3, "dagger_rounds": 0, "dagger_episodes": 0, "dagger_steps": 0, "select_episodes": 0,
}  # fmt: skip
# token pointer actors in place of relative waypoint actors (policy_kwargs token_pointer)
_TOKEN_POINTER = {
    "waypoint_relative": None,
    "token_pointer": True,
    "action_encoding": "cartesian",
    "net_arch": {"pi": [64, 64], "qf": [128, 128]},
}


def _fs4(fairness: float, schedule: Any = (4.0, 125), preset: str = "rl-reach", **changes: Any) -> tuple[str, dict[str, Any]]:
    """``rl-reach-episode-e4-g2-pn`` (rl-episode-energy-pn; or ``preset`` learning the same) ending at fairness
    exponent ``fairness`` by ``fairness_schedule`` ``schedule`` (default: starting at 4 and falling linearly over each
    copy's first 125 episodes); ``changes`` further MAT keywords."""
    return _episode(preset, fairness, 4.0, 0.04, env_kwargs={"fairness_schedule": schedule}, **{**_G2_PN, **changes})


def _fs4_two_phase(fairness: float) -> tuple[str, dict[str, Any]]:
    """``-fs4`` (4 falling to 3 over each copy's first 125 episodes), then 3 falling to ``fairness`` by its episode 375:
    the kind of path chosen at 3, then the objective moving toward energy."""
    return _fs4(fairness, schedule=((0, 4.0), (125, 3.0), (375, fairness)))


VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "paper": ("paper", {}),
    "fast": ("fast", {}),
    # A: coverage and Cartesian actions, absolute waypoints, [256, 256] critics, 8 copies
    "A": (
        "rl-plain",
        {
            **_G95,
            "num_envs": 8,
            "env_kwargs": _NO_TIME,
            "policy_kwargs": {"net_arch": [256, 256], "waypoint_relative": None, "critic_layer_norm": None},
        },
    ),
    # A with tanh Cartesian actors (no waypoints), 4 copies, batch 256
    "A-tanh": (
        "rl-plain",
        {
            **_G95,
            "batch_size": 256,
            "waypoint": False,
            "env_kwargs": _NO_TIME,
            "policy_kwargs": {"net_arch": [256, 256], "waypoint_relative": None, "critic_layer_norm": None},
        },
    ),
    "B": (
        "rl-plain",
        {**_G95, "num_envs": 8, "env_kwargs": _NO_TIME, "policy_kwargs": {"net_arch": [256, 256], "critic_layer_norm": None}},
    ),
    "C": (
        "rl-plain",
        {
            **_G95,
            "num_envs": 8,
            "gamma": 0.8,
            "env_kwargs": _NO_TIME,
            "policy_kwargs": {"net_arch": [256, 256], "critic_layer_norm": None},
        },
    ),
    "D": (
        "rl-plain",
        {
            **_G95,
            "num_envs": 8,
            "gamma": 0.5,
            "env_kwargs": _NO_TIME,
            "policy_kwargs": {"net_arch": [256, 256], "critic_layer_norm": None},
        },
    ),
    "E": ("rl-plain", {**_G95, "env_kwargs": _NO_TIME, "policy_kwargs": {"critic_layer_norm": None}}),
    "F": (
        "rl-plain",
        {
            **_G95,
            "noise_sigma": 0.5,
            "noise_min_sigma": 0.1,
            "env_kwargs": _NO_TIME,
            "policy_kwargs": {"critic_layer_norm": None},
        },
    ),
    "G": ("rl-plain", {**_G95, "env_kwargs": _NO_TIME}),
    "rl-gamma95": ("rl-plain", {**_G95}),  # H: the rl preset before gamma 0.99
    "rl": ("rl", {}),  # rl-plain with reward centering and fairness_exponent 2 (= rl-center-fe2)
    "rl-plain": ("rl-plain", {}),  # the rl preset before reward centering and the fairness exponent
    "rl-any": ("rl-any", {}),  # rl with an observation of the same size for any N (obs_served=False)
    "rl-pointer": ("rl-pointer", {}),  # rl-any with pointer actors over the probe points
    "rl-any-gamma99": ("rl-any", {"gamma": 0.99}),  # rl-any with the rl preset's longer horizon
    "rl-no-coverage": ("rl-plain", {**_G95, "env_kwargs": {"obs_coverage": None}}),
    "rl-uniform": ("rl-plain", {**_G95, "prioritized": False, "replay_buffer_kwargs": {"reward_scale": 0.01}}),
    # n-step returns (SB3's n_steps): the value of a move reaches its Q target over n slots, not by bootstrapping
    "rl-nstep3": ("rl-plain", {**_G95, "n_steps": 3}),
    "rl-nstep5": ("rl-plain", {**_G95, "n_steps": 5}),
    # a longer horizon: slot T counts 0.83 of slot 1 at gamma 0.99 (0.38 at 0.95)
    "rl-gamma99": ("rl-plain", {"gamma": 0.99}),  # = rl-plain
    # difference rewards (reward_credit="difference"): each UAV learns from what the team gained by its being there
    "rl-diff": ("rl-plain", {**_G95, "env_kwargs": {"reward_credit": "difference"}}),
    "rl-diff-nstep3": ("rl-plain", {**_G95, "n_steps": 3, "env_kwargs": {"reward_credit": "difference"}}),
    # reward centering (Naik et al. 2024): the critics learn r - r_bar, so Q loses its large slot-dependent constant
    "rl-center": ("rl-plain", {"reward_centering": 1e-3}),
    # rl-center learning a reward that weights fairness more: f^u (f^e)^k / mean(E) (fairness_exponent k)
    "rl-center-fe2": ("rl-plain", {"reward_centering": 1e-3, "env_kwargs": {"fairness_exponent": 2.0}}),
    "rl-center-fe3": ("rl-plain", {"reward_centering": 1e-3, "env_kwargs": {"fairness_exponent": 3.0}}),
    # the rl preset exploring with noise correlated in time (AR(1), rho 0.8: a direction kept for about 5 slots)
    "rl-ou": ("rl", {"noise_correlation": 0.8}),
    # the rl preset with exploring starts: half the training episodes start the UAVs anywhere (evaluation: the paper's)
    "rl-es": ("rl", {"env_kwargs": {"random_starts": 0.5}}),
    # the rl preset whose actors regress onto the best of 16 actions the critic scores around theirs (action_search)
    "rl-search": ("rl", {"action_search": 16, "action_search_sigma": 1.0}),
    # the rl preset whose actors climb the critics over the joint action together (FACMAC's centralised gradient)
    "rl-joint": ("rl", {"policy_gradient": "joint"}),
    # the rl preset whose critics also see the coverage sums where each UAV's move ends (critic_probes)
    "rl-reach": ("rl", {"policy_kwargs": {"critic_probes": "coverage"}}),
    # the rl preset with one critic for all agents (share_critic, with an agent id): the agents share the reward, so
    # their critics estimate one team value, and a shared one learns it from every agent's samples
    "rl-shared-critic": ("rl", {"policy_kwargs": {"share_critic": True}}),
    "rl-shared-critic-fe3": ("rl", {"policy_kwargs": {"share_critic": True}, "env_kwargs": {"fairness_exponent": 3.0}}),
    "rl-shared-critic-fe4": ("rl", {"policy_kwargs": {"share_critic": True}, "env_kwargs": {"fairness_exponent": 4.0}}),
    # rl-shared-critic with two gradient steps per env step (the replay ratio doubled)
    "rl-shared-critic-g2": ("rl", {"policy_kwargs": {"share_critic": True}, "gradient_steps": 2}),
    # rl-shared-critic with exploring starts (rl-es): the UAVs start anywhere at half the training resets
    "rl-shared-critic-es": ("rl", {"policy_kwargs": {"share_critic": True}, "env_kwargs": {"random_starts": 0.5}}),
    # the rl preset with action_reg: waypoints beyond one move pulled back within reach (rl-any-m-reg)
    "rl-reg": ("rl", {"action_reg": 1.0}),
    # rl-shared-critic with action_reg: waypoints beyond one move pulled back within reach (rl-any-m-reg)
    "rl-shared-critic-reg": ("rl", {"policy_kwargs": {"share_critic": True}, "action_reg": 1.0}),
    # rl-any-m-ues-reach learning a reward that weights fairness more (f^u (f^e)^4 / mean(E))
    "rl-any-m-ues-reach-fe4": ("rl-any-reach", {}),  # = the rl-any-reach preset
    # the rl preset (rl-shared-critic) with rl-any-m-ues-reach's tokens, encoder and critic_reach, on the fixed layout
    "rl-ues-reach": (
        "rl",
        {
            "env_kwargs": {"obs_nearest_ues": 24},
            "policy_kwargs": {"set_encoder": "nearest_ues", "critic_reach": "nearest_ues"},
        },
    ),
    "rl-ues-reach-fe4": ("rl-reach", {}),  # = the rl-reach preset
    # the rl-reach preset weighting fairness more still (f^u (f^e)^6 / mean(E)): does the gain of 2 -> 4 go on?
    "rl-reach-fe6": ("rl-reach", {"env_kwargs": {"fairness_exponent": 6.0}}),
    # rl-reach (and rl-any-reach) learning the episode's objective slot by slot (reward_horizon="episode"),
    # f^u_T (f^e_T)^k / E^j with E the episode's mean UE energy (reward_energy_exponent j); the replay's reward_scale
    # keeps the rewards the critics see near rl-reach's (the gains are about 1/T of the slot-level rewards, times
    # (E_ref / E)^(j - 1)). e4 is the energy teacher's objective (the `energy` preset's ROLLOUT); e2 and e4 are the
    # rl-episode and rl-episode-energy presets.
    "rl-reach-episode": _episode("rl-reach", 4.0, 1.0, 0.2),
    "rl-reach-episode-e2": _episode("rl-reach", 4.0, 2.0, 0.08),
    "rl-reach-episode-e3": _episode("rl-reach", 4.0, 3.0, 0.04),
    "rl-reach-episode-e4": _episode("rl-reach", 3.0, 4.0, 0.04),
    "rl-reach-episode-e44": _episode("rl-reach", 4.0, 4.0, 0.04),
    "rl-reach-episode-e45": _episode("rl-reach", 3.0, 4.5, 0.03),
    "rl-reach-episode-e5": _episode("rl-reach", 3.0, 5.0, 0.022),
    # the same objectives, the rewards divided by a running std of the return instead of a hand-set scale
    "rl-reach-episode-e2-norm": _episode("rl-reach", 4.0, 2.0, None),
    "rl-reach-episode-e3-norm": _episode("rl-reach", 4.0, 3.0, None),
    "rl-reach-episode-e4-norm": _episode("rl-reach", 3.0, 4.0, None),
    # -e4 with two gradient steps per env step (the replay ratio doubled), or wider critics and batches
    "rl-reach-episode-e4-g2": _episode("rl-reach", 3.0, 4.0, 0.04, gradient_steps=2),
    "rl-reach-episode-e425-g2": _episode("rl-reach", 3.0, 4.25, 0.035, gradient_steps=2),
    # -e4 undiscounted: with gamma 1 an episode's rewards sum to its objective exactly (at 0.99 the last slot's gain
    # weighs 0.83 of the first's)
    "rl-reach-episode-e4-gamma1": _episode("rl-reach", 3.0, 4.0, 0.04, gamma=1.0),
    # -e4 exploring more at the end: the noise floor 0.1 of d^max (2 m), not 0.05
    "rl-reach-episode-e4-floor": _episode("rl-reach", 3.0, 4.0, 0.04, noise_min_sigma=0.1),
    # -e4 with half the target smoothing (sigma 0.1 of d^max = 2 m, clip 5 m; the preset's 4 m is a fifth of R^max)
    "rl-reach-episode-e4-ts": _episode("rl-reach", 3.0, 4.0, 0.04, target_policy_noise=0.1, target_noise_clip=0.25),
    "rl-reach-episode-e4-wide": _episode(
        "rl-reach", 3.0, 4.0, 0.04, batch_size=256, policy_kwargs={"net_arch": {"pi": [256, 256], "qf": [256, 256]}}
    ),
    # -e4 with slower learning: both learning rates 3e-4 (TD3's, Fujimoto et al. 2018), or the actors' 1e-4 alone
    "rl-reach-episode-e4-lr3": _episode("rl-reach", 3.0, 4.0, 0.04, learning_rate=3e-4, actor_learning_rate=3e-4),
    "rl-reach-episode-e4-alr1": _episode("rl-reach", 3.0, 4.0, 0.04, actor_learning_rate=1e-4),
    # -e4 exploring with noise correlated in time (rl-ou's rho 0.8), or with sigma decaying 2.5 times slower (0.998
    # an episode: the floor 0.05 reached after about 900 episodes, not 360)
    "rl-reach-episode-e4-ou": _episode("rl-reach", 3.0, 4.0, 0.04, noise_correlation=0.8),
    "rl-reach-episode-e4-slow": _episode("rl-reach", 3.0, 4.0, 0.04, noise_decay=0.998),
    # -e4 exploring with noise on the actor's weights (parameter_noise; Plappert et al. 2018) at the same sigma schedule
    "rl-reach-episode-e4-pn": _episode("rl-reach", 3.0, 4.0, 0.04, parameter_noise=True),
    # parameter noise on objectives that weight fairness more: f^u (f^e)^4 / E^4 and / E^3
    "rl-reach-episode-e44-pn": _episode("rl-reach", 4.0, 4.0, 0.04, parameter_noise=True),
    "rl-reach-episode-e3-pn": _episode("rl-reach", 4.0, 3.0, 0.04, parameter_noise=True),
    # ... with exploring starts at a quarter of the training resets (the UAVs anywhere in the area)
    "rl-reach-episode-e4-pn-es": _episode(
        "rl-reach", 3.0, 4.0, 0.04, env_kwargs={"random_starts": 0.25}, parameter_noise=True
    ),
    # ... and between -e4-pn's fairness exponent 3 and -e44-pn's 4
    "rl-reach-episode-e4-k325-pn": _episode("rl-reach", 3.25, 4.0, 0.04, parameter_noise=True),
    "rl-reach-episode-e4-k35-pn": _episode("rl-reach", 3.5, 4.0, 0.04, parameter_noise=True),
    # two gradient steps per env step (-e4-g2, which raised J on each of its seeds) with parameter noise, or with
    # fairness weighted a little more (-e4-k325-pn's 3.25, in mode A)
    "rl-reach-episode-e4-g2-pn": _episode("rl-reach", 3.0, 4.0, 0.04, **_G2_PN),
    "rl-reach-episode-e4-k325-g2": _episode("rl-reach", 3.25, 4.0, 0.04, gradient_steps=2),
    # ... and with fairness weighted a little more (-e4-g2-pn's 5 seeds: f^e 0.846 at 0.68x)
    "rl-reach-episode-e4-k325-g2-pn": _episode("rl-reach", 3.25, 4.0, 0.04, **_G2_PN),
    # rl-episode-energy-pn whose fairness exponent starts at 4 (the -e44-pn objective, which serves every UE) and falls
    # linearly to 3 over each copy's first 125 episodes (the first quarter of 2000): fairness_schedule, a curriculum;
    # then the same curriculum ending lower (the basin found at 4, the energy weighted more within it), and with three
    # gradient steps per env step (-e4-g3-pn's: a better optimizer in the basin of the start)
    "rl-reach-episode-e4-g2-pn-fs4": _fs4(3.0),
    "rl-reach-episode-e4-g2-pn-fs4-k25": _fs4(2.5),
    "rl-reach-episode-e4-g2-pn-fs4-k275": _fs4(2.75),
    "rl-reach-episode-e4-g2-pn-fs4-k2875": _fs4(2.875),
    "rl-reach-episode-e4-g3-pn-fs4": _fs4(3.0, gradient_steps=3),
    # ... from 4 to 3 by episode 125, then to 2.875 (2.75, 2.5) by episode 375 of each copy's 500
    "rl-reach-episode-e4-g2-pn-fs4-h2875": _fs4_two_phase(2.875),
    "rl-reach-episode-e4-g2-pn-fs4-h275": _fs4_two_phase(2.75),
    "rl-reach-episode-e4-g2-pn-fs4-h25": _fs4_two_phase(2.5),
    # ... with token pointer actors (policy_kwargs token_pointer) in place of relative waypoint actors
    "rl-reach-episode-e4-g2-pn-fs4-tp": _fs4(3.0, waypoint=False, policy_kwargs=_TOKEN_POINTER),
    # -e4-g2-pn flying a running average of the actors' weights when deterministic (policy_average: 0.001 an
    # update, about the last 25 episodes of each copy at 40 updates an episode)
    "rl-reach-episode-e4-g2-pn-avg": _episode("rl-reach", 3.0, 4.0, 0.04, **_G2_PN, policy_average=0.001),
    # ... and with the fairness exponent's curriculum (-fs4: 4 falling to 3 over each copy's first 125 episodes)
    "rl-reach-episode-e4-g2-pn-fs4-avg": _fs4(3.0, policy_average=0.001),
    # ... ending a little lower (-fs4-avg's 5-seed mean lies on the fairness side of the M = 3 bar)
    "rl-reach-episode-e4-g2-pn-fs4-k295-avg": _fs4(2.95, policy_average=0.001),
    "rl-reach-episode-e4-g2-pn-fs4-k2875-avg": _fs4(2.875, policy_average=0.001),
    # -e4-g2-pn with 8 env copies, not 4: twice the perturbed actors flying at once, half the updates per sample
    "rl-reach-episode-e4-g2-pn-n8": _episode("rl-reach", 3.0, 4.0, 0.04, num_envs=8, **_G2_PN),
    # -e4-g2-pn with three gradient steps per env step
    "rl-reach-episode-e4-g3-pn": _episode("rl-reach", 3.0, 4.0, 0.04, gradient_steps=3, parameter_noise=True),
    # -e4-g2-pn with the networks drawn anew every 5000 updates (reset_interval; Nikishin et al. 2022), at episodes
    # 500, 1000 and 1500 of 2000, the replay kept
    "rl-reach-episode-e4-g2-pn-reset": _episode("rl-reach", 3.0, 4.0, 0.04, **_G2_PN, reset_interval=5000),
    # ... and with fairness weighted a tenth more (-e4-g2-pn's 5-seed mean lies on the energy side of the M = 3 bar)
    "rl-reach-episode-e4-k31-g2-pn": _episode("rl-reach", 3.1, 4.0, 0.04, **_G2_PN),
    # ... and on the M = 4 objective f^u (f^e)^4 / E^3 (-e3)
    "rl-reach-episode-e3-g2-pn": _episode("rl-reach", 4.0, 3.0, 0.04, **_G2_PN),
    "rl-reach-episode-e6": _episode("rl-reach", 3.0, 6.0, 0.012),
    "rl-any-reach-episode": _episode("rl-any-reach", 4.0, 1.0, 0.2),
    "rl-any-reach-episode-e2": _episode("rl-any-reach", 4.0, 2.0, 0.08),
    "rl-any-reach-episode-e4": _episode("rl-any-reach", 3.0, 4.0, 0.04),
    "rl-any-reach-episode-e2-pn": _episode("rl-any-reach", 4.0, 2.0, 0.08, parameter_noise=True),
    # ... and with two gradient steps per env step (rl-episode-energy-pn's two changes, on random layouts)
    "rl-any-reach-episode-e2-g2-pn": _episode("rl-any-reach", 4.0, 2.0, 0.08, **_G2_PN),
    "rl-any-reach-episode-e4-g2-pn": _episode("rl-any-reach", 3.0, 4.0, 0.04, **_G2_PN),
    "rl-any-reach-episode-e3-g2-pn": _episode("rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN),
    # ... over 8 env copies, not 4: twice the samples per update (run at twice the episodes, the same updates)
    "rl-any-reach-episode-e3-g2-pn-n8": _episode("rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, num_envs=8),
    # ... seeing the 48 nearest UEs as tokens, not 24 (at N = 100 the 24 hold about half the UEs a move reaches)
    "rl-any-reach-episode-e3-g2-pn-n8-k48": _episode(
        "rl-any-reach", 4.0, 3.0, 0.04, env_kwargs={"obs_nearest_ues": 48}, **_G2_PN, num_envs=8
    ),
    # ... flying a running average of the actors' weights when deterministic (policy_average, as -e4-g2-pn-avg)
    "rl-any-reach-episode-e3-g2-pn-avg": _episode("rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, policy_average=0.001),
    # ... and the M = 3 preset's recipe (rl-episode-energy-avg: / E^4, the fairness exponent falling from 4 over each
    # copy's first 125 episodes, the running average), ending at 3
    "rl-any-reach-episode-e4-g2-pn-fs4-k3-avg": _fs4(3.0, preset="rl-any-reach", policy_average=0.001),
    # ... with GREEDY's episodes in the replay and nothing cloned (demo_coef 0, no pretraining, no DAgger): 40
    # episodes per env copy (30 of them with DART noise 0.05), each on its own layout, planned for it
    "rl-any-reach-episode-e3-g2-pn-replay": _episode(
        "rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, demonstrations=_GREEDY_REPLAY, demo_loss="move"
    ),
    # ... with difference rewards (reward_credit="difference"): each UAV learns what its own service of the slot added
    # to the episode's objective, J_t - J^{-m}_t, not the team's J_t - J_{t-1}
    "rl-any-reach-episode-e3-g2-pn-diff": _episode(
        "rl-any-reach", 4.0, 3.0, 0.04, env_kwargs={"reward_credit": "difference"}, **_G2_PN
    ),
    # ... with split critics (critic_split): Q_m = V_m(s) + A_m(joint action, what each move reaches), so the moves are
    # ranked by what they reach, not beside the whole joint state
    "rl-any-reach-episode-e3-g2-pn-split": _episode(
        "rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, policy_kwargs={"critic_split": True}
    ),
    # ... whose actors regress onto the best of 16 moves the split critic scores around their own (action_search)
    "rl-any-reach-episode-e3-g2-pn-split-search": _episode(
        "rl-any-reach",
        4.0,
        3.0,
        0.04,
        **_G2_PN,
        policy_kwargs={"critic_split": True},
        action_search=16,
        action_search_sigma=1.0,
    ),
    # ... whose actors also climb the known model's gain of the slot on the UEs they see (model_gain lambda, kappa 3:
    # each UE the move's end covers and no other UAV does, weighted 1 + 3 w_n), beside the critic with its scale out
    **{
        f"rl-any-reach-episode-e3-g2-pn-mg{tag}": _episode("rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, model_gain=gain)
        for tag, gain in (("1", 1.0), ("4", 4.0), ("16", 16.0))
    },
    # ... whose actors regress onto the best of 16 moves around their own (action_search, stds up to 1), each scored by
    # the critic with its scale out plus 4 times the model's gain
    "rl-any-reach-episode-e3-g2-pn-mg4-search": _episode(
        "rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, model_gain=4.0, action_search=16, action_search_sigma=1.0
    ),
    # ... with token pointer actors: each UAV flies toward a softmax-weighted mean of its 24 nearest UEs' offsets (and
    # of a "here" token), scored by a [64, 64] network from each token's embedding and the whole encoding
    "rl-any-reach-episode-e3-g2-pn-tp": _episode(
        "rl-any-reach", 4.0, 3.0, 0.04, **_G2_PN, waypoint=False, policy_kwargs=_TOKEN_POINTER
    ),
    # the rl-reach preset with one critic for all agents (share_critic)
    "rl-reach-shared-critic": ("rl-reach", {"policy_kwargs": {"share_critic": True}}),
    "rl-shared-critic-ues-reach": (
        "rl",
        {
            "env_kwargs": {"obs_nearest_ues": 24},
            "policy_kwargs": {"share_critic": True, "set_encoder": "nearest_ues", "critic_reach": "nearest_ues"},
        },
    ),
    # rl-shared-critic whose actor also sees the 16 nearest UEs as tokens through a DeepSets encoder (set_encoder)
    "rl-shared-critic-ues": (
        "rl",
        {"policy_kwargs": {"share_critic": True, "set_encoder": "nearest_ues"}, "env_kwargs": {"obs_nearest_ues": 16}},
    ),
    # the rl preset seeing no per-UE block, for the random-layout scenarios (rl-any's view with rl's learner)
    "rl-any-center": ("rl", {"env_kwargs": {"obs_served": False}}),
    # rl-any-center seeing the other UAVs as sums over the probe points, with no agent id: flies any M
    "rl-any-m": ("rl-any-m", {}),
    # rl-any-m whose critics also see the probe features where each move ends (critic_probes; the actor is unchanged)
    "rl-any-m-reach": ("rl-any-m", {"policy_kwargs": {"critic_probes": "coverage"}}),
    # rl-any-m with one critic for all agents (share_critic; the actor and its view are unchanged, so it flies any M)
    "rl-any-m-shared-critic": ("rl-any-m", {"policy_kwargs": {"share_critic": True}}),
    # rl-any-m with action_reg: its waypoint actor's points beyond one move (where the move's length gets no gradient,
    # 74-83% of them on held-out layouts) are pulled back within reach
    "rl-any-m-reg": ("rl-any-m", {"action_reg": 1.0}),
    # rl-any-m whose actor also sees the 16 nearest UEs as a set of tokens (obs_nearest_ues), through a DeepSets
    # encoder (set_encoder): exact positions, S_n and who else covers them, for any N and M
    "rl-any-m-ues": ("rl-any-m", {"env_kwargs": {"obs_nearest_ues": 16}, "policy_kwargs": {"set_encoder": "nearest_ues"}}),
    # rl-any-m-ues with the 24 nearest UEs (about all within d^max + R^max at N = 50) whose critics also see how many
    # of them each move's end covers, and what they hold (critic_reach): the exact reach of a move, where
    # critic_probes interpolates between probe points
    "rl-any-m-ues-reach": (
        "rl-any-m",
        {
            "env_kwargs": {"obs_nearest_ues": 24},
            "policy_kwargs": {"set_encoder": "nearest_ues", "critic_reach": "nearest_ues"},
        },
    ),
}


def overrides_of(variant: str) -> tuple[str, dict[str, Any]]:
    """The preset of ``variant`` and the overrides :func:`sb3_mat.training.train` takes (whole mappings)."""
    from sb3_mat.presets import preset

    name, changes = VARIANTS[variant]
    changes = copy.deepcopy(changes)
    base = preset(name)
    for key in ("env_kwargs", "policy_kwargs"):
        if key in changes:
            merged = {**(base.get(key) or {}), **changes[key]}
            changes[key] = {k: v for k, v in merged.items() if v is not None}
    return name, changes


def _run(
    variant: str, env_id: str, seed: int, episodes: int, folder: str, eval_episodes: int, eval_every: int
) -> dict[str, Any]:
    import torch as th

    from sb3_mat.experiments import score_run
    from sb3_mat.training import train

    th.set_num_threads(1)
    preset_name, overrides = overrides_of(variant)
    start = time.perf_counter()
    run = train(env_id, preset_name, episodes, seed, Path(folder) / variant, eval_every=eval_every, overrides=overrides)
    wall = time.perf_counter() - start
    row: dict[str, Any] = {"variant": variant, "seed": seed, "run": str(run), "wall_s": wall}
    row.update(score_run(run, env_id, eval_episodes))  # best model (final as final_*), on reset seeds 0, 1, ...
    return row


def random_energy(env_id: str, episodes: int) -> float:
    from sb3_mat.baselines import make_baseline
    from sb3_mat.envs.registration import scenario_config
    from sb3_mat.evaluation import run_episodes

    config = scenario_config(env_id)
    return float(run_episodes(make_baseline("RANDOM", config, None, seed=0), config, episodes, seed=0).total_energy.mean())


def interval(values: list[float]) -> tuple[float, float]:
    """Mean and the half-width of a t-based 95% interval over training seeds."""
    from sb3_mat.evaluation import seed_interval

    return seed_interval(values)


def table(rows: list[dict[str, Any]], reference: float) -> str:
    lines = [
        "| variant | seeds | f^e at T | f^u at T | energy / RANDOM | return per agent (the paper's reward) "
        "| penalties / episode | final model's f^e | wall per run (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for variant in dict.fromkeys(r["variant"] for r in rows):
        group = [r for r in rows if r["variant"] == variant]
        cells = []
        for key, scale in (("fairness_ue", 1.0), ("fairness_load", 1.0), ("energy_j", 1.0 / reference)):
            mean, half = interval([r[key] * scale for r in group])
            cells.append(f"{mean:.3f} ± {half:.3f}")
        returns = [r["return"] for r in group if "return" in r]  # rows of older sweeps have none
        cells.append("{:.0f} ± {:.0f}".format(*interval(returns)) if len(returns) == len(group) else "-")
        penalties = np.mean([r["penalties"] for r in group])
        wall = np.median([r["wall_s"] for r in group])
        final = [r["final_fairness_ue"] for r in group if "final_fairness_ue" in r]
        final_cell = "{:.3f} ± {:.3f}".format(*interval(final)) if len(final) == len(group) else "-"
        lines.append(f"| {variant} | {len(group)} | {' | '.join(cells)} | {penalties:.2f} | {final_cell} | {wall:.0f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="UavMec-M3-v0", help="scenario id")
    parser.add_argument("--variants", nargs="+", default=["rl"], help=f"variants, of {sorted(VARIANTS)}")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="training seeds")
    parser.add_argument("--episodes", type=int, default=1000, help="training episodes over all env copies")
    parser.add_argument("--eval-episodes", type=int, default=20, help="seeded evaluation episodes per run")
    parser.add_argument("--folder", default="runs/sweep", help="where the runs go")
    parser.add_argument(
        "--eval-every",
        type=int,
        default=25,
        help="validation every this many episodes of each env copy, for best_model (0: none)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time")
    parser.add_argument("--list", action="store_true", help="print the variants and exit")
    args = parser.parse_args()
    if args.list:
        for name in VARIANTS:
            base, overrides = overrides_of(name)
            print(f"{name}: preset {base} with {overrides}")
        return
    unknown = sorted(set(args.variants) - set(VARIANTS))
    if unknown:
        parser.error(f"--variants {unknown} are unknown: allowed {sorted(VARIANTS)}")
    if args.episodes < 1 or args.eval_episodes < 1 or args.jobs < 1:
        parser.error("--episodes, --eval-episodes and --jobs must be >= 1")
    jobs = [
        (v, args.env, s, args.episodes, args.folder, args.eval_episodes, args.eval_every)
        for v in args.variants
        for s in args.seeds
    ]
    reference = random_energy(args.env, args.eval_episodes)
    out = Path(args.folder) / f"sweep_{args.env}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    previous = json.loads(out.read_text())["rows"] if out.is_file() else []
    rows: list[dict[str, Any]] = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for row in pool.map(_run, *zip(*jobs, strict=True)):
            rows.append(row)
            print(
                f"{row['variant']} seed {row['seed']}: f^e {row['fairness_ue']:.3f} f^u {row['fairness_load']:.3f} "
                f"energy {row['energy_j']:.3f} J, {row['wall_s']:.0f} s ({row['run']})",
                flush=True,
            )
            # after every run, so that a sweep stopped partway keeps the runs it finished (written whole, then renamed)
            partial = out.with_suffix(".json.tmp")
            partial.write_text(json.dumps({"env": args.env, "random_energy_j": reference, "rows": previous + rows}, indent=2))
            partial.replace(out)
    print(f"\n{args.env}, {args.episodes} training episodes, RANDOM energy {reference:.3f} J\n")
    print(table(rows, reference))


if __name__ == "__main__":
    main()
