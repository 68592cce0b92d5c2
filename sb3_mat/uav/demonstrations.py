"""The recipe of the demonstration presets: a planner's demonstrations, cloning, DART and DAgger rounds."""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.registration import layout_of
from sb3_mat.uav.baselines import BASELINES, PlannerPerLayout, make_baseline
from sb3_mat.uav.episodes import VALIDATION_SEED_OFFSET, run_episodes
from sb3_mat.uav.imitation import MATfD

DEMONSTRATION_KEYS = (
    "planner", "clean_episodes", "noisy_episodes", "noise", "pretrain_steps",
    "pretrain_learning_rate", "dagger_rounds", "dagger_episodes", "dagger_steps", "select_episodes",
)  # fmt: skip
OPTIONAL_DEMONSTRATION_KEYS = ("planner_kwargs",)  # keyword arguments of the planner (default none)


def learn_from_demonstrations(
    model: MATfD,
    config: MecConfig,
    spec: dict[str, Any],
    seed: int = 0,
    progress_bar: bool = False,
    callback: Callable[[str, MATfD], None] | None = None,
) -> dict[str, Any]:
    """Fill ``model`` with a planner's demonstrations and pretrain it (the ``demonstrations`` of a preset).

    ``spec`` holds ``planner`` (a baseline name of :mod:`sb3_mat.uav.baselines`; optional ``planner_kwargs``
    for its constructor; on a random-layout scenario, GREEDY or ROLLOUT planned for each episode's layout,
    :class:`~sb3_mat.uav.baselines.PlannerPerLayout`), ``clean_episodes`` and ``noisy_episodes`` (per env copy, flown
    by the planner without and with ``noise``), ``pretrain_steps`` (at the actors' ``pretrain_learning_rate``; 0:
    none, the demonstrations only fill the replay), and ``dagger_rounds`` rounds of ``dagger_episodes`` episodes
    flown by the model (with ``noise``) and labelled by the planner, each followed by ``dagger_steps`` more
    pretraining updates. With ``select_episodes`` > 0, the deterministic policy flies that many validation episodes
    after each stage (reset seeds from ``seed + 10_000``, as the evaluations of :func:`train`) and the stage with the
    highest mean return is kept at the end, as EvalCallback keeps ``best_model`` (cloning does not improve
    monotonically; 0: keep the last stage). Returns the demonstration losses (the mean of the last 100 updates
    after each stage), the validation returns and f^e at T, the stage kept, and the episodes flown.
    ``callback(stage, model)``, if given, runs after each stage (``"pretrain"``, ``"dagger_1"``, ...).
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
    steps = spec["pretrain_steps"]
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise ValueError(f"demonstrations pretrain_steps={steps!r} is invalid: allowed an integer >= 0")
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
    if config.ue_layout == "random":  # a new layout every episode: plan each copy's own (GREEDY or ROLLOUT)
        planner: Any = PlannerPerLayout(name, model.env, seed=seed, **planner_kwargs)
    else:
        planner = make_baseline(name, config, layout_of(config), seed=seed, **planner_kwargs)
    copies = model.agent_layout.num_copies
    rate = spec["pretrain_learning_rate"]
    losses: dict[str, float] = {}
    validation: dict[str, dict[str, float]] = {}
    best: tuple[float, str, dict[str, Any]] | None = None

    def end_of(stage: str, updates: list[float]) -> None:
        nonlocal best
        if updates:  # none with pretrain_steps 0
            losses[stage] = float(np.mean(updates[-100:]))
        if select > 0:
            metrics = run_episodes(model, config, select, seed=seed + VALIDATION_SEED_OFFSET, name="MAT")
            score = float(metrics.reward.sum(axis=1).mean())
            validation[stage] = {"return": score, "fairness_ue": float(metrics.fairness_ue[:, -1].mean())}
            if best is None or score > best[0]:
                best = (score, stage, copy.deepcopy(model.policy.state_dict()))
        if callback is not None:
            callback(stage, model)

    stages = tqdm(total=1 + spec["dagger_rounds"], desc="demonstrations", unit="stage", disable=not progress_bar)
    stages.set_postfix_str(f"{name} flies {copies * (spec['clean_episodes'] + spec['noisy_episodes'])} episodes")
    model.add_demonstrations(planner, spec["clean_episodes"], noise=0.0, seed=seed + 1000)
    model.add_demonstrations(planner, spec["noisy_episodes"], noise=spec["noise"], seed=seed + 1001)
    end_of("pretrain", model.pretrain(steps, rate, progress_bar=progress_bar) if steps else [])  # 0: replay only
    stages.update(1)
    for r in range(spec["dagger_rounds"]):
        stages.set_postfix_str(f"DAgger round {r + 1}")
        model.add_demonstrations(planner, spec["dagger_episodes"], noise=spec["noise"], seed=seed + 1002 + r, executor=model)
        end_of(f"dagger_{r + 1}", model.pretrain(spec["dagger_steps"], rate, progress_bar=progress_bar))
        stages.update(1)
    stages.close()
    kept = list(losses)[-1] if losses else "pretrain"
    if best is not None:
        _, kept, state = best
        model.policy.load_state_dict(state)
    episodes = copies * (spec["clean_episodes"] + spec["noisy_episodes"] + spec["dagger_rounds"] * spec["dagger_episodes"])
    return {"demo_losses": losses, "validation": validation, "kept": kept, "demonstration_episodes": episodes}


__all__ = ["DEMONSTRATION_KEYS", "OPTIONAL_DEMONSTRATION_KEYS", "learn_from_demonstrations"]
