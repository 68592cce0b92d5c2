"""Hand-worked checks of the system model (MODEL.md), numbers derived from the equations by hand."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sb3_mat.envs import system_model as sm
from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig

# Table III constants, written out here independently of the package.
B = 10e6  # Hz
P = 0.1  # W
H = 50.0  # m
SIGMA2 = 1e-12  # -90 dBm = 1e-9 mW = 1e-12 W
RHO = 1.42e-4 * 2.2846 / SIGMA2  # = 3.244132e8
D = 12_000.0  # bits (12 kbit, fixed by task_kbits=(12, 12))
F = D * 1900.0  # cycles (fixed by cycles_per_bit=(1900, 1900))
E_LOCAL = 1e-28 * (1e9) ** 3 * (F / 1e9)  # k f^v T^C = 1e-28 * 1e27 * 0.0228 s = 2.28e-3 J
STAY = -1.0  # a[1] = -1 -> d = 0


@pytest.fixture(params=uav_mec_v0.BACKENDS)
def backend(request):
    return request.param


def fixed_task_env(backend, **kw):
    return uav_mec_v0.parallel_env(backend=backend, task_kbits=(12, 12), cycles_per_bit=(1900, 1900), **kw)


def test_noise_and_rho():
    assert sm.noise_power_w(-90.0) == pytest.approx(1e-12)
    assert sm.snr_coefficient(1.42e-4, 2.2846, -90.0) == pytest.approx(3.244132e8, rel=1e-6)


def test_ue_directly_under_uav(backend):
    env = fixed_task_env(backend, num_uavs=1, num_ues=1, uav_starts=[(40.0, 60.0)])
    env.reset(seed=0, options={"ue_positions": np.array([[40.0, 60.0]])})
    _, rewards, _, _, infos = env.step({"uav_0": np.array([0.0, STAY], np.float32)})
    # r = B log2(1 + rho P / H^2) = 1e7 * log2(1 + 12976.53) bit/s
    rate = 1e7 * math.log2(1 + 0.1 * 3.244132e8 / 2500.0)
    assert rate == pytest.approx(1.36637e8, rel=1e-4)
    t_tr = D / rate  # ~8.78e-5 s
    e_tr = P * t_tr  # ~8.78e-6 J, far below the local 2.28e-3 J
    info = infos["uav_0"]
    assert info["offload"].tolist() == [1]
    assert info["energy"] == pytest.approx(e_tr, rel=1e-9)
    assert info["fairness_ue"] == 1.0 and info["fairness_load"] == 1.0
    assert rewards["uav_0"] == pytest.approx(1.0 / e_tr, rel=1e-9)  # f^u f^e / mean E, no penalty
    assert info["task_bits"].tolist() == [D] and info["task_cycles"].tolist() == [F]


@pytest.mark.parametrize(("offset", "offloads"), [(19.999, True), (20.001, False)])
def test_coverage_edge(offset, offloads, backend):
    env = fixed_task_env(backend, num_uavs=1, num_ues=1, uav_starts=[(50.0, 50.0)])
    env.reset(seed=0, options={"ue_positions": np.array([[50.0 + offset, 50.0]])})
    _, rewards, _, _, infos = env.step({"uav_0": np.array([0.0, STAY], np.float32)})
    info = infos["uav_0"]
    if offloads:
        rate = B * math.log2(1 + RHO * P / (H**2 + offset**2))
        assert info["offload"].tolist() == [1]
        assert info["energy"] == pytest.approx(P * D / rate, rel=1e-9)
    else:
        assert info["offload"].tolist() == [0]
        assert info["energy"] == pytest.approx(E_LOCAL, rel=1e-12)
        assert pytest.approx(2.28e-3) == E_LOCAL
        # nobody served: f^e = f^u = 0 and the reward is 0
        assert rewards["uav_0"] == 0.0


def test_local_energy_known_task():
    time, energy = sm.local_execution(np.array([2.28e7]), 1e9, 1e-28, 3.0)
    assert time[0] == pytest.approx(0.0228)
    assert energy[0] == pytest.approx(2.28e-3)


def test_argmin_picks_nearest_uav_and_load(backend):
    # Two UAVs at x=40 and x=60; UE 0 at x=45 (nearer UAV 0), UE 1 at x=58 (nearer UAV 1), UE 2 far.
    env = fixed_task_env(backend, num_uavs=2, num_ues=3, uav_starts=[(40.0, 50.0), (60.0, 50.0)])
    env.reset(seed=0, options={"ue_positions": np.array([[45.0, 50.0], [58.0, 50.0], [50.0, 95.0]])})
    stay = np.array([0.0, STAY], np.float32)
    _, rewards, _, _, infos = env.step({"uav_0": stay, "uav_1": stay})
    info = infos["uav_0"]
    assert info["offload"].tolist() == [1, 2, 0]
    # c = (1/3, 1/3): f^u = 1; S = (1, 1, 0): f^e = 2^2 / (3 * 2) = 2/3
    assert info["fairness_load"] == pytest.approx(1.0)
    assert info["fairness_ue"] == pytest.approx(2.0 / 3.0)
    e0 = P * D / (B * math.log2(1 + RHO * P / (H**2 + 5.0**2)))
    e1 = P * D / (B * math.log2(1 + RHO * P / (H**2 + 2.0**2)))
    total = e0 + e1 + E_LOCAL
    assert info["energy"] == pytest.approx(total, rel=1e-9)
    assert rewards["uav_1"] == pytest.approx((2.0 / 3.0) / (total / 3.0), rel=1e-9)


def test_tie_goes_to_lowest_index():
    local = np.array([1.0, 5.0])
    off = np.array([[1.0, 1.0], [2.0, 2.0]])
    feasible = np.ones((2, 2), bool)
    z, e = sm.offloading_decision(local, np.array([True, True]), off, feasible)
    assert z.tolist() == [0, 1] and e.tolist() == [1.0, 2.0]


def test_equidistant_uavs_tie_to_the_lower_index(backend):
    """A UE exactly between two UAVs (the same E^Tr to the last bit) offloads to the lower-indexed one, in both
    backends; a third UAV serves the UE under it, so the tie is not the only UE's decision."""
    env = fixed_task_env(backend, num_uavs=3, num_ues=2, uav_starts=[(40.0, 50.0), (60.0, 50.0), (50.0, 10.0)])
    env.reset(seed=0, options={"ue_positions": np.array([[50.0, 50.0], [50.0, 10.0]])})
    stay = np.array([0.0, STAY], np.float32)
    for order in (("uav_0", "uav_1", "uav_2"), ("uav_2", "uav_1", "uav_0")):  # the dict's order does not matter
        _, _, _, _, infos = env.step({a: stay for a in order})
        assert infos["uav_0"]["offload"].tolist() == [1, 3]
        # E^Tr at 10 m from each of the two, both below E^C: the UE pays the same whoever serves it
        e_tie = P * D / (B * math.log2(1 + RHO * P / (H**2 + 10.0**2)))
        assert e_tie < E_LOCAL
        assert infos["uav_0"]["energy"] == pytest.approx(e_tie + P * D / (B * math.log2(1 + RHO * P / H**2)), rel=1e-9)


