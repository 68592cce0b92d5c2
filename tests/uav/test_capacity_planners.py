"""GREEDY and ROLLOUT under finite UAV capacity plan by the env's offloading rules (sb3_mat.uav.capacity)."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_mat.envs import MecConfig
from sb3_mat.envs import matching as mt
from sb3_mat.envs import system_model as sm
from sb3_mat.uav.planners import GreedyPlanner
from sb3_mat.uav.rollout import RolloutPlanner

PAPER = MecConfig(num_uavs=3)
UES = np.random.default_rng(0).uniform(0, 100, (50, 2))


def test_at_a_capacity_never_reached_the_planners_plan_as_without_one():
    rng = np.random.default_rng(1)
    positions, served = rng.uniform(0, 100, (16, 3, 2)), rng.integers(0, 5, (16, 50)).astype(float)
    free, roomy = GreedyPlanner(PAPER, UES), GreedyPlanner(PAPER.replace(uav_cpu_hz=1e15), UES)
    points, covered = free.plan_batch(positions, served)
    points_roomy, covered_roomy = roomy.plan_batch(positions, served)
    assert np.array_equal(points, points_roomy) and np.array_equal(covered, covered_roomy)
    outcome = RolloutPlanner(PAPER, UES).slot_outcome(points)
    outcome_roomy = RolloutPlanner(PAPER.replace(uav_cpu_hz=1e15, offloading="matching"), UES).slot_outcome(points)
    assert np.array_equal(outcome[0], outcome_roomy[0]) and np.array_equal(outcome[1], outcome_roomy[1])
    np.testing.assert_allclose(outcome[2], outcome_roomy[2], rtol=1e-12)


def mean_task_slot(config: MecConfig, points: np.ndarray) -> tuple[np.ndarray, ...]:
    """The inputs of matching.decide for one slot of mean tasks, from the system model's own functions."""
    bits = np.full(config.num_ues, 1000.0 * np.mean(config.task_kbits))
    cycles = bits * np.mean(config.cycles_per_bit)
    rho = sm.snr_coefficient(config.g0, config.G0, config.noise_dbm)
    options = sm.slot_options(config, rho, UES, points, bits, cycles)
    with np.errstate(divide="ignore", invalid="ignore"):
        hz = sm.uav_cpu_allocation(cycles, options[3], config.slot_duration)
    return (*sm.decision_inputs(config, options), hz)


@pytest.mark.parametrize("mode", ["argmin", "matching"])
def test_rollout_scores_a_slot_by_the_envs_rule(mode):
    config = PAPER.replace(uav_cpu_hz=5e7, offloading=mode)  # room for two mean tasks a UAV (about 23 MHz each)
    points = np.random.default_rng(2).uniform(0, 100, (12, 3, 2))
    served, load, energy = RolloutPlanner(config, UES).slot_outcome(points)
    for b in range(len(points)):
        z, e, _, _ = mt.decide(mode, *mean_task_slot(config, points[b]), config.capacity)
        assert served[b].tolist() == (z > 0).tolist()
        assert load[b].tolist() == [int((z == j + 1).sum()) for j in range(3)]
        assert energy[b] == pytest.approx(e.sum(), rel=1e-9)
    assert (load <= 2).all() and load.max() == 2  # the capacity binds


def test_greedy_covers_only_what_each_uav_can_take():
    config = PAPER.replace(uav_cpu_hz=5e7)
    planner = GreedyPlanner(config, UES)
    rng = np.random.default_rng(3)
    positions, served = rng.uniform(0, 100, (16, 3, 2)), np.zeros((16, 50))
    points, covered = planner.plan_batch(positions, served)
    _, free_covered = GreedyPlanner(PAPER, UES).plan_batch(positions, served)
    assert covered.sum(axis=1).max() <= 3 * 2 < free_covered.sum(axis=1).max()  # at most two mean tasks a UAV
    # each covered UE lies within R^max of a chosen point
    for b in range(16):
        d2 = ((UES[:, None, :] - points[b][None]) ** 2).sum(-1)
        assert (d2[covered[b]].min(axis=1) <= config.coverage_radius**2).all()


def test_the_capacity_rows_are_the_episodes_flown_under_each_capacity():
    from sb3_mat.uav.baselines import make_baseline
    from sb3_mat.uav.capacity import capacity_rows, capacity_table
    from sb3_mat.uav.episodes import run_episodes
    from sb3_mat.uav.experiments import layout_of

    rows, demand = capacity_rows(3, [1.0], episodes=1)
    assert set(rows) == {"RANDOM", "GREEDY"} and rows["RANDOM"][None][1] == rows["RANDOM"][1.0][1] == 1.0
    config = MecConfig(num_uavs=3, offloading="matching", uav_cpu_hz=demand)
    greedy = run_episodes(make_baseline("GREEDY", config, layout_of(config), seed=0), config, 1, seed=0)
    random = run_episodes(make_baseline("RANDOM", config, layout_of(config), seed=0), config, 1, seed=0)
    flown = np.linalg.norm(np.diff(greedy.trajectory[0], axis=0), axis=-1)  # (T, M)
    flight = sm.propulsion_energy(flown, config.slot_duration).sum() / 1e3
    expected = (greedy.fairness_ue[0, -1], greedy.total_energy[0] / random.total_energy[0], greedy.offloaded.mean(), flight)
    np.testing.assert_allclose(rows["GREEDY"][1.0], expected, rtol=1e-9)
    assert rows["GREEDY"][1.0][2] < rows["GREEDY"][None][2]  # fewer tasks offloaded: the capacity binds
    assert "| GREEDY | 1 | " in capacity_table(rows)
