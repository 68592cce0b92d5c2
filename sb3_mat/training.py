"""Training MAT on a scenario into rl-zoo3's layout (the library behind ``sb3-mat train``)."""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from sb3_mat.baselines import BASELINES, make_baseline
from sb3_mat.envs import make_vec_env
from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import scenario_config
from sb3_mat.evaluation import HELDOUT_SEED_FLOOR, run_episodes
from sb3_mat.experiments import layout_of
from sb3_mat.mat import MAT
from sb3_mat.presets import DEFAULT_PRESET, preset, total_timesteps
from sb3_mat.zoo import new_run_folder, save_env_config, write_status, write_yaml

DEMONSTRATION_KEYS = (
    "planner", "clean_episodes", "noisy_episodes", "noise", "pretrain_steps",
    "pretrain_learning_rate", "dagger_rounds", "dagger_episodes", "dagger_steps", "select_episodes",
)  # fmt: skip
OPTIONAL_DEMONSTRATION_KEYS = ("planner_kwargs",)  # keyword arguments of the planner (default none)
VALIDATION_SEED_OFFSET = 10_000  # reset seeds of the validation episodes: seed + this


class EvalFromStartCallback(EvalCallback):
    """SB3's EvalCallback that also evaluates before the first step, so that ``best_model`` can be the
    model that :func:`learn_from_demonstrations` handed to the RL phase."""

    def _on_training_start(self) -> None:
        self._on_step()  # n_calls is 0: EvalCallback's "every eval_freq calls" test passes


def learn_from_demonstrations(
    model: MAT,
    config: MecConfig,
    spec: dict[str, Any],
    seed: int = 0,
    progress_bar: bool = False,
    callback: Callable[[str, MAT], None] | None = None,
) -> dict[str, Any]:
    """Fill ``model`` with a planner's demonstrations and pretrain it (the ``demonstrations`` of a preset).

    ``spec`` holds ``planner`` (a baseline name of :mod:`sb3_mat.baselines`; optional ``planner_kwargs``
    for its constructor), ``clean_episodes`` and
    ``noisy_episodes`` (per env copy, flown by the planner without and with ``noise``), ``pretrain_steps``
    (at the actors' ``pretrain_learning_rate``), and ``dagger_rounds`` rounds of ``dagger_episodes``
    episodes flown by the model (with ``noise``) and labelled by the planner, each followed by
    ``dagger_steps`` more pretraining updates. With ``select_episodes`` > 0, the deterministic policy
    flies that many validation episodes after each stage (reset seeds from ``seed + 10_000``, as the
    evaluations of :func:`train`) and the stage with the highest mean return is kept at the end, as
    EvalCallback keeps ``best_model`` (cloning does not improve monotonically; 0: keep the last
    stage). Returns the demonstration losses (the mean of the last 100 updates after each stage), the
    validation returns and f^e at T, the stage kept, and the episodes flown. ``callback(stage, model)``,
    if given, runs after each stage (``"pretrain"``, ``"dagger_1"``, ...).
    """
    unknown = sorted(set(spec) - set(DEMONSTRATION_KEYS) - set(OPTIONAL_DEMONSTRATION_KEYS))
    missing = sorted(set(DEMONSTRATION_KEYS) - set(spec))
    if unknown or missing:
        raise ValueError(
            f"demonstrations {spec} is invalid: unknown keys {unknown}, missing keys {missing}; "
            f"allowed {DEMONSTRATION_KEYS} and optionally {OPTIONAL_DEMONSTRATION_KEYS}"
        )
    select = spec["select_episodes"]
    if isinstance(select, bool) or not isinstance(select, int) or select < 0:
        raise ValueError(f"demonstrations select_episodes={select!r} is invalid: allowed an integer >= 0")
    planner_kwargs = spec.get("planner_kwargs") or {}
    if not isinstance(planner_kwargs, dict):
        raise ValueError(
            f"demonstrations planner_kwargs={planner_kwargs!r} is invalid: allowed a mapping of keyword arguments"
        )
    name = spec["planner"]
    if name in BASELINES:  # an unknown name is make_baseline's error
        allowed = set(inspect.signature(BASELINES[name]).parameters) - {"config", "ue_positions", "seed"}
        if unknown := sorted(set(planner_kwargs) - allowed):
            raise ValueError(
                f"demonstrations planner_kwargs={planner_kwargs!r} is invalid for {name}: it takes no "
                f"{unknown}; allowed {sorted(allowed)}"
            )
    planner = make_baseline(name, config, layout_of(config), seed=seed, **planner_kwargs)
    copies = model.n_envs // model.num_agents
    rate = spec["pretrain_learning_rate"]
    losses: dict[str, float] = {}
    validation: dict[str, dict[str, float]] = {}
    best: tuple[float, str, dict[str, Any]] | None = None

    def end_of(stage: str, updates: list[float]) -> None:
        nonlocal best
        losses[stage] = float(np.mean(updates[-100:]))
        if select > 0:
            metrics = run_episodes(model, config, select, seed=seed + VALIDATION_SEED_OFFSET, name="MAT")
            score = float(metrics.reward.sum(axis=1).mean())
            validation[stage] = {"return": score, "fairness_ue": float(metrics.fairness_ue[:, -1].mean())}
            if best is None or score > best[0]:
                best = (score, stage, copy.deepcopy(model.policy.state_dict()))
        if callback is not None:
            callback(stage, model)

    model.add_demonstrations(planner, spec["clean_episodes"], noise=0.0, seed=seed + 1000)
    model.add_demonstrations(planner, spec["noisy_episodes"], noise=spec["noise"], seed=seed + 1001)
    end_of("pretrain", model.pretrain(spec["pretrain_steps"], rate, progress_bar=progress_bar))
    for r in range(spec["dagger_rounds"]):
        model.add_demonstrations(planner, spec["dagger_episodes"], noise=spec["noise"], seed=seed + 1002 + r, executor=model)
        end_of(f"dagger_{r + 1}", model.pretrain(spec["dagger_steps"], rate, progress_bar=progress_bar))
    kept = list(losses)[-1]
    if best is not None:
        _, kept, state = best
        model.policy.load_state_dict(state)
    episodes = copies * (spec["clean_episodes"] + spec["noisy_episodes"] + spec["dagger_rounds"] * spec["dagger_episodes"])
    return {"demo_losses": losses, "validation": validation, "kept": kept, "demonstration_episodes": episodes}


