"""A learned policy refined at flight time by the known coverage model, each UAV deciding for itself.

Each UAV takes its policy's move and ``candidates`` moves drawn around it, scores them by what the coverage model says
they gain this slot among the UEs it sees (:func:`sb3_mat.envs.views.coverage_gain`), and flies the best: the
policy proposes and the model picks, a one-step model-predictive refinement of a learned policy. By default a UAV
reads nothing beyond its own observation row. With ``coordination="common"`` the UAVs decide in index order, each
from all rows, the state as common knowledge; no message is sent. docs/experiments.md measures both ("The known
model's gain at flight time", "Coordination from common knowledge").
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from sb3_mat.envs.config import MecConfig
from sb3_mat.envs.geometry import action_moves
from sb3_mat.envs.system_model import horizontal_distance, inside_area
from sb3_mat.envs.uav_mec_v0 import NEAREST_FEATURES
from sb3_mat.envs.views import coverage_gain, token_columns

COORDINATIONS = ("none", "common")  # CoverageRefined's coordination: each UAV on its own row, or in order on all


def _within(points: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """Whether each of ``points`` (P, 2) lies within ``radius`` of any of ``centres`` (C, 2); all False if C is 0."""
    return np.any(horizontal_distance(points, centres) <= radius, axis=1)


class CoverageRefined:
    """``policy`` (anything with SB3's ``predict``, one row of ``observation`` per UAV) whose moves each UAV refines.

    :param policy: the learned policy, e.g. a loaded ``MAT``.
    :param config: the scenario the policy flies (it needs ``obs_nearest_ues`` tokens).
    :param candidates: moves drawn around the policy's per UAV and slot (0: the policy unchanged).
    :param sigma: their std, in the action space's units, ``clip(a + sigma N(0, I), -1, 1)``.
    :param fairness: ``kappa`` of the gain's ``1 + kappa w_n``: how much the UEs' f^e weights count beside the energy
        their coverage saves (the defaults, 1024 moves at sigma 0.3 and kappa 2.5 on the hard edge with overlap
        0.25, were chosen on 40 layouts that are neither training's nor the held-out ones: docs/experiments.md, "A
        hard edge and a wider search").
    :param softness: the width of the coverage edge in the gain, metres; 0 (the default) is the env's own hard edge
        ``|u_n - e| <= R^max``, which a search wants (a soft edge credits UEs a move leaves just out of range).
    :param overlap: what a UE another UAV covers now counts for, as a share of one no UAV covers (0.25: that UAV may
        move away; 0 counts it for nothing, which with 4 UAVs costs about 0.01x of energy on the tuning layouts).
    :param coordination: ``"none"`` (the default): each UAV decides from its own observation row alone, all at once.
        ``"common"``: the UAVs decide in index order, and each counts a UE that a UAV before it will cover at its
        chosen end for nothing (and never picks an end within R^u of one), a UE that a UAV after it covers now at
        ``overlap``. It assumes every UAV knows every UAV's observation (the state as common knowledge: the UE
        positions and served counts, and the UAVs' positions, which docs/MODEL.md assumes a UAV knows) and that all
        share ``seed``: then each UAV computes the same choices for those before it on its own, with no message
        (docs/experiments.md, "Coordination from common knowledge").
    :param wide: the share of the ``candidates`` drawn uniformly over the whole action box instead of around the
        policy's move (0: none).
    :param tokens: how many of the UEs nearest to each UAV the search scores (None: those the policy sees,
        ``config.obs_nearest_ues``; ``"all"``: every UE; at most N are). More than the policy sees needs the scenario
        flown with that many tokens: :attr:`config` is that scenario (step an env of it), and the policy reads the
        first part of each row, its own view (the tokens are last, nearest first).
    :param seed: the seed of the draws.
    """

    def __init__(
        self,
        policy: Any,
        config: MecConfig,
        candidates: int = 1024,
        sigma: float = 0.3,
        fairness: float = 2.5,
        softness: float = 0.0,
        overlap: float = 0.25,
        coordination: str = "none",
        wide: float = 0.0,
        tokens: int | str | None = None,
        seed: int = 0,
    ) -> None:
        if not config.obs_nearest_ues:
            raise ValueError("CoverageRefined needs UE tokens: obs_nearest_ues=0 is invalid: allowed an integer >= 1")
        if isinstance(candidates, bool) or not isinstance(candidates, (int, np.integer)) or candidates < 0:
            raise ValueError(f"candidates={candidates!r} is invalid: allowed an integer >= 0")
        if isinstance(overlap, bool) or not isinstance(overlap, (int, float)) or not 0 <= overlap <= 1:
            raise ValueError(f"overlap={overlap!r} is invalid: allowed a number in [0, 1]")
        if coordination not in COORDINATIONS:
            raise ValueError(f"coordination={coordination!r} is invalid: allowed one of {', '.join(COORDINATIONS)}")
        if tokens == "all":
            tokens = config.num_ues
        if tokens is not None and (
            isinstance(tokens, bool) or not isinstance(tokens, (int, np.integer)) or tokens < config.obs_nearest_ues
        ):
            raise ValueError(
                f"tokens={tokens!r} is invalid: allowed None, 'all' or an integer >= the policy's {config.obs_nearest_ues}"
            )
        if isinstance(wide, bool) or not isinstance(wide, (int, float)) or not 0 <= wide <= 1:
            raise ValueError(f"wide={wide!r} is invalid: allowed a number in [0, 1]")
        for name, value in (("sigma", sigma), ("fairness", fairness), ("softness", softness)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name}={value!r} is invalid: allowed a finite number >= 0")
        self.policy = policy
        flown = config.obs_nearest_ues if tokens is None else min(int(tokens), config.num_ues)
        self.config = config if flown == config.obs_nearest_ues else config.replace(obs_nearest_ues=flown)
        self._extra = NEAREST_FEATURES * (flown - config.obs_nearest_ues)  # row entries beyond the policy's view
        self.candidates, self.sigma, self.fairness = int(candidates), float(sigma), float(fairness)
        self.softness, self.overlap, self.coordination = float(softness), float(overlap), coordination
        self.wide = float(wide)
        self.rng = np.random.default_rng(seed)
        self._flown: tuple[np.ndarray, np.ndarray] | None = None  # last slot's positions and the ends flown to (m)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The policy's actions, each row replaced by the best under the coverage gain of it and ``candidates`` moves
        around it (the policy's own wins ties; a drawn move that would leave the area is never chosen). A row's
        first two entries are its UAV's position over L, as uav_mec_v0's observation has them.

        A UAV whose last move was refused (it stayed where it was: another UAV's next point lay within R^u of its end)
        flies its policy's own move this slot: two UAVs drawn to the same UEs would otherwise refuse each other slot
        after slot. It reads that off its own position a slot ago, so it needs the episode's slots in order (and
        ``episode_start`` at each episode's first, as SB3 and ``run_episodes`` pass it)."""
        view = np.asarray(observation)[:, : np.shape(observation)[1] - self._extra] if self._extra else observation
        actions, state = self.policy.predict(view, state=state, episode_start=episode_start, deterministic=deterministic)
        actions = np.array(actions, dtype=np.float32)
        if self.candidates == 0:
            return actions, state
        c = self.config
        rows = np.asarray(observation)
        positions = rows[:, :2].astype(np.float64) * c.side_length
        refused = np.zeros(len(rows), dtype=bool)
        fresh = episode_start is not None and bool(np.any(episode_start))
        if self._flown is not None and not fresh and len(self._flown[0]) == len(rows):
            before, ends = self._flown  # float32 observations: positions to about 1e-5 m
            refused = (np.hypot(*(positions - before).T) < 1e-3) & (np.hypot(*(ends - before).T) > 1e-2)
        common = self.coordination == "common"
        offset_index = token_columns(c)[0]
        chosen = np.empty_like(positions)  # each UAV's chosen end this slot (UAV i reads those of UAVs 0..i-1)
        for i, row in enumerate(rows):
            if refused[i]:  # the policy's own move
                chosen[i] = positions[i] + action_moves(actions[i].astype(np.float64), c.action_encoding, c.max_flight)
                continue
            drawn = actions[i] + self.sigma * self.rng.normal(size=(self.candidates, actions.shape[1]))
            if self.wide:  # the last share of the draws over the whole action box
                far = round(self.wide * self.candidates)
                drawn[self.candidates - far :] = self.rng.uniform(-1, 1, size=(far, actions.shape[1]))
            moves = np.concatenate((actions[i][None], np.clip(drawn, -1, 1)))
            ends = positions[i] + action_moves(moves, c.action_encoding, c.max_flight)
            # a drawn move whose end leaves the area would be refused (and penalized): never chosen
            barred = ~inside_area(ends, c.side_length)
            barred[0] = False  # the policy's own move stays its own
            share = None
            if common and len(rows) > 1:
                ues = positions[i] + np.asarray(row, dtype=np.float64)[offset_index] * c.side_length  # (K, 2)
                before = _within(ues, chosen[:i], c.coverage_radius)  # a UAV before it will cover the UE
                after = _within(ues, positions[i + 1 :], c.coverage_radius)  # a UAV after it covers the UE now
                share = np.where(before, 0.0, np.where(after, self.overlap, 1.0))
                near = _within(ends, chosen[:i], c.min_separation)  # the env would refuse both moves
                if not near.all():
                    barred |= near
            gains = coverage_gain(c, row, moves, self.fairness, softness=self.softness, overlap=self.overlap, share=share)
            best = int(np.argmax(np.where(barred, -np.inf, gains)))
            actions[i], chosen[i] = moves[best], ends[best]
        self._flown = (positions, chosen)
        return actions, state


# the refinement's knobs as CoverageRefined's signature sets them: what `sb3-mat evaluate --refine K` and `make run`'s
# report fly when nothing else is asked
DEFAULTS: dict[str, float | str | None] = {
    name: p.default
    for name, p in inspect.signature(CoverageRefined).parameters.items()
    if name not in ("policy", "config", "seed")
}

__all__ = ["COORDINATIONS", "DEFAULTS", "CoverageRefined"]
