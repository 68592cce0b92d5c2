"""Exploration noise of MAT: Gaussian ``N(0, sigma)`` with sigma decaying geometrically (paper Section III-B), or
noise on the actor's weights (:class:`ParameterNoise`)."""

from __future__ import annotations

import copy
from collections import deque

import numpy as np
import torch as th
from stable_baselines3.common.noise import ActionNoise
from torch import nn

DECAY_UNITS = ("step", "episode")


class DecayingNormalNoise(ActionNoise):
    """``N(0, sigma^2)`` noise for one agent with ``sigma = max(min_sigma, sigma0 * decay^n)``.

    ``n`` counts env steps (``unit="step"``) or finished episodes (``unit="episode"``) of one
    env copy; MAT calls :meth:`update` after every env step (SB3's ``_on_step``, the hook DQN
    uses for its exploration schedule). SB3 gives each sub-env its own copy of this noise
    (``VectorizedActionNoise``); MAT updates them all alike. The paper gives sigma0 = 1 and
    decay = 0.9995 without saying per step or per episode.

    :param action_dim: one agent's action size.
    :param sigma: sigma0.
    :param decay: the factor per unit, in (0, 1].
    :param unit: ``"step"`` or ``"episode"``.
    :param min_sigma: the floor of sigma.
    """

    def __init__(
        self,
        action_dim: int = 2,
        sigma: float = 1.0,
        decay: float = 0.9995,
        unit: str = "step",
        min_sigma: float = 0.0,
    ) -> None:
        if unit not in DECAY_UNITS:
            raise ValueError(f"noise unit={unit!r} is invalid: allowed one of {DECAY_UNITS}")
        if not (0.0 < decay <= 1.0):
            raise ValueError(f"noise decay={decay!r} is invalid: allowed 0 < decay <= 1")
        if not (sigma >= 0.0 and np.isfinite(sigma)):
            raise ValueError(f"noise sigma={sigma!r} is invalid: allowed a finite number >= 0")
        if not (0.0 <= min_sigma <= sigma):
            raise ValueError(f"noise min_sigma={min_sigma!r} is invalid: allowed 0 <= min_sigma <= sigma ({sigma})")
        super().__init__()
        self.action_dim = action_dim
        self.sigma0 = sigma
        self.decay = decay
        self.unit = unit
        self.min_sigma = min_sigma
        self.sigma = sigma

    def update(self, steps: float, episodes: float) -> None:
        """Set sigma for ``steps`` env steps and ``episodes`` finished episodes so far."""
        n = steps if self.unit == "step" else episodes
        self.sigma = max(self.min_sigma, self.sigma0 * self.decay**n)

    def __call__(self) -> np.ndarray:
        return np.random.normal(0.0, self.sigma, size=self.action_dim).astype(np.float32)

    def __repr__(self) -> str:
        return f"DecayingNormalNoise(sigma0={self.sigma0}, decay={self.decay}, unit={self.unit!r}, sigma={self.sigma:.4g})"


class ParameterNoise:
    """Parameter space noise (Plappert et al., "Parameter Space Noise for Exploration", ICLR 2018): explore with a
    copy of the actor whose weights carry ``N(0, std^2)`` noise, one copy per env copy, drawn anew when that copy's
    episode ends, instead of adding noise to each action. A perturbed actor acts the same way in the same state all
    episode long, so it flies another path rather than jittering around the actor's one.

    ``std`` adapts as in the paper: before each new draw, the distance between the old copy's actions and the
    actor's, ``sqrt(mean((pi(s) - pi~(s))^2))`` over the recently seen observations, is compared with a target (MAT
    passes its exploration schedule's sigma), and ``std`` is divided by ``adaption`` if the copy strayed further than
    that, multiplied by it if not. Layer norms' gains and biases are not perturbed (the paper's rule). The noise is
    drawn from torch's global generator, so it follows the model's seed.

    :param std: the first weight std.
    :param adaption: the factor of each adaption step, > 1.
    :param history: how many recent observation batches the distance is measured on.
    """

    def __init__(self, std: float = 0.1, adaption: float = 1.01, history: int = 20) -> None:
        if not (np.isfinite(std) and std > 0.0):
            raise ValueError(f"parameter noise std={std!r} is invalid: allowed a finite number > 0")
        if not (np.isfinite(adaption) and adaption > 1.0):
            raise ValueError(f"parameter noise adaption={adaption!r} is invalid: allowed a finite number > 1")
        self.std = float(std)
        self.adaption = float(adaption)
        self.observations: deque[th.Tensor] = deque(maxlen=history)
        self.actors: dict[int, nn.Module] = {}  # env copy -> its perturbed actor
        self.ended: set[int] = set()  # env copies whose episode ended since their last draw
        self.distance: float | None = None  # the last measured distance

    def episode_ended(self, copy_index: int) -> None:
        """Mark copy ``copy_index``'s episode as ended: its next action comes from a new draw."""
        self.ended.add(copy_index)

    def due(self, num_copies: int) -> list[int]:
        """The copies of ``num_copies`` whose perturbed actor must be drawn (anew) before their next action."""
        return [k for k in range(num_copies) if k not in self.actors or k in self.ended]

    def perturb(self, actor: nn.Module, copy_index: int) -> nn.Module:
        """Copy ``copy_index``'s perturbed actor drawn anew from ``actor``'s current weights."""
        perturbed = self.actors.get(copy_index)
        if perturbed is None:
            perturbed = copy.deepcopy(actor)
            perturbed.__dict__.pop("optimizer", None)  # the copy is never trained
            perturbed.requires_grad_(False)
            self.actors[copy_index] = perturbed
        self.ended.discard(copy_index)
        perturbed.load_state_dict(actor.state_dict())
        with th.no_grad():
            for module in perturbed.modules():
                if isinstance(module, nn.LayerNorm):
                    continue
                for parameter in module.parameters(recurse=False):
                    parameter.add_(th.randn_like(parameter) * self.std)
        return perturbed

    def adapt(self, distance: float, target: float) -> None:
        """One adaption step of ``std`` for a measured ``distance`` against the ``target`` distance."""
        self.distance = float(distance)
        self.std = self.std / self.adaption if distance > target else self.std * self.adaption

    def __repr__(self) -> str:
        return f"ParameterNoise(std={self.std:.4g}, adaption={self.adaption}, distance={self.distance})"


__all__ = ["DECAY_UNITS", "DecayingNormalNoise", "ParameterNoise"]
