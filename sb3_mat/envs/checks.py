"""The env's checks of what a caller passes in (actions, reset options): a clear one-line error for each mistake."""

from __future__ import annotations

import difflib
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from sb3_mat.envs import system_model as sm


def stack_actions(actions: dict[str, Any], agents: Sequence[str]) -> np.ndarray:
    """The agents' actions as one float32/float64 array (M, 2), or :func:`diagnose_actions`'s error."""
    try:
        values = [actions[agent] for agent in agents]
        a = np.array(values)
        ok = len(actions) == len(agents) and a.shape == (len(agents), 2) and a.dtype.kind in "fiu"
        # bools mixed with numbers stack as numbers: look at each agent's own array
        ok = ok and all(
            (isinstance(v, np.ndarray) and v.dtype.kind == "f") or np.asarray(v).dtype.kind in "fiu" for v in values
        )
        if ok and a.dtype != np.float32 and a.dtype != np.float64:  # the fused kernel is compiled for these two
            a = a.astype(np.float64)
    except (KeyError, ValueError, TypeError):
        ok = False
    if not ok:
        diagnose_actions(actions, agents)
    return a


def diagnose_actions(actions: Any, agents: Sequence[str]) -> None:
    """Raise the error that says what is wrong with ``actions`` (a dict from each live agent to 2 finite numbers)."""
    if not isinstance(actions, dict):
        raise TypeError(f"uav_mec_v0: actions must be a dict from agent name to action, got {type(actions).__name__}")
    unknown = sorted(set(actions) - set(agents), key=str)
    if unknown:
        raise ValueError(f"uav_mec_v0: unknown agent name(s) {unknown}: the live agents are {list(agents)}")
    missing = [agent for agent in agents if agent not in actions]
    if missing:
        raise ValueError(f"uav_mec_v0: no action for agent(s) {missing}: every live agent acts every slot")
    for agent in agents:
        try:
            kind = np.asarray(actions[agent]).dtype
        except (ValueError, TypeError) as err:  # a ragged nesting, say
            raise ValueError(f"uav_mec_v0: action of {agent} is not numeric: {actions[agent]!r}") from err
        if kind.kind not in "fiu":
            raise ValueError(
                f"uav_mec_v0: action of {agent} is not numeric: {actions[agent]!r} has dtype {kind}; allowed real numbers "
                "(float or int) in [-1, 1]"
            )
        value = np.asarray(actions[agent], dtype=np.float64)
        if value.shape != (2,):
            raise ValueError(f"uav_mec_v0: action of {agent} has shape {value.shape}: allowed shape (2,) in [-1, 1]")
        if not np.isfinite(value).all():
            raise ValueError(f"uav_mec_v0: action of {agent} is {value.tolist()}: NaN and inf are not allowed")
    raise AssertionError("unreachable: actions passed every check")  # pragma: no cover


def unknown_options(unknown: list, allowed: Sequence[str]) -> None:
    """A reset option key close to an allowed one is a misspelling: an error. Any other key is some caller's own
    (PettingZoo's API test passes ``{"options": 1}``): a warning."""
    for key in unknown:
        close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.7)
        if close:
            raise ValueError(f"reset options key {key!r} is unknown: did you mean {close[0]!r}? allowed keys {list(allowed)}")
    warnings.warn(f"reset options {unknown} are not used by uav_mec_v0: it takes {list(allowed)}", stacklevel=4)


def ue_positions(value: Any, num_ues: int, side_length: float) -> np.ndarray:
    """``reset(options={"ue_positions": ...})``'s array, checked: (N, 2), inside the area."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        raise ValueError(
            f"reset options['ue_positions']={shown} is invalid: allowed an array of numbers, shape ({num_ues}, 2)"
        ) from None
    if arr.shape != (num_ues, 2):
        raise ValueError(f"reset options['ue_positions'] has shape {arr.shape}: allowed ({num_ues}, 2) (num_ues, 2)")
    if not np.isfinite(arr).all() or (arr < 0).any() or (arr > side_length).any():
        raise ValueError(f"reset options['ue_positions'] must lie inside [0, {side_length}]^2 (side_length)")
    return arr.copy()


__all__ = [
    "InfeasibleTaskError",
    "diagnose_actions",
    "infeasible_task",
    "infeasible_ue",
    "stack_actions",
    "ue_positions",
    "unknown_options",
]


class InfeasibleTaskError(RuntimeError):
    """A UE's task cannot finish within ``T^max`` by any option. MecConfig refuses a ``ue_cpu_hz`` too slow for the
    largest task, so only rounding at that bound could raise it."""


def infeasible_ue(
    c: Any, rho: float, n: int, ue_positions: np.ndarray, positions: np.ndarray, bits: np.ndarray, cycles: np.ndarray
) -> InfeasibleTaskError:
    """The error for UE ``n``, whose every option the fused slot found infeasible: its times recomputed in numpy."""
    distance, time_local, _, time_tr, _ = sm.slot_options(c, rho, ue_positions, positions, bits, cycles)
    energy = np.zeros(c.num_ues)
    energy[n] = np.inf
    return infeasible_task(c, energy, time_local, time_tr, distance)


def infeasible_task(
    c: Any, energy: np.ndarray, time_local: np.ndarray, time_tr: np.ndarray, distance: np.ndarray
) -> InfeasibleTaskError:
    """The error for the first UE whose every option has infinite energy: its local time and its nearest UAV's."""
    n = int(np.flatnonzero(~np.isfinite(energy))[0])
    m = int(distance[n].argmin())
    return InfeasibleTaskError(
        f"UE {n}'s task cannot finish within T^max={c.slot_duration} s (slot_duration): local time "
        f"{time_local[n]:.4g} s at ue_cpu_hz={c.ue_cpu_hz:g}, nearest UAV {m} at {distance[n, m]:.4g} m "
        f"(coverage_radius={c.coverage_radius}) with transmission time {time_tr[n, m]:.4g} s"
    )
