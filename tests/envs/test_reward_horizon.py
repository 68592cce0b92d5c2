"""The episode-level reward (``MecConfig(reward_horizon="episode")``): each slot's reward is how much it raised
``J_t = f^u_t (f^e_t)^k / mean(E over the UEs and slots so far)``, so an episode's rewards sum to ``J_T``; and the
energy's exponent in the reward (``reward_energy_exponent``). Checked by hand from the slots' own figures on both
backends, and their errors."""

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.envs import system_model as sm
from sb3_mat.uav.experiments import paper_view

BACKENDS = ["numpy", "numba"]


def _fly(env, slots, seed=0):
    """Random moves for ``slots`` slots: each slot's (rewards, infos)."""
    rng = np.random.default_rng(seed)
    steps = []
    for _ in range(slots):
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        steps.append((rewards, infos))
    return steps


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("k", [1.0, 4.0])
def test_rewards_are_the_gains_of_the_episode_objective(backend, k):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, reward_horizon="episode", fairness_exponent=k)
    env.reset(seed=5)
    n, energy_sum, before, total = env.config.num_ues, 0.0, 0.0, 0.0
    steps = _fly(env, env.config.num_slots)
    for t, (rewards, infos) in enumerate(steps, start=1):
        info = infos["uav_0"]
        energy_sum += info["energy"]  # by hand: the mean UE energy over the slots so far
        objective = info["fairness_load"] * info["fairness_ue"] ** k / (energy_sum / (n * t))
        for agent in env.possible_agents:
            assert rewards[agent] == pytest.approx(objective - before - infos[agent]["penalty"], rel=1e-9, abs=1e-9)
        before = objective
        total += rewards["uav_0"] + infos["uav_0"]["penalty"]
    mean_energy = sum(i["uav_0"]["energy"] for _, i in steps) / (n * len(steps))
    last = steps[-1][1]["uav_0"]
    assert total == pytest.approx(last["fairness_load"] * last["fairness_ue"] ** k / mean_energy, rel=1e-9)
    gains = [r["uav_0"] + i["uav_0"]["penalty"] for r, i in steps[1:]]
    assert min(gains) < max(gains) and not np.allclose(gains, steps[0][0]["uav_0"])  # not one number each slot


def test_the_backends_agree_and_a_reset_starts_the_objective_again():
    envs = [uav_mec_v0.parallel_env(backend=b, num_uavs=2, reward_horizon="episode") for b in BACKENDS]
    for _ in range(2):  # the second episode checks that reset() starts J_t again from 0
        for env in envs:
            env.reset(seed=9)
        flown = [_fly(env, 7, seed=1) for env in envs]
        for (ra, _), (rb, _) in zip(*flown, strict=True):
            assert ra == pytest.approx(rb, rel=1e-9)
        first = flown[0][0]
        info = first[1]["uav_0"]
        # slot 1 of every episode: J_1 - J_0 with J_0 = 0, so the reward is J_1 itself
        expected = info["fairness_load"] * info["fairness_ue"] / (info["energy"] / envs[0].config.num_ues)
        assert first[0]["uav_0"] == pytest.approx(expected - info["penalty"], rel=1e-9)


def test_episode_objective_by_hand():
    # f^u 0.5, f^e 0.8, k 2; 6 J over 3 UEs and 2 slots: a mean of 1 J, so J = 0.5 * 0.64 / 1
    assert sm.episode_objective(0.5, 0.8, 6.0, 3, 2, 2.0) == pytest.approx(0.32)
    assert sm.episode_objective(1.0, 0.5, 3.0, 3, 1) == pytest.approx(0.5)


def test_the_horizon_is_a_view_of_the_same_scenario():
    assert paper_view(MecConfig(reward_horizon="episode")) == MecConfig()


@pytest.mark.parametrize("value", ["slots", "", 1, None])
def test_reward_horizon_errors(value):
    with pytest.raises(ValueError, match=r"reward_horizon=.* is invalid: allowed one of \('slot', 'episode'\)"):
        MecConfig(reward_horizon=value)


# The energy's exponent (``reward_energy_exponent`` j): f^u (f^e)^k / E * (E_ref / E)^(j - 1).
E_REF = 1e-28 * 1e9**2 * (12_000 * 1900)  # k_n (f^l)^(v - 1) times a mean task: 12 kbit x 1900 cycles per bit


