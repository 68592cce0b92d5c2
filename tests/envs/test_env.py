"""The PettingZoo environment: API conformance, seeding, properties, bad input, rendering."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test, render_test

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.envs.config import default_uav_starts


def rollout(env, seed, steps=None, action_seed=0):
    """A whole episode under seeded random actions; returns every output."""
    rng = np.random.default_rng(action_seed)
    obs, infos = env.reset(seed=seed)
    trace = [(obs, infos)]
    while env.agents:
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        trace.append(env.step(actions))
    return trace


def assert_same(x, y):
    if isinstance(x, dict):
        assert x.keys() == y.keys()
        for k in x:
            assert_same(x[k], y[k])
    elif isinstance(x, (tuple, list)):
        assert len(x) == len(y)
        for a, b in zip(x, y, strict=False):
            assert_same(a, b)
    else:
        np.testing.assert_array_equal(x, y)


def test_parallel_api():
    parallel_api_test(uav_mec_v0.parallel_env(num_slots=5), num_cycles=30)
    parallel_api_test(uav_mec_v0.parallel_env(num_uavs=3, ue_layout="random", obs_time=True), num_cycles=30)


def test_aec_api():
    from pettingzoo.test import api_test

    api_test(uav_mec_v0.env(num_slots=5), num_cycles=20)


def test_render():
    render_test(lambda render_mode=None: uav_mec_v0.env(render_mode=render_mode, num_slots=5))
    env = uav_mec_v0.parallel_env(render_mode="rgb_array", num_uavs=3)
    rollout(env, seed=0)
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    assert image.std() > 0  # something was drawn


def test_render_without_mode_warns():
    env = uav_mec_v0.parallel_env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


@pytest.mark.parametrize("layout", ["fixed", "random"])
def test_multi_step_seed(layout):
    a = rollout(uav_mec_v0.parallel_env(ue_layout=layout), seed=3)
    b = rollout(uav_mec_v0.parallel_env(ue_layout=layout), seed=3)
    assert len(a) == 21
    assert_same(a, b)


def test_different_seeds_differ():
    e1, e2 = uav_mec_v0.parallel_env(ue_layout="random"), uav_mec_v0.parallel_env(ue_layout="random")
    e1.reset(seed=1)
    e2.reset(seed=2)
    assert not np.allclose(e1.ue_positions, e2.ue_positions)
    # The fixed layout ignores the reset seed and follows layout_seed.
    f1, f2 = uav_mec_v0.parallel_env(), uav_mec_v0.parallel_env()
    f1.reset(seed=1)
    f2.reset(seed=2)
    np.testing.assert_array_equal(f1.ue_positions, f2.ue_positions)
    f3 = uav_mec_v0.parallel_env(layout_seed=5)
    f3.reset(seed=1)
    assert not np.allclose(f1.ue_positions, f3.ue_positions)
    # The tasks follow the reset seed.
    t1 = rollout(f1, seed=1)[1][4]["uav_0"]["task_bits"]
    t2 = rollout(f2, seed=2)[1][4]["uav_0"]["task_bits"]
    assert not np.allclose(t1, t2)


def test_truncation_and_state():
    env = uav_mec_v0.parallel_env(num_uavs=3, num_slots=4)
    trace = rollout(env, seed=0)
    assert len(trace) == 5
    for _, _, terms, truncs, _ in trace[1:-1]:
        assert not any(terms.values()) and not any(truncs.values())
    assert all(trace[-1][3].values()) and not any(trace[-1][2].values())
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    obs = trace[-1][0]
    state = env.state()
    assert state.shape == env.state_space.shape == (3 * env.obs_dim,)
    np.testing.assert_array_equal(state, np.concatenate([obs[a] for a in env.possible_agents]))


def test_observation_layout():
    env = uav_mec_v0.parallel_env(
        num_uavs=3, num_ues=4, uav_starts=[(10, 10), (40, 50), (10, 90)], obs_time=True, obs_ue_positions=True
    )
    ue = np.array([[10.0, 10.0], [80, 80], [10, 85], [70, 20]])
    obs, _ = env.reset(seed=0, options={"ue_positions": ue})
    o = obs["uav_0"]
    assert o.dtype == np.float32 and o.shape == (2 + 2 + 4 + 3 + 1 + 8,)
    assert o[:2].tolist() == pytest.approx([0.1, 0.1])
    assert o[2:4].tolist() == pytest.approx([50 / (math.sqrt(2) * 100), 80 / (math.sqrt(2) * 100)])
    stay = np.array([0.0, -1.0], np.float32)
    obs, *_ = env.step(dict.fromkeys(env.agents, stay))
    o = obs["uav_2"]
    # uav_2's others: uav_0 (80 m) then uav_1 (sqrt(30^2 + 40^2) = 50 m)
    assert o[2:4].tolist() == pytest.approx([80 / (math.sqrt(2) * 100), 50 / (math.sqrt(2) * 100)])
    # UE 0 is under uav_0, UE 2 within 5 m of uav_2; UE 1 and UE 3 are out of range: S = (1, 0, 1, 0)
    assert o[4:8].tolist() == pytest.approx([1 / 20, 0, 1 / 20, 0])
    # c = (1/4, 0, 1/4): C / T
    assert o[8:11].tolist() == pytest.approx([0.25 / 20, 0, 0.25 / 20])
    assert o[11] == pytest.approx(1 / 20)  # t / T
    assert o[12:].tolist() == pytest.approx((ue / 100).reshape(-1).tolist())


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    num_uavs=st.integers(1, 6),
    num_ues=st.integers(1, 40),
    side=st.floats(20.0, 300.0),
    seed=st.integers(0, 2**16),
    data=st.data(),
)
def test_properties(num_uavs, num_ues, side, seed, data):
    env = uav_mec_v0.parallel_env(num_uavs=num_uavs, num_ues=num_ues, side_length=side, num_slots=8, ue_layout="random")
    obs, _ = env.reset(seed=seed)
    space = env.observation_space(env.agents[0])
    while env.agents:
        actions = {a: np.array(data.draw(st.lists(st.floats(-3, 3), min_size=2, max_size=2)), np.float32) for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        for agent in env.possible_agents:
            assert space.contains(obs[agent])
            info = infos[agent]
            x, y = info["position"]
            assert 0 <= x <= side and 0 <= y <= side
            assert 0 <= info["fairness_ue"] <= 1 + 1e-12 and 0 <= info["fairness_load"] <= 1 + 1e-12
            assert np.isfinite(info["energy"]) and info["energy"] > 0
            assert np.isfinite(rewards[agent])


def test_a_removed_field_at_its_one_value_still_loads():
    """Run folders written before reward_credit left keep loading: its one remaining value reads as its absence."""
    from sb3_mat.envs.config import MecConfig

    assert MecConfig.from_dict({**MecConfig().to_dict(), "reward_credit": "shared"}) == MecConfig()


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("num_uavs", 0),
        ("num_uavs", 2.5),
        ("num_ues", -1),
        ("num_slots", True),
        ("side_length", float("nan")),
        ("side_length", -5.0),
        ("max_flight", 0.0),
        ("coverage_radius", float("inf")),
        ("min_separation", -1.0),
        ("altitude", 0),
        ("bandwidth", -1.0),
        ("tx_power", 0.0),
        ("noise_dbm", float("nan")),
        ("energy_coeff", 0.0),
        ("energy_exponent", 0.5),
        ("g0", -1.0),
        ("G0", 0.0),
        ("slot_duration", 0.0),
        ("task_kbits", (14.0, 10.0)),
        ("task_kbits", (10.0,)),
        ("cycles_per_bit", (0.0, 5.0)),
        ("ue_cpu_hz", float("nan")),
        ("penalty", -10.0),
        ("uav_starts", [(10, 10), (90, 90)]),  # wrong length for M = 4
        ("uav_starts", [(10, 10), (90, 90), (10, 90), (190, 10)]),  # outside the area
        ("uav_starts", [(10, 10), (10.5, 10), (10, 90), (90, 10)]),  # too close
        ("ue_layout", "grid"),
        ("layout_seed", -1),
        ("obs_time", "yes"),
        ("reward_credit", "team"),
        ("reward_credit", "difference"),  # removed: difference rewards did not help
    ],
)
def test_bad_config(field, value):
    with pytest.raises(ValueError, match=field) as err:
        uav_mec_v0.parallel_env(**{field: value})
    assert "allowed" in str(err.value)


def test_unknown_field():
    with pytest.raises(ValueError, match=r"unknown MecConfig field.*'speed'"):
        uav_mec_v0.parallel_env(speed=3)


@pytest.mark.parametrize("m", [1, 4, 5, 9, 16, 30])
def test_default_starts_valid(m):
    starts = np.array(default_uav_starts(m, 100.0))
    assert starts.shape == (m, 2)
    assert (starts >= 0).all() and (starts <= 100).all()
    if m > 1:
        gap = np.linalg.norm(starts[:, None] - starts[None], axis=-1) + np.eye(m) * 1e9
        assert gap.min() >= 1.0
    MecConfig(num_uavs=m)  # validates


@pytest.mark.parametrize(
    ("actions", "message"),
    [
        ({"uav_0": [0, 0], "uav_1": [0, 0], "uav_2": [0, 0], "uav_3": [0, 0], "uav_9": [0, 0]}, "unknown agent.*uav_9"),
        ({"uav_0": [0, 0], "uav_1": [0, 0], "uav_2": [0, 0]}, r"no action for agent.*uav_3"),
        ({"uav_0": [0, 0], "uav_1": [0, 0, 0], "uav_2": [0, 0], "uav_3": [0, 0]}, r"uav_1 has shape \(3,\)"),
        ({"uav_0": [0, 0], "uav_1": [0, 0], "uav_2": [np.nan, 0], "uav_3": [0, 0]}, "uav_2.*NaN"),
        ({"uav_0": [0, 0], "uav_1": [0, 0], "uav_2": [0, 0], "uav_3": [np.inf, 0]}, "uav_3.*inf"),
        ({"uav_0": "up", "uav_1": [0, 0], "uav_2": [0, 0], "uav_3": [0, 0]}, "uav_0 is not numeric"),
        ({"uav_0": ["1", "0"], "uav_1": [0, 0], "uav_2": [0, 0], "uav_3": [0, 0]}, "uav_0 is not numeric.*dtype <U1"),
        ({"uav_0": [0, 0], "uav_1": [True, False], "uav_2": [0, 0], "uav_3": [0, 0]}, "uav_1 is not numeric.*dtype bool"),
        ({"uav_0": [0, 0], "uav_1": [0, 0], "uav_2": [1 + 2j, 0], "uav_3": [0, 0]}, "uav_2 is not numeric.*complex128"),
    ],
)
@pytest.mark.parametrize("backend", uav_mec_v0.BACKENDS)
def test_bad_actions(actions, message, backend):
    env = uav_mec_v0.parallel_env(backend=backend)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(actions)


def test_bad_reset_options():
    env = uav_mec_v0.parallel_env(num_ues=3)
    with pytest.raises(ValueError, match=r"ue_positions.*\(3, 2\)"):
        env.reset(options={"ue_positions": np.zeros((4, 2))})
    with pytest.raises(ValueError, match=r"ue_positions.*inside"):
        env.reset(options={"ue_positions": np.full((3, 2), 101.0)})
    with pytest.raises(ValueError, match=r"reset options key 'ue_postions' is unknown: did you mean 'ue_positions'\?"):
        env.reset(options={"ue_postions": np.zeros((3, 2))})
    with pytest.warns(UserWarning, match=r"reset options \['speed'\] are not used"):  # a key of some other caller
        env.reset(options={"speed": 1})
    with pytest.raises(TypeError, match=r"reset options=.*allowed None or a dict"):
        env.reset(options=[("ue_positions", None)])


def test_bad_render_mode_and_backend():
    with pytest.raises(ValueError, match="render_mode"):
        uav_mec_v0.parallel_env(render_mode="ansi")
    with pytest.raises(ValueError, match="backend='jax'"):
        uav_mec_v0.parallel_env(backend="jax")


def test_relative_ue_observation():
    env = uav_mec_v0.parallel_env(num_uavs=2, num_ues=2, uav_starts=[(10, 10), (90, 90)], obs_relative_ues=True)
    obs, _ = env.reset(seed=0, options={"ue_positions": np.array([[30.0, 50.0], [0.0, 100.0]])})
    space = env.observation_space("uav_0")
    assert space.shape == (2 + 1 + 2 + 2 + 4,) and space.low[-4:].tolist() == [-1] * 4 and space.low[0] == 0
    # UE n relative to UAV m, over L = 100: uav_0 sees (0.2, 0.4) and (-0.1, 0.9); uav_1 (-0.6, -0.4) and (-0.9, 0.1)
    assert obs["uav_0"][-4:].tolist() == pytest.approx([0.2, 0.4, -0.1, 0.9])
    assert obs["uav_1"][-4:].tolist() == pytest.approx([-0.6, -0.4, -0.9, 0.1])
    obs, *_ = env.step({"uav_0": np.array([-1.0, 1.0]), "uav_1": np.array([0.0, -1.0])})  # uav_0 east 20 m
    assert obs["uav_0"][-4:].tolist() == pytest.approx([0.0, 0.4, -0.3, 0.9])
    assert space.contains(obs["uav_0"]) and env.state_space.contains(env.state())
