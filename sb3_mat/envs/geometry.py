"""The action geometry of uav_mec_v0, in one place: how an action is a move (docs/MODEL.md "Action and motion").

A *move* is ``(dx, dy) / d^max``, at most 1 long. The paper's **polar** action ``(a_0, a_1)`` in [-1, 1]^2 flies
heading ``alpha = pi (a_0 + 1)`` (east at both ``a_0 = -1`` and ``+1``) for ``d = d^max (a_1 + 1) / 2``; the
**cartesian** action is the move itself. The numpy functions serve the system model, the env and the baselines;
the torch functions (same names with ``_t``) serve the waypoint actors and the cloning losses, and the numba
kernel (:mod:`sb3_mat.envs.fast_slot`) decodes the polar action as :func:`action_to_motion` does
(``tests/test_fast_slot.py`` checks the kernel against the system model step by step).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import torch as th

ACTION_ENCODINGS = ("polar", "cartesian")
# The paper's UAV starts, [X_{m,0}, Y_{m,0}] for m = 1..4, in metres on a 100 m side.
PAPER_UAV_STARTS: tuple[tuple[float, float], ...] = ((10.0, 10.0), (90.0, 90.0), (10.0, 90.0), (90.0, 10.0))


def default_uav_starts(num_uavs: int, side_length: float) -> tuple[tuple[float, float], ...]:
    """Start positions of ``num_uavs`` UAVs on a square of side ``side_length``.

    The first four are the paper's corners, scaled from its 100 m side to ``side_length``.
    Further UAVs sit on a regular ``k x k`` grid over ``[0.1 L, 0.9 L]^2`` (``k`` the smallest
    integer with ``k^2 >= num_uavs``), the paper's corners first and the grid's other points
    in row-major order. Each point is inside the area and, for ``k >= 2``, at least
    ``0.8 L / (k - 1)`` from every other.
    """
    scale = side_length / 100.0
    corners = [(x * scale, y * scale) for x, y in PAPER_UAV_STARTS]
    if num_uavs <= len(corners):
        return tuple(corners[:num_uavs])
    k = math.ceil(math.sqrt(num_uavs))
    ticks = np.linspace(0.1 * side_length, 0.9 * side_length, k)
    grid = [(float(x), float(y)) for y in ticks for x in ticks]
    corner_set = {(round(x, 9), round(y, 9)) for x, y in corners}
    rest = [p for p in grid if (round(p[0], 9), round(p[1], 9)) not in corner_set]
    return tuple(corners + rest[: num_uavs - len(corners)])


def random_starts(rng: np.random.Generator, num_uavs: int, side_length: float, min_separation: float) -> np.ndarray:
    """M start positions (M, 2) drawn uniformly over the area from ``rng``, redrawn until pairwise at least R^u apart
    (``MecConfig.random_starts``)."""
    while True:
        positions = rng.uniform(0.0, side_length, (num_uavs, 2))
        gap = np.hypot(*(positions[:, None, :] - positions[None, :, :]).transpose(2, 0, 1))[~np.eye(num_uavs, dtype=bool)]
        if num_uavs == 1 or gap.min() >= min_separation:
            return positions


# ---------------------------------------------------------------------------------------------------- numpy
def action_to_motion(actions: np.ndarray, max_flight: float) -> tuple[np.ndarray, np.ndarray]:
    """Polar actions in ``[-1, 1]^2`` (shape (M, 2), already clipped) -> (alpha, d).

    ``alpha = pi (a_0 + 1)`` in [0, 2 pi] rad and ``d = d^max (a_1 + 1) / 2`` in [0, d^max] m.
    """
    alpha = np.pi * (actions[:, 0] + 1.0)
    distance = max_flight * (actions[:, 1] + 1.0) * 0.5
    return alpha, distance


def moves_to_polar(moves: np.ndarray) -> np.ndarray:
    """Moves (..., 2) -> the polar actions that fly them (..., 2).

    A move longer than 1 is shortened to length 1 (d^max) along its own direction. The heading
    ``a_0 = alpha / pi - 1`` lies in [-1, 1) (east is -1) and ``a_1 = 2 |move| - 1``; a move of
    length 0 gets the heading east.
    """
    moves = np.asarray(moves, dtype=np.float64)
    length = np.minimum(np.hypot(moves[..., 0], moves[..., 1]), 1.0)
    alpha = np.mod(np.arctan2(moves[..., 1], moves[..., 0]), 2.0 * np.pi)
    heading = np.where(alpha >= 2.0 * np.pi, 0.0, alpha) / np.pi - 1.0
    return np.stack((heading, 2.0 * length - 1.0), axis=-1)


def polar_to_moves(actions: np.ndarray) -> np.ndarray:
    """Polar actions (..., 2) in [-1, 1]^2 -> their moves ``d / d^max (cos alpha, sin alpha)`` (..., 2)."""
    actions = np.asarray(actions, dtype=np.float64)
    alpha = np.pi * (actions[..., 0] + 1.0)
    distance = (actions[..., 1] + 1.0) * 0.5
    return np.stack((distance * np.cos(alpha), distance * np.sin(alpha)), axis=-1)


def encode_moves(moves: np.ndarray, encoding: str) -> np.ndarray:
    """Moves (..., 2), at most 1 long, as actions of ``encoding``."""
    if encoding == "polar":
        return moves_to_polar(moves)
    if encoding == "cartesian":
        return np.asarray(moves, dtype=np.float64)
    raise ValueError(f"action_encoding={encoding!r} is invalid: allowed one of {ACTION_ENCODINGS}")


def decode_actions(actions: np.ndarray, encoding: str) -> np.ndarray:
    """Actions of ``encoding`` (..., 2), already clipped to [-1, 1]^2 -> the polar actions the env flies.

    ``"polar"``: unchanged. ``"cartesian"``: the action is the move, shortened to length 1 where it is longer
    (the corners of the square fly d^max diagonally).
    """
    if encoding == "polar":
        return np.asarray(actions, dtype=np.float64)
    if encoding == "cartesian":
        return moves_to_polar(actions)
    raise ValueError(f"action_encoding={encoding!r} is invalid: allowed one of {ACTION_ENCODINGS}")


def action_moves(actions: np.ndarray, encoding: str, max_flight: float) -> np.ndarray:
    """Actions of ``encoding`` (..., 2), clipped to [-1, 1]^2 here -> the moves they fly, in metres (..., 2)."""
    return max_flight * polar_to_moves(decode_actions(np.clip(np.asarray(actions, dtype=np.float64), -1, 1), encoding))


# ---------------------------------------------------------------------------------------------------- torch
def polar_to_moves_t(actions: th.Tensor) -> th.Tensor:
    """:func:`polar_to_moves` for tensors (differentiable)."""
    import torch as th

    alpha = th.pi * (actions[..., 0] + 1.0)
    distance = (actions[..., 1] + 1.0) * 0.5
    return th.stack((distance * th.cos(alpha), distance * th.sin(alpha)), dim=-1)


def moves_to_polar_t(moves: th.Tensor) -> th.Tensor:
    """:func:`moves_to_polar` for tensors at most 1 long: the heading wrapped into [-1, 1) (east is -1); a move of
    length 0 gets the heading east, and no gradient through its heading."""
    import torch as th

    length = th.sqrt((moves * moves).sum(dim=-1) + 1e-12)
    east = moves[..., 0] + (length < 1e-5).to(moves.dtype)  # a hover's heading: atan2(~0, ~1), finite gradient
    heading = th.remainder(th.atan2(moves[..., 1], east) / th.pi, 2.0) - 1.0
    return th.stack((heading, th.clamp(2.0 * length - 1.0, -1.0, 1.0)), dim=-1)


def encode_moves_t(moves: th.Tensor, encoding: str) -> th.Tensor:
    """:func:`encode_moves` for tensors."""
    if encoding == "polar":
        return moves_to_polar_t(moves)
    if encoding == "cartesian":
        return moves
    raise ValueError(f"action_encoding={encoding!r} is invalid: allowed one of {ACTION_ENCODINGS}")


def decode_moves_t(actions: th.Tensor, encoding: str) -> th.Tensor:
    """The moves (..., 2) that actions of ``encoding`` fly, for tensors (a Cartesian action is its own move)."""
    if encoding == "polar":
        return polar_to_moves_t(actions)
    if encoding == "cartesian":
        return actions
    raise ValueError(f"action_encoding={encoding!r} is invalid: allowed one of {ACTION_ENCODINGS}")


def waypoint_moves_t(point: th.Tensor, position: th.Tensor, reach: float) -> th.Tensor:
    """The moves (..., 2) toward ``point`` from ``position`` (both in units of the side L): the whole way, or
    ``reach`` = d^max / L of it, in units of d^max (at most 1 long)."""
    import torch as th

    delta = point - position
    length = th.sqrt((delta * delta).sum(dim=-1, keepdim=True) + 1e-12)
    return delta / th.clamp(length, min=reach)


def polar_move_error(actions: th.Tensor, targets: th.Tensor) -> th.Tensor:
    """The squared error of polar ``actions`` (..., 2) against ``targets``, shape (...): a cloning loss.

    The heading ``alpha = pi (a_0 + 1)`` is periodic: its error is the difference of ``a_0`` wrapped into
    [-1, 1) (half-turns), so ``a_0 = -1`` and ``+1``, both east, are the same heading, and the gradient
    takes the shorter way round. It is weighted by the target's distance ``d* = (a*_1 + 1) / 2`` (the
    heading of a hover does not matter); the distance error is that of ``a_1``. A plain squared error
    of the moves instead would stall with the heading opposite to the target (a stationary point) and
    pull the distance toward 0 while the heading is off.
    """
    import torch as th

    heading = th.remainder(actions[..., 0] - targets[..., 0] + 1.0, 2.0) - 1.0
    target_distance = (targets[..., 1] + 1.0) * 0.5
    return (target_distance * heading) ** 2 + (actions[..., 1] - targets[..., 1]) ** 2


__all__ = [
    "ACTION_ENCODINGS",
    "PAPER_UAV_STARTS",
    "action_moves",
    "action_to_motion",
    "decode_actions",
    "decode_moves_t",
    "default_uav_starts",
    "encode_moves",
    "encode_moves_t",
    "moves_to_polar",
    "moves_to_polar_t",
    "polar_move_error",
    "polar_to_moves",
    "polar_to_moves_t",
    "random_starts",
    "waypoint_moves_t",
]