@pytest.mark.parametrize(
    ("x", "expected"),
    [(np.zeros(5), 0.0), (np.full(5, 3.0), 1.0), (np.array([0, 0, 1.0, 0, 0]), 1 / 5), (np.array([1.0, 3.0]), 16 / 20)],
)
def test_jain_index(x, expected):
    assert sm.jain_index(x) == pytest.approx(expected)


def test_jain_index_over_a_batch():
    # rows: all zero (0), equal (1), one of five (1/5); the last axis is the one indexed
    batch = np.array([[[0.0] * 5, [3.0] * 5, [0, 0, 1.0, 0, 0]]])
    np.testing.assert_allclose(sm.jain_index(batch), [[0.0, 1.0, 0.2]])


def test_ue_load():
    z = np.array([0, 1, 1, 2, 0])
    assert sm.ue_load(z, 3).tolist() == [2 / 5, 1 / 5, 0.0]


def test_cpu_allocation_meets_deadline():
    f = sm.uav_cpu_allocation(np.array([2.28e7]), np.array([[0.0228]]), 1.0)
    assert f[0, 0] == pytest.approx(2.28e7 / (1.0 - 0.0228))


def test_a_ue_cpu_too_slow_for_the_largest_task_is_refused_at_config_time():
    # the largest task: 14 kbits x 2000 cycles/bit = 2.8e7 cycles, which must run within T^max = 1 s locally
    MecConfig(ue_cpu_hz=2.8e7)  # exactly in time: accepted
    with pytest.raises(ValueError) as err:
        MecConfig(ue_cpu_hz=2.7e7)
    message = str(err.value)
    assert message.startswith("MecConfig.ue_cpu_hz=27000000.0 is invalid: allowed >= 2.8e+07 Hz") and "\n" not in message
    assert "task_kbits=(10.0, 14.0)" in message and "slot_duration=1 s" in message
    with pytest.raises(ValueError, match=r"ue_cpu_hz=50000000\.0 is invalid: allowed >= 5\.6e"):
        MecConfig(ue_cpu_hz=5e7, slot_duration=0.5)  # the same task in half the time needs 56 MHz


