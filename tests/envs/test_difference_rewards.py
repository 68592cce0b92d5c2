"""Difference rewards (``reward_credit="difference"``): checked by hand and against an independent computation
of the counterfactual slot from the paper's equations."""

import math

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0

BACKENDS = ["numba", "numpy"]


def jain(x):
    x = np.asarray(x, float)
    return 0.0 if not (x * x).sum() else x.sum() ** 2 / (len(x) * (x * x).sum())


def team_term(c: MecConfig, ues, uavs, bits, cycles, served, load, absent=None):
    """f^u f^e / mean(E) of one slot, written from the paper's eqs. 3, 19, 20, 26 and 31 in plain loops; UAV
    ``absent`` cannot be offloaded to."""
    fairness_load, fairness_ue, energies = slot_outcome(c, ues, uavs, bits, cycles, served, load, absent)
    return fairness_load * fairness_ue / np.mean(energies)


def slot_outcome(c: MecConfig, ues, uavs, bits, cycles, served, load, absent=None):
    """f^u and f^e after one slot and the UEs' energies in it (the same plain loops); UAV ``absent`` cannot be
    offloaded to."""
    rho = c.g0 * c.G0 / (10 ** (c.noise_dbm / 10) / 1000)
    served, load = np.array(served, float), np.array(load, float)
    energies = []
    for n, (x, y) in enumerate(ues):
        best, choice = c.energy_coeff * c.ue_cpu_hz ** (c.energy_exponent - 1) * cycles[n], None  # local
        for m, (ux, uy) in enumerate(uavs):
            d = math.hypot(x - ux, y - uy)
            rate = c.bandwidth * math.log2(1 + rho * c.tx_power / (c.altitude**2 + d * d))
            energy = c.tx_power * bits[n] / rate
            if m != absent and d <= c.coverage_radius and bits[n] / rate < c.slot_duration and energy < best:
                best, choice = energy, m
        energies.append(best)
        if choice is not None:
            served[n] += 1
            load[choice] += 1 / len(ues)
    return jain(load), jain(served), energies


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_uav_first_slot_gets_the_team_reward(backend):
    # By hand: without the only UAV nobody offloads, so S stays 0 and f^e = 0 (Jain of zeros): R_{-0} = 0.
    kw = {"num_uavs": 1, "uav_starts": [(50.0, 50.0)], "action_encoding": "cartesian"}
    shared, diff = (
        uav_mec_v0.parallel_env(backend=backend, **kw),
        uav_mec_v0.parallel_env(backend=backend, reward_credit="difference", **kw),
    )
    shared.reset(seed=3)
    diff.reset(seed=3)
    action = {"uav_0": np.array([0.5, 0.0], np.float32)}
    r_shared = shared.step(action)[1]["uav_0"]
    r_diff = diff.step(action)[1]["uav_0"]
    assert r_shared > 0
    assert r_diff == pytest.approx(r_shared, rel=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_uav_that_serves_nobody_gets_zero_and_penalties_stay(backend):
    # UEs all in the south-west corner; uav_1 in the north-east covers none of them: the team term is the same
    # with or without it (its load is 0 either way), so r_1 = -p_1 exactly. uav_0 flies out of the area: -10.
    ues = np.array([[5.0, 5.0], [8.0, 12.0], [12.0, 6.0], [15.0, 15.0]])
    env = uav_mec_v0.parallel_env(
        backend=backend, num_uavs=2, num_ues=4, uav_starts=[(10.0, 10.0), (90.0, 90.0)], reward_credit="difference"
    )
    env.reset(seed=0, options={"ue_positions": ues})
    hover = np.array([0.0, -1.0], np.float32)  # polar: distance 0
    _, rewards, *_ = env.step({"uav_0": hover, "uav_1": hover})
    assert rewards["uav_1"] == 0.0
    assert rewards["uav_0"] > 0
    out = np.array([-0.5, 1.0], np.float32)  # polar: heading pi / 2 (north) ... from (90, 90) by 20 m: outside
    _, rewards, *_ = env.step({"uav_0": hover, "uav_1": out})
    assert rewards["uav_1"] == -10.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_difference_rewards_match_an_independent_counterfactual(backend):
    config = MecConfig(num_uavs=3, reward_credit="difference", action_encoding="cartesian")
    env = uav_mec_v0.parallel_env(backend=backend, config=config)
    team = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, action_encoding="cartesian")
    env.reset(seed=5)
    team.reset(seed=5)
    rng = np.random.default_rng(1)
    served, load = np.zeros(config.num_ues), np.zeros(3)
    checked = 0
    while env.agents:
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        _, shared, _, _, team_infos = team.step(actions)
        info = infos["uav_0"]
        uavs = [infos[f"uav_{m}"]["position"] for m in range(3)]
        r_full = team_term(config, env.ue_positions, uavs, info["task_bits"], info["task_cycles"], served, load)
        for m in range(3):
            penalty = infos[f"uav_{m}"]["penalty"]
            # the full team term is the shared reward the paper's env pays
            assert shared[f"uav_{m}"] == pytest.approx(r_full - penalty, rel=1e-9)
            r_absent = team_term(
                config, env.ue_positions, uavs, info["task_bits"], info["task_cycles"], served, load, absent=m
            )
            assert rewards[f"uav_{m}"] == pytest.approx(r_full - r_absent - penalty, rel=1e-7, abs=1e-9)
            checked += r_full - r_absent > 1e-6  # a UAV that made a difference
        np.testing.assert_array_equal(info["offload"], team_infos["uav_0"]["offload"])
        z = info["offload"]
        served += z > 0
        load += np.bincount(z, minlength=4)[1:] / config.num_ues
    assert checked > 10  # the check is not only of zeros


