"""MAT's presets for the UAV scenario: named hyperparameters (``presets.yml``, data) and the one function that derives
what must depend on the scenario from its :class:`~sb3_mat.envs.MecConfig` (:func:`derived`).

``mat`` is the recipe: reinforcement learning alone, the same hyperparameters for every scenario.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

if TYPE_CHECKING:
    from sb3_mat.envs.config import MecConfig
    from sb3_mat.mat import MAT

PAPER_EPISODES = 3000  # e^max
DEFAULT_PRESET = "mat"
PRESET_FILE = Path(__file__).with_name("presets.yml")
# The fields of a preset that are not MAT keywords.
PRESET_FIELDS = ("help", "num_envs", "env_kwargs", "demonstrations", "waypoint")
# A name in a preset's policy_kwargs that stands for the scenario's geometry: key -> (name, builder in envs.views).
FROM_SCENARIO = {"set_encoder": ("nearest_ues", "nearest_ue_encoder"), "critic_reach": ("nearest_ues", "nearest_ue_reach")}
MERGED = ("env_kwargs", "policy_kwargs", "replay_buffer_kwargs")  # mappings a derived preset updates key by key


def derived(config: MecConfig) -> dict[str, Any]:
    """What a preset takes from the scenario, the only settings that differ between scenarios:

    * ``obs_nearest_ues``, K: the UEs a UAV sees as tokens, the expected number within one move plus the coverage
      radius of it, ``N pi (d^max + R^max)^2 / L^2`` rounded, in [1, N] (25 of 50 in the paper's scenario): every UE
      its next move can cover, whatever the scenario's density.
    * ``waypoint_reach``: a waypoint actor's longest move, d^max / L, and its ``action_encoding``, the env's.
    """
    density = config.num_ues / config.side_length**2
    tokens = round(density * math.pi * (config.max_flight + config.coverage_radius) ** 2)
    return {
        "obs_nearest_ues": int(min(config.num_ues, max(1, tokens))),
        "waypoint_reach": config.max_flight / config.side_length,
        "action_encoding": config.action_encoding,
    }


@dataclass(frozen=True)
class Preset:
    """A training recipe, typed: what :func:`sb3_mat.zoo.training.train` builds a run from.

    :param name: the preset's name.
    :param help: what it is, in one line.
    :param num_envs: env copies (:func:`~sb3_mat.envs.make_vec_env`).
    :param mat: keyword arguments of the algorithm (``policy_kwargs`` included).
    :param env_kwargs: the scenario's view (``MecConfig`` fields: observation blocks, action encoding, reward).
    :param demonstrations: the recipe of :func:`sb3_mat.uav.demonstrations.learn_from_demonstrations`, or None.
    :param waypoint: the actors are waypoint actors whose reach and encoding are the scenario's (:func:`derived`).
    """

    name: str
    num_envs: int
    mat: Mapping[str, Any]
    help: str = ""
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
            help=str(flat.pop("help", "")),
            env_kwargs=flat.pop("env_kwargs", None) or {},
            demonstrations=flat.pop("demonstrations", None),
            waypoint=flat.pop("waypoint", False),
            mat=flat,
        )

    def to_dict(self) -> dict[str, Any]:
        """The flat form (a deep copy): MAT keywords plus the preset fields that are set."""
        flat: dict[str, Any] = {**copy.deepcopy(dict(self.mat)), "num_envs": self.num_envs}
        if self.help:
            flat["help"] = self.help
        if self.env_kwargs:
            flat["env_kwargs"] = copy.deepcopy(dict(self.env_kwargs))
        if self.demonstrations is not None:
            flat["demonstrations"] = copy.deepcopy(dict(self.demonstrations))
        if self.waypoint:
            flat["waypoint"] = True
        return flat

    def with_overrides(self, overrides: Mapping[str, Any] | None) -> Preset:
        """A copy with ``overrides`` (flat: a key replaces the preset's; ``env_kwargs``, ``policy_kwargs`` and
        ``replay_buffer_kwargs`` are updated key by key)."""
        return Preset.from_dict(self.name, _merge(self.to_dict(), overrides or {}))

    @property
    def algorithm(self) -> type[MAT]:
        """:class:`~sb3_mat.uav.imitation.MATfD` for a preset with demonstrations or a cloning term, else MAT."""
        if self.demonstrations is not None or "demo_coef" in self.mat:
            from sb3_mat.uav.imitation import MATfD

            return MATfD
        from sb3_mat.mat import MAT

        return MAT

    @property
    def policy(self) -> type:
        """The policy class: :class:`~sb3_mat.uav.policy.UavPolicy` (the paper's tanh actors without ``waypoint``)."""
        from sb3_mat.uav.policy import UavPolicy

        return UavPolicy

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

    def scenario(self, config: MecConfig) -> MecConfig:
        """The scenario as this preset's agents see it: ``config`` with the preset's view (``env_kwargs``) and, where
        the policy reads UE tokens, their number from :func:`derived` (unless ``env_kwargs`` sets it)."""
        view = dict(self.env_kwargs)
        if "nearest_ues" in self.mat.get("policy_kwargs", {}).values() and "obs_nearest_ues" not in view:
            view["obs_nearest_ues"] = derived(config)["obs_nearest_ues"]
        return config.replace(**view) if view else config

    def mat_kwargs(self, config: MecConfig) -> dict[str, Any]:
        """The algorithm's keyword arguments for a scenario (seen as :meth:`scenario` gives it): a
        waypoint head's reach and encoding from :func:`derived`, the token geometry, unless ``policy_kwargs`` set them
        explicitly (then they must fit)."""
        from sb3_mat.envs import views

        config = self.scenario(config)  # idempotent: a scenario already in the preset's view stays as it is
        kwargs = copy.deepcopy(dict(self.mat))
        policy = kwargs.setdefault("policy_kwargs", {})
        scenario = derived(config)
        if self.waypoint:
            policy.setdefault("waypoint_reach", scenario["waypoint_reach"])
        for key, (name, builder) in FROM_SCENARIO.items():  # a name in a preset -> the scenario's geometry
            if policy.get(key) == name:
                policy[key] = getattr(views, builder)(config)
        encoding = policy.setdefault("action_encoding", scenario["action_encoding"])
        if encoding != config.action_encoding:
            raise ValueError(
                f"policy_kwargs action_encoding={encoding!r} does not fit the scenario: allowed {config.action_encoding!r}, "
                "the env's action_encoding"
            )
        reach = policy.get("waypoint_reach")
        if reach is not None and abs(reach - scenario["waypoint_reach"]) > 1e-9:
            raise ValueError(
                f"policy_kwargs waypoint_reach={reach!r} does not fit the scenario: allowed d^max / L = "
                f"{scenario['waypoint_reach']:g}"
            )
        return kwargs


def _merge(base: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``changes``: a key replaces base's, the :data:`MERGED` mappings are updated key by key."""
    out = copy.deepcopy(dict(base))
    for key, value in copy.deepcopy(dict(changes)).items():
        if key in MERGED and isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = {**out[key], **value}
        else:
            out[key] = value
    return out


@lru_cache(maxsize=1)
def _load() -> dict[str, Preset]:
    with open(PRESET_FILE) as f:
        table = yaml.safe_load(f)
    flat: dict[str, dict[str, Any]] = {}
    for name, entry in table.items():
        entry = dict(entry)
        base = entry.pop("base", None)
        flat[name] = _merge(flat[base], entry) if base is not None else entry
    return {name: Preset.from_dict(name, mapping) for name, mapping in flat.items()}


def presets() -> dict[str, Preset]:
    """Every preset by name, in the order of ``presets.yml``."""
    return dict(_load())


def get_preset(name: str) -> Preset:
    """The typed preset ``name``."""
    table = _load()
    if name not in table:
        raise ValueError(f"preset={name!r} is unknown: allowed one of {sorted(table)}")
    return table[name]


def preset(name: str) -> dict[str, Any]:
    """Preset ``name`` in its flat form, a deep copy (as ``config.yml`` records it)."""
    return get_preset(name).to_dict()


def total_timesteps(episodes: int, num_uavs: int, num_slots: int = 20) -> int:
    """SB3 timesteps for ``episodes`` episodes over all env copies: one episode is T slots of M sub-envs."""
    return episodes * num_slots * num_uavs


__all__ = [
    "DEFAULT_PRESET",
    "PAPER_EPISODES",
    "PRESET_FIELDS",
    "Preset",
    "derived",
    "get_preset",
    "preset",
    "presets",
    "total_timesteps",
]