def test_action_mapping():
    alpha, d = sm.action_to_motion(np.array([[-1.0, -1.0], [0.0, 1.0], [-0.5, 0.0]]), 20.0)
    assert alpha.tolist() == pytest.approx([0.0, math.pi, math.pi / 2])
    assert d.tolist() == pytest.approx([0.0, 20.0, 10.0])


class TestMotion:
    @pytest.fixture(autouse=True)
    def _backend(self, backend):
        self.backend = backend

    def env(self, starts):
        env = fixed_task_env(self.backend, num_uavs=len(starts), num_ues=5, uav_starts=starts)
        env.reset(seed=0)
        return env

    def test_leaving_the_area(self):
        env = self.env([(10.0, 10.0), (50.0, 50.0)])
        # uav_0 heads west (alpha = pi) 20 m -> x = -10: outside, stays, penalized.
        _, rewards, _, _, infos = env.step({"uav_0": np.array([0.0, 1.0]), "uav_1": np.array([0.0, STAY])})
        assert infos["uav_0"]["position"].tolist() == [10.0, 10.0]
        assert infos["uav_0"]["penalty"] == 10.0 and infos["uav_1"]["penalty"] == 0.0
        assert rewards["uav_1"] - rewards["uav_0"] == pytest.approx(10.0)

    def test_colliding_pair_both_stay(self):
        env = self.env([(10.0, 10.0), (30.0, 10.0)])
        # uav_0 east 10 m, uav_1 west 10 m: both candidates at (20, 10).
        _, _, _, _, infos = env.step({"uav_0": np.array([-1.0, 0.0]), "uav_1": np.array([0.0, 0.0])})
        assert infos["uav_0"]["position"].tolist() == [10.0, 10.0]
        assert infos["uav_1"]["position"].tolist() == [30.0, 10.0]
        assert infos["uav_0"]["penalty"] == 10.0 and infos["uav_1"]["penalty"] == 10.0

    def test_moving_into_vacated_position(self):
        env = self.env([(10.0, 10.0), (30.0, 10.0)])
        # uav_0 east 20 m into uav_1's old spot while uav_1 flies north 20 m: both move.
        _, _, _, _, infos = env.step({"uav_0": np.array([-1.0, 1.0]), "uav_1": np.array([-0.5, 1.0])})
        assert infos["uav_0"]["position"] == pytest.approx([30.0, 10.0])
        assert infos["uav_1"]["position"] == pytest.approx([30.0, 30.0])
        assert infos["uav_0"]["penalty"] == 0.0 and infos["uav_1"]["penalty"] == 0.0

    def test_moving_onto_hovering_uav(self):
        env = self.env([(10.0, 10.0), (30.0, 10.0)])
        # uav_1 hovers (d = 0), so its next position is its current one: a too-close pair.
        _, _, _, _, infos = env.step({"uav_0": np.array([-1.0, 1.0]), "uav_1": np.array([0.0, STAY])})
        assert infos["uav_0"]["position"].tolist() == [10.0, 10.0]
        assert infos["uav_0"]["penalty"] == 10.0 and infos["uav_1"]["penalty"] == 10.0

    def test_outside_candidate_counts_at_old_position(self):
        env = self.env([(0.5, 50.0), (10.0, 50.0)])
        # uav_0 tries to leave west (stays at (0.5, 50)); uav_1 flies west 9 m to (1, 50): 0.5 m from
        # uav_0's old position, closer than R^u = 1 -> uav_1 stays too.
        _, _, _, _, infos = env.step({"uav_0": np.array([0.0, 1.0]), "uav_1": np.array([0.0, -0.1])})
        assert infos["uav_0"]["position"].tolist() == [0.5, 50.0]
        assert infos["uav_1"]["position"].tolist() == [10.0, 50.0]
        assert infos["uav_1"]["penalty"] == 10.0

    def test_clipping(self):
        env = self.env([(50.0, 50.0)])
        _, _, _, _, infos = env.step({"uav_0": np.array([-7.0, 3.0])})  # clipped to (-1, 1): east 20 m
        assert infos["uav_0"]["position"] == pytest.approx([70.0, 50.0])


