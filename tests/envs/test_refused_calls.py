"""A refused ``step`` or ``reset`` changes nothing: the env then behaves exactly as a twin that never saw the call."""

import numpy as np
import pytest

from sb3_mat.envs import uav_mec_v0

STAY = np.array([0.0, -1.0], np.float32)  # polar: distance 0
EAST = np.array([-1.0, 1.0], np.float32)  # polar: heading 0, the full 20 m


@pytest.fixture(params=uav_mec_v0.BACKENDS)
def twins(request):
    """Two identical envs: one UAV 15 m east of one UE."""
    kwargs = dict(num_uavs=1, num_ues=1, uav_starts=[(65.0, 50.0)])
    envs = [uav_mec_v0.parallel_env(backend=request.param, **kwargs) for _ in range(2)]
    for env in envs:
        env.reset(seed=3, options={"ue_positions": np.array([[50.0, 50.0]])})
    return envs


def same_step(refused, twin, action):
    out_a, out_b = refused.step({"uav_0": action}), twin.step({"uav_0": action})
    np.testing.assert_array_equal(out_a[0]["uav_0"], out_b[0]["uav_0"])
    assert out_a[1] == out_b[1]
    for key in ("task_bits", "task_cycles", "position", "energy", "offload"):
        np.testing.assert_array_equal(out_a[4]["uav_0"][key], out_b[4]["uav_0"][key], err_msg=key)


def test_refused_steps_leave_the_env_as_it_was(twins):
    env, twin = twins
    with pytest.raises(ValueError, match="NaN"):
        env.step({"uav_0": np.array([np.nan, 0.0], np.float32)})
    with pytest.raises(ValueError):
        env.step({"uav_0": np.array([0.0, 1.0, 2.0], np.float32)})  # three numbers for a 2-d action
    np.testing.assert_array_equal(env.positions, twin.positions)
    for _ in range(3):  # the task draws of the next slots are the twin's: the RNG did not move
        same_step(env, twin, STAY)
    same_step(env, twin, EAST)


def test_a_refused_reset_keeps_the_rng_and_the_layout(twins):
    env, twin = twins
    same_step(env, twin, STAY)
    for bad, match in (
        ("abc", r"ue_positions'\]='abc' is invalid"),
        (np.zeros((2, 2)), "has shape"),
        ([[500.0, 0.0]], "inside"),
    ):
        with pytest.raises(ValueError, match=match):
            env.reset(seed=99, options={"ue_positions": bad})
    np.testing.assert_array_equal(env.ue_positions, twin.ue_positions)
    for _ in range(3):
        same_step(env, twin, STAY)