def test_the_reference_energy_is_a_mean_task_run_locally():
    assert MecConfig().local_task_energy == pytest.approx(E_REF) and pytest.approx(2.28e-3) == E_REF


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("horizon", ["slot", "episode"])
def test_energy_exponent_weights_the_mean_energy(backend, horizon):
    k, j = 3.0, 4.0
    env = uav_mec_v0.parallel_env(
        backend=backend, num_uavs=3, fairness_exponent=k, reward_energy_exponent=j, reward_horizon=horizon
    )
    env.reset(seed=2)
    n, energy_sum, before = env.config.num_ues, 0.0, 0.0
    for t, (rewards, infos) in enumerate(_fly(env, 8), start=1):
        info = infos["uav_0"]
        energy_sum += info["energy"]
        mean = info["energy"] / n if horizon == "slot" else energy_sum / (n * t)
        level = info["fairness_load"] * info["fairness_ue"] ** k / mean * (E_REF / mean) ** (j - 1)
        expected = level if horizon == "slot" else level - before
        before = level
        assert rewards["uav_2"] == pytest.approx(expected - infos["uav_2"]["penalty"], rel=1e-9, abs=1e-9)
        assert (E_REF / mean) ** (j - 1) > 1.1  # the factor is not 1: the check can fail


def test_energy_exponent_one_is_the_papers_reward():
    paper, one = (uav_mec_v0.parallel_env(backend="numpy", **kw) for kw in ({}, {"reward_energy_exponent": 1.0}))
    paper.reset(seed=1)
    one.reset(seed=1)
    actions = {a: np.array([0.3, 0.9], np.float32) for a in paper.agents}
    assert paper.step(actions)[1] == one.step(actions)[1]


@pytest.mark.parametrize("value", [0, -1.0, 11.0, float("nan"), True, "2"])
def test_energy_exponent_errors(value):
    with pytest.raises(ValueError, match=r"reward_energy_exponent=.* is invalid: allowed a number in \(0, 10\]"):
        MecConfig(reward_energy_exponent=value)


def test_runs_are_scored_on_the_papers_reward_whatever_they_learnt():
    from sb3_mat.uav.experiments import PAPER_REWARD

    learnt = MecConfig(fairness_exponent=3.0, reward_horizon="episode", reward_energy_exponent=4.0)
    assert learnt.replace(**PAPER_REWARD) == MecConfig()


@pytest.mark.parametrize("backend", BACKENDS)
def test_saving_exponent_rewards_the_share_of_local_energy_saved(backend):
    """``J_t = (N T / E_ref) f^u_t (f^e_t)^k sigma_t^j``, sigma_t = 1 - (UE energy so far) / (the energy of computing
    every task so far locally, k_n f_l^(v-1) F_n summed), E_ref a mean task's local energy (12 kbit x 1900 cycles/bit
    by hand): the gains sum to J_T, by hand from the slots' info."""
    k, j = 4.0, 5.0
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, reward_horizon="episode", fairness_exponent=k,
                                  saving_exponent=j)  # fmt: skip
    env.reset(seed=3)
    c = env.config
    energy, local, before = 0.0, 0.0, 0.0
    for rewards, infos in _fly(env, c.num_slots, seed=2):
        info = infos["uav_0"]
        energy += info["energy"]
        local += c.energy_coeff * c.ue_cpu_hz ** (c.energy_exponent - 1) * float(np.sum(info["task_cycles"]))
        scale = c.num_ues * c.num_slots / (c.energy_coeff * c.ue_cpu_hz ** (c.energy_exponent - 1) * 12e3 * 1900)
        objective = scale * info["fairness_load"] * info["fairness_ue"] ** k * max(0.0, 1 - energy / local) ** j
        for agent in env.possible_agents:
            assert rewards[agent] == pytest.approx(objective - before - infos[agent]["penalty"], rel=1e-9, abs=1e-12)
        before = objective
    assert 0 < 1 - energy / local < 1 and before > 0  # random flight saves some energy, not all
    with pytest.raises(ValueError, match=r"MecConfig.saving_exponent=5.0 is invalid: allowed 0 unless reward_horizon"):
        MecConfig(saving_exponent=5.0)
