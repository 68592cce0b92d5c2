"""MecConfig's bounds: across them both backends stay finite and agree (hypothesis draws the configs)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import BOUNDS, MecConfig
from sb3_mat.envs.uav_mec_v0 import InfeasibleTaskError

# fields drawn log-uniformly over their bounds (the others uniformly)
_LOG = ("side_length", "max_flight", "coverage_radius", "altitude", "bandwidth", "tx_power", "energy_coeff", "g0", "G0",
        "slot_duration", "ue_cpu_hz")  # fmt: skip


def _value(draw, name: str) -> float:
    lo, hi = BOUNDS[name]
    if name in _LOG:
        return float(10 ** draw(st.floats(math.log10(lo), math.log10(hi))))
    return draw(st.floats(lo, hi))


def _pair(draw, name: str) -> tuple[float, float]:
    lo, hi = BOUNDS[name]
    a, b = sorted(10 ** draw(st.floats(math.log10(lo), math.log10(hi))) for _ in range(2))
    return (float(max(a, lo)), float(min(b, hi)))


@st.composite
def configs(draw) -> MecConfig:
    fields = {name: _value(draw, name) for name in (*_LOG, "noise_dbm", "energy_exponent", "penalty")}
    fields["min_separation"] = draw(st.floats(0.0, 0.01)) * fields["side_length"]  # below the default starts' gaps
    fields["task_kbits"] = _pair(draw, "task_kbits")
    fields["cycles_per_bit"] = _pair(draw, "cycles_per_bit")
    # a UE CPU fast enough for the largest task within a slot (MecConfig refuses a slower one)
    need = 1000.0 * fields["task_kbits"][1] * fields["cycles_per_bit"][1] / fields["slot_duration"]
    lo, hi = BOUNDS["ue_cpu_hz"]
    assume(need <= hi)
    fields["ue_cpu_hz"] = min(hi, max(need, float(10 ** draw(st.floats(math.log10(max(lo, need)), math.log10(hi))))))
    return MecConfig(
        num_uavs=draw(st.integers(1, 4)),
        num_ues=draw(st.integers(1, 30)),
        num_slots=3,
        obs_coverage=draw(st.booleans()),
        obs_served=draw(st.booleans()),
        action_encoding=draw(st.sampled_from(["polar", "cartesian"])),
        **fields,
    )


def _episode(config: MecConfig, backend: str, actions: np.ndarray):
    env = uav_mec_v0.parallel_env(config=config, backend=backend)
    obs, _ = env.reset(seed=0)
    record = [np.stack([obs[a] for a in env.possible_agents])]
    for step in actions:
        obs, rewards, _, _, infos = env.step({a: step[m] for m, a in enumerate(env.agents)})
        record.append(np.stack([obs[a] for a in env.possible_agents]))
        record.append(np.array([rewards[a] for a in env.possible_agents]))
        record.append(np.array([[infos[a]["energy"], infos[a]["fairness_ue"], infos[a]["fairness_load"]] for a in env.agents]))
    return record


def _outcome(config: MecConfig, backend: str, actions: np.ndarray):
    try:
        return _episode(config, backend, actions)
    except InfeasibleTaskError as err:  # only at the bound of ue_cpu_hz, by rounding: both backends must say so, of one UE
        return str(err).split(":")[0]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(config=configs(), data=st.data())
def test_backends_finite_and_agree_within_bounds(config, data):
    actions = np.array(
        data.draw(st.lists(st.floats(-1, 1), min_size=6 * config.num_uavs, max_size=6 * config.num_uavs)), np.float32
    ).reshape(3, config.num_uavs, 2)
    outcomes = {backend: _outcome(config, backend, actions) for backend in uav_mec_v0.BACKENDS}
    numba, numpy_ = outcomes["numba"], outcomes["numpy"]
    if isinstance(numba, str) or isinstance(numpy_, str):
        assert numba == numpy_
        return
    for a, b in zip(numba, numpy_, strict=True):
        assert np.isfinite(a).all() and np.isfinite(b).all()
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    ("field", "value"),
    [("tx_power", 1e-300), ("g0", 1e-300), ("G0", 1e-300), ("altitude", 1e300), ("ue_cpu_hz", 1e300),
     ("noise_dbm", 1e300), ("energy_exponent", 1e300), ("side_length", 1e300), ("energy_coeff", 1e300),
     ("num_uavs", 65), ("task_kbits", (1e-300, 1e-300))],
)  # fmt: skip
def test_out_of_bounds_is_a_one_line_error(field, value):
    with pytest.raises(ValueError, match=rf"^MecConfig\.{field}=.* is invalid: allowed .*\d") as err:
        MecConfig(**{field: value})
    assert "\n" not in str(err.value)
