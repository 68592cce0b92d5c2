"""Exploration noise of MAT: Gaussian ``N(0, sigma)`` with sigma decaying geometrically (paper Section III-B),
white or correlated in time."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.noise import ActionNoise

DECAY_UNITS = ("step", "episode")


class DecayingNormalNoise(ActionNoise):
    """``N(0, sigma^2)`` noise for one agent with ``sigma = max(min_sigma, sigma0 * decay^n)``.

    ``n`` counts env steps (``unit="step"``) or finished episodes (``unit="episode"``) of one
    env copy; MAT calls :meth:`update` after every env step (SB3's ``_on_step``, the hook DQN
    uses for its exploration schedule). SB3 gives each sub-env its own copy of this noise
    (``VectorizedActionNoise``); MAT updates them all alike. The paper gives sigma0 = 1 and
    decay = 0.9995 without saying per step or per episode.

    With ``correlation`` rho > 0 the noise is correlated in time, an AR(1) process (the discrete
    Ornstein-Uhlenbeck noise of DDPG, Lillicrap et al. 2016): ``x_t = sigma z_t``, ``z_t = rho z_{t-1} +
    sqrt(1 - rho^2) e_t`` with ``e_t ~ N(0, 1)`` and ``z_0 ~ N(0, 1)`` at every episode start (:meth:`reset`, which
    SB3 calls when the sub-env's episode ends). ``z`` has unit variance at every step, so sigma keeps its meaning;
    the noise keeps a direction for about ``1 / (1 - rho)`` steps, so an agent explores by flying on rather than by
    jittering in place.

    :param action_dim: one agent's action size.
    :param sigma: sigma0.
    :param decay: the factor per unit, in (0, 1].
    :param unit: ``"step"`` or ``"episode"``.
    :param min_sigma: the floor of sigma.
    :param correlation: rho in [0, 1): 0 is white noise.
    """

    def __init__(
        self,
        action_dim: int = 2,
        sigma: float = 1.0,
        decay: float = 0.9995,
        unit: str = "step",
        min_sigma: float = 0.0,
        correlation: float = 0.0,
    ) -> None:
        if unit not in DECAY_UNITS:
            raise ValueError(f"noise unit={unit!r} is invalid: allowed one of {DECAY_UNITS}")
        if not (0.0 < decay <= 1.0):
            raise ValueError(f"noise decay={decay!r} is invalid: allowed 0 < decay <= 1")
        if not (sigma >= 0.0 and np.isfinite(sigma)):
            raise ValueError(f"noise sigma={sigma!r} is invalid: allowed a finite number >= 0")
        if not (0.0 <= min_sigma <= sigma):
            raise ValueError(f"noise min_sigma={min_sigma!r} is invalid: allowed 0 <= min_sigma <= sigma ({sigma})")
        if isinstance(correlation, bool) or not isinstance(correlation, (int, float)) or not 0.0 <= correlation < 1.0:
            raise ValueError(f"noise correlation={correlation!r} is invalid: allowed a number in [0, 1) (0: white noise)")
        super().__init__()
        self.action_dim = action_dim
        self.sigma0 = sigma
        self.decay = decay
        self.unit = unit
        self.min_sigma = min_sigma
        self.sigma = sigma
        self.correlation = float(correlation)
        self._z: np.ndarray | None = None  # the unit-variance AR(1) state; None: a new episode

    def reset(self) -> None:
        """A new episode: the correlated noise forgets its direction."""
        self._z = None

    def update(self, steps: float, episodes: float) -> None:
        """Set sigma for ``steps`` env steps and ``episodes`` finished episodes so far."""
        n = steps if self.unit == "step" else episodes
        self.sigma = max(self.min_sigma, self.sigma0 * self.decay**n)

    def __call__(self) -> np.ndarray:
        if self.correlation == 0.0:
            return np.random.normal(0.0, self.sigma, size=self.action_dim).astype(np.float32)
        e = np.random.normal(0.0, 1.0, size=self.action_dim)
        rho = self.correlation
        self._z = e if self._z is None else rho * self._z + np.sqrt(1.0 - rho * rho) * e
        return (self.sigma * self._z).astype(np.float32)

    def __repr__(self) -> str:
        return (
            f"DecayingNormalNoise(sigma0={self.sigma0}, decay={self.decay}, unit={self.unit!r}, sigma={self.sigma:.4g}, "
            f"correlation={self.correlation})"
        )


__all__ = ["DECAY_UNITS", "DecayingNormalNoise"]