# Edges and defaults that mutation testing (make mutate, docs/mutation.md) found unchecked; each value by hand.


def test_the_area_includes_its_edges():
    points = np.array([[0.0, 0.0], [100.0, 100.0], [0.0, 100.0], [-1e-9, 50.0], [50.0, 100.0 + 1e-9]])
    assert sm.inside_area(points, 100.0).tolist() == [True, True, True, False, False]
    assert sm.inside_area(np.array([100.0, 0.0]), 100.0)  # one point (2,) gives one answer


def test_uavs_exactly_min_separation_apart_are_not_too_close():
    positions = np.array([[10.0, 50.0], [40.0, 50.0]])  # 30 m apart; both hover
    hover = (np.zeros(2), np.zeros(2))
    _, stays = sm.move_uavs(positions, *hover, side_length=100.0, min_separation=30.0)
    assert stays.tolist() == [False, False]  # R^u = 30 m: 30 m apart is allowed
    _, stays = sm.move_uavs(positions, *hover, side_length=100.0, min_separation=30.0 + 1e-9)
    assert stays.tolist() == [True, True]


def test_jain_index_of_fractions_and_of_a_batch():
    # (0.5 + 0.5)^2 / (2 * 0.5) = 1; (0.2 + 0.6)^2 / (2 * 0.4) = 0.8; all zero: 0
    assert sm.jain_index(np.array([0.5, 0.5])) == pytest.approx(1.0)
    assert sm.jain_index(np.array([0.2, 0.6])) == pytest.approx(0.8)
    batch = np.array([[0.5, 0.5], [0.2, 0.6], [0.0, 0.0]])  # 3 rows of 2: the batch branch
    np.testing.assert_allclose(sm.jain_index(batch), [1.0, 0.8, 0.0])


def test_the_reward_functions_default_to_the_paper_and_weigh_energy_by_its_power():
    # eq. 26 with k = j = 1: f^u f^e / mean E - p = 0.9 * 0.5 / 2 - (0, 1)
    np.testing.assert_allclose(sm.reward(0.9, 0.5, np.array([1.0, 3.0]), np.array([0.0, 1.0])), [0.225, -0.775])
    assert sm.energy_weighted(0.6, 2.0) == pytest.approx(0.3)
    assert sm.energy_weighted(0.6, 2.0, 2.0, 4.0) == pytest.approx(0.3 * 4.0 / 2.0)  # j = 2: times E_ref / E
    assert sm.episode_objective(1.0, 0.5, 6.0, 3, 1) == pytest.approx(0.25)  # a mean of 2 J: 0.5 / 2


def test_deadlines_at_their_edges():
    """A task that runs locally in exactly T^max is in time (T^L <= T^max); offloading needs T^tr < T^max (eq. 32
    divides by T^max - T^tr), and a UE exactly R^max away is covered."""
    c = SimpleNamespace(coverage_radius=20.0, slot_duration=1.0)
    distance = np.array([[20.0, 20.0 + 1e-9, 5.0]])
    time_local, energy_local = np.array([1.0]), np.array([2.0])
    time_tr, energy_tr = np.array([[0.5, 0.5, 1.0]]), np.array([[0.1, 0.1, 0.1]])
    _, local_ok, _, offload_ok = sm.decision_inputs(c, (distance, time_local, energy_local, time_tr, energy_tr))
    assert local_ok.tolist() == [True]
    assert offload_ok.tolist() == [[True, False, False]]


@pytest.mark.parametrize(("distance", "slot"), [(20.0, 0.5), (20.0, 2.0)])
def test_flight_energy_is_the_power_at_the_slots_speed_times_the_slot(distance, slot):
    speed = distance / slot  # 40 and 10 m/s
    expected = sm.propulsion_power(np.array([speed]))[0] * slot
    assert sm.propulsion_energy(np.array([distance]), slot)[0] == pytest.approx(expected)
    assert expected != pytest.approx(sm.propulsion_power(np.array([distance * slot]))[0] * slot)  # the test can tell