def test_validation_scores_the_paper_reward(tmp_path):
    # Agents that learn from difference rewards are still validated (best_model.zip) on the team's eq. 26 reward.
    from sb3_mat.zoo.training import _callbacks

    config = MecConfig(num_uavs=2, reward_credit="difference")
    schedule = {"eval_every": 1, "eval_episodes": 1, "checkpoint_every": 0}
    _, evaluation = _callbacks(tmp_path, "UavMec-M2-v0", config, 0, schedule, 40, 0, False)
    flown = evaluation.eval_env.get_attr("config")[0]
    assert flown.reward_credit == "shared" and flown == MecConfig(num_uavs=2)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("horizon", ["episode", "slot"])
def test_weighted_difference_rewards_match_an_independent_counterfactual(backend, horizon):
    # With reward_horizon="episode" the team's reward is J_t - J_{t-1}; without uav_m in slot t it would have been
    # J^{-m}_t - J_{t-1}, so r_m = J_t - J^{-m}_t - p_m. J here is f^u (f^e)^k / Ebar * (E_ref / Ebar)^(j - 1), Ebar
    # the UEs' mean energy over the slots so far; written out from the plain loops above. With the slot horizon J is
    # the same of the slot alone (Ebar its own mean energy) and J_{t-1} is 0.
    k, j = 4.0, 3.0
    kw = {"num_uavs": 3, "action_encoding": "cartesian", "reward_horizon": horizon}
    kw.update(fairness_exponent=k, reward_energy_exponent=j)
    config = MecConfig(reward_credit="difference", **kw)
    env, team = uav_mec_v0.parallel_env(backend=backend, config=config), uav_mec_v0.parallel_env(backend=backend, **kw)
    env.reset(seed=7)
    team.reset(seed=7)
    e_ref, n = config.local_task_energy, config.num_ues

    def objective(fairness_load, fairness_ue, energy_sum, slots):
        if horizon == "slot":
            energy_sum, slots = energy_sum - energy_before, 1  # this slot's energy only
        mean = energy_sum / (n * slots)
        return fairness_load * fairness_ue**k / mean * (e_ref / mean) ** (j - 1)

    rng = np.random.default_rng(2)
    served, load, energy_sum, before, t, checked = np.zeros(n), np.zeros(3), 0.0, 0.0, 0, 0
    while env.agents:
        energy_before = energy_sum
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        _, shared, _, _, _ = team.step(actions)
        t += 1
        info = infos["uav_0"]
        uavs = [infos[f"uav_{m}"]["position"] for m in range(3)]
        slot = (config, env.ue_positions, uavs, info["task_bits"], info["task_cycles"], served, load)
        f_u, f_e, energies = slot_outcome(*slot)
        full = objective(f_u, f_e, energy_sum + sum(energies), t)
        for m in range(3):
            penalty = infos[f"uav_{m}"]["penalty"]
            assert shared[f"uav_{m}"] == pytest.approx(full - before - penalty, rel=1e-7, abs=1e-9)
            f_u_m, f_e_m, energies_m = slot_outcome(*slot, absent=m)
            absent = objective(f_u_m, f_e_m, energy_sum + sum(energies_m), t)
            assert rewards[f"uav_{m}"] == pytest.approx(full - absent - penalty, rel=1e-7, abs=1e-9)
            checked += full - absent > 1e-6
        z = info["offload"]
        served += z > 0
        load += np.bincount(z, minlength=4)[1:] / n
        energy_sum += sum(energies)
        before = full if horizon == "episode" else 0.0
    assert checked > 10  # the check is not only of zeros
