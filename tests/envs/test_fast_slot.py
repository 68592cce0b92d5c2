"""The fused (numba) slot agrees with the numpy reference, step by step."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sb3_mat.envs import uav_mec_v0


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    num_uavs=st.integers(1, 7),
    num_ues=st.integers(1, 60),
    side=st.floats(10.0, 200.0),
    coverage=st.floats(5.0, 80.0),
    min_separation=st.floats(0.0, 8.0),
    extras=st.booleans(),
    seed=st.integers(0, 2**20),
)
def test_backends_agree(num_uavs, num_ues, side, coverage, min_separation, extras, seed):
    kwargs = dict(
        num_uavs=num_uavs, num_ues=num_ues, side_length=side, coverage_radius=coverage, num_slots=12,
        ue_layout="random", obs_time=extras, obs_ue_positions=extras, obs_relative_ues=extras,
        uav_starts=[
            (side * (m + 1) / (num_uavs + 1), side * ((m * 7) % (num_uavs + 1) + 1) / (num_uavs + 2)) for m in range(num_uavs)
        ],
        min_separation=min(min_separation, 0.5 * side / (num_uavs + 2)),
    )  # fmt: skip
    fast = uav_mec_v0.parallel_env(backend="numba", **kwargs)
    slow = uav_mec_v0.parallel_env(backend="numpy", **kwargs)
    fast.reset(seed=seed)
    slow.reset(seed=seed)
    rng = np.random.default_rng(seed)
    while fast.agents:
        actions = {a: rng.uniform(-1.5, 1.5, 2).astype(np.float32) for a in fast.agents}
        out_f = fast.step(actions)
        out_s = slow.step(actions)
        for agent in fast.possible_agents:
            np.testing.assert_allclose(out_f[0][agent], out_s[0][agent], rtol=1e-6, atol=1e-7)
            np.testing.assert_allclose(out_f[1][agent], out_s[1][agent], rtol=1e-10)
            info_f, info_s = out_f[4][agent], out_s[4][agent]
            assert info_f.keys() == info_s.keys()
            np.testing.assert_array_equal(info_f["offload"], info_s["offload"])
            assert info_f["penalty"] == info_s["penalty"]
            for key in ("fairness_ue", "fairness_load", "energy", "task_bits", "task_cycles", "position"):
                np.testing.assert_allclose(info_f[key], info_s[key], rtol=1e-10, err_msg=key)
        assert out_f[3] == out_s[3]
    assert not slow.agents