def train(
    env_id: str = "UavMec-M3-v0",
    preset_name: str = DEFAULT_PRESET,
    episodes: int = 3000,
    seed: int = 0,
    folder: str | Path = "logs",
    eval_every: int = 100,
    eval_episodes: int = 5,
    progress_bar: bool = False,
    verbose: int = 0,
    threads: int | None = None,
    overrides: dict[str, Any] | None = None,
    args: dict[str, Any] | None = None,
) -> Path:
    """Train MAT and write the run folder; returns it.

    :param env_id: the scenario (``UavMec-M<M>-v0``).
    :param preset_name: ``"demo"``, ``"robust"``, ``"fast"`` or ``"paper"`` (:mod:`sb3_mat.presets`).
    :param episodes: training episodes over all env copies (the paper: 3000).
    :param seed: seed of the model, the noise and the envs.
    :param folder: the logs folder; the run goes to ``<folder>/mat/<env_id>_<N>``, N new.
    :param eval_every: evaluate every this many episodes of each env copy (0: never).
    :param eval_episodes: deterministic evaluation episodes each time.
    :param progress_bar: show SB3's progress bar.
    :param verbose: SB3 verbosity.
    :param threads: torch threads (None: torch's default).
    :param overrides: MAT keyword arguments that replace the preset's.
    :param args: the command's arguments, saved in ``args.yml``.
    """
    if episodes < 1:
        raise ValueError(f"--episodes {episodes} is invalid: allowed an integer >= 1")
    if eval_every < 0 or (eval_every > 0 and eval_episodes < 1):
        raise ValueError(
            f"--eval-every {eval_every} --eval-episodes {eval_episodes} is invalid: allowed --eval-every 0 (no "
            "validation), or >= 1 with --eval-episodes >= 1"
        )
    if threads is not None and (isinstance(threads, bool) or threads < 1):
        raise ValueError(f"--threads {threads} is invalid: allowed an integer >= 1 (or leave it out: torch's default)")
    if not 0 <= seed < HELDOUT_SEED_FLOOR - VALIDATION_SEED_OFFSET:
        raise ValueError(
            f"--seed {seed} is invalid: allowed 0 <= seed < {HELDOUT_SEED_FLOOR - VALIDATION_SEED_OFFSET} "
            f"(reset seeds from {HELDOUT_SEED_FLOOR} on are the held-out layouts, never trained on)"
        )
    hyperparams = preset(preset_name)
    hyperparams.update(overrides or {})
    env_kwargs = hyperparams.pop("env_kwargs", None) or {}
    config = scenario_config(env_id, **env_kwargs)
    num_envs = int(hyperparams.pop("num_envs"))
    demonstrations = hyperparams.pop("demonstrations", None)
    reach = (hyperparams.get("policy_kwargs") or {}).get("waypoint_reach")
    if reach is not None and not np.isclose(reach, config.max_flight / config.side_length):
        raise ValueError(
            f"policy_kwargs waypoint_reach={reach!r} does not fit {env_id}: allowed d^max / L = "
            f"{config.max_flight / config.side_length:g}"
        )
    if threads is not None:
        th.set_num_threads(threads)

    run = new_run_folder(folder, env_id)
    env = make_vec_env(num_envs, seed=seed, monitor_file=str(run / "0"), config=config)
    model = MAT("MlpPolicy", env, seed=seed, verbose=verbose, tensorboard_log=str(run / "tb"), **hyperparams)
    n_timesteps = total_timesteps(episodes, config.num_uavs, config.num_slots)
    recorded = {**hyperparams, "num_envs": num_envs, "n_timesteps": n_timesteps, "preset": preset_name}
    if env_kwargs:
        recorded["env_kwargs"] = env_kwargs
    if demonstrations is not None:
        recorded["demonstrations"] = demonstrations
    write_yaml(run / env_id / "config.yml", recorded)
    write_yaml(run / env_id / "args.yml", {**(args or {}), "env": env_id, "algo": "mat", "seed": seed})
    save_env_config(run, env_id, config)

    callbacks: list[BaseCallback] = []
    if eval_every > 0:
        eval_env = make_vec_env(1, seed=seed + VALIDATION_SEED_OFFSET, config=config)
        callbacks.append(
            EvalFromStartCallback(
                eval_env,
                n_eval_episodes=eval_episodes * config.num_uavs,  # SB3 counts the episodes of each sub-env (agent)
                eval_freq=eval_every * config.num_slots,  # in VecEnv steps
                log_path=str(run),
                best_model_save_path=str(run),
                deterministic=True,
                verbose=verbose,
            )
        )
    write_status(run, env_id, "running", 0, n_timesteps)
    status = "interrupted"
    try:  # as rl-zoo3: an interrupted run keeps what it learnt, in either phase
        if demonstrations is not None:
            outcome = learn_from_demonstrations(model, config, demonstrations, seed=seed, progress_bar=progress_bar)
            write_yaml(run / env_id / "demonstrations.yml", outcome)
        model.learn(n_timesteps, callback=callbacks, progress_bar=progress_bar, tb_log_name="MAT")
        status = "finished"
    except KeyboardInterrupt:
        pass
    except FloatingPointError:  # the NaN guard: keep the last good files (best_model.zip), save nothing non-finite
        write_status(run, env_id, "failed", model.num_timesteps, n_timesteps)
        raise
    model.save(run / f"{env_id}.zip")
    write_status(run, env_id, status, model.num_timesteps, n_timesteps)
    return run


__all__ = ["EvalFromStartCallback", "learn_from_demonstrations", "train"]
