"""ROLLOUT, the planner that demonstrates: its guarantees against GREEDY, and its slot model by hand."""

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.uav.baselines import GreedyPlanner, RolloutPlanner
from sb3_mat.uav.episodes import run_episodes

SMALL = {"num_uavs": 2, "num_ues": 12, "num_slots": 5}
TINY = {"net_arch": [32, 32]}


def layout(config):
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=0)
    return env.ue_positions.copy()


@pytest.fixture(scope="module")
def small():
    config = MecConfig(**SMALL)
    ue = layout(config)
    return config, ue, RolloutPlanner(config, ue, rings=2, directions=12)


def plan_value(planner, path):
    """The planner's objective (f^e)^w f^u / E of a path (T + 1, M, 2), from its own slot model."""
    c = planner.config
    served, load, energy = np.zeros((1, c.num_ues)), np.zeros((1, c.num_uavs)), np.zeros(1)
    for points in path[1:]:
        now, count, spent = planner.slot_outcome(points[None])
        served, load, energy = served + now, load + count, energy + spent
    return float(planner.objective(served, load, energy)[0])


def test_rollout_flies_its_plan_and_scores_at_least_greedy(small):
    config, ue, planner = small
    flown = run_episodes(planner, config, episodes=1, seed=0, name="ROLLOUT")
    # The env is deterministic in the positions: the flown path is the plan (float32 observations: 1e-3 m).
    np.testing.assert_allclose(flown.trajectory[0], planner.waypoints(), atol=1e-3)
    assert flown.penalties.sum() == 0
    inner = planner.waypoints()[1:]
    assert (inner >= planner.margin - 1e-9).all() and (inner <= config.side_length - planner.margin + 1e-9).all()
    # The slot model agrees with the env on who was served: f^e at T from the env's info.
    served = np.zeros(config.num_ues)
    for points in planner.waypoints()[1:]:
        served += planner.slot_outcome(points[None])[0][0]
    assert flown.fairness_ue[0, -1] == pytest.approx(served.sum() ** 2 / (config.num_ues * (served**2).sum()))
    # Rollout's cost improvement: GREEDY (same candidates, same margin) is its base policy.
    greedy = GreedyPlanner(config, ue, rings=2, directions=12, margin=planner.margin)
    greedy_path = run_episodes(greedy, config, episodes=1, seed=0, name="GREEDY").trajectory[0]
    assert plan_value(planner, planner.waypoints()) >= plan_value(planner, greedy_path) - 1e-9


def test_rollout_slot_model_by_hand():
    # One UAV right above UE 0, UE 1 38 m away (out of range): UE 0 offloads, UE 1 computes locally.
    config = MecConfig(num_uavs=1, num_ues=2, num_slots=1, uav_starts=((50.0, 50.0),))
    planner = RolloutPlanner(config, np.array([[50.0, 50.0], [50.0, 88.0]]))
    served, load, energy = planner.slot_outcome(np.array([[[50.0, 50.0]]]))
    assert served.tolist() == [[True, False]] and load.tolist() == [[1]]
    # Mean task 12 kbit and 12e3 * 1900 cycles: local k f^2 F = 1e-28 * 1e18 * 2.28e7 = 2.28e-3 J;
    # offloading at 0 m: 0.1 W * 12e3 bit / (1e7 log2(1 + 3.2441e8 * 0.1 / 2500)) = 8.781e-6 J.
    rate = 1e7 * np.log2(1 + 1.42e-4 * 2.2846 / 1e-12 * 0.1 / 2500)
    assert energy[0] == pytest.approx(2.28e-3 + 0.1 * 12e3 / rate, rel=1e-9)
    assert 0.1 * 12e3 / rate == pytest.approx(8.781e-6, rel=1e-3)


def test_rollout_noisy_slot_model_by_hand():
    # Position errors of std 2 m: UAV 0 sits 18 m from UE 0 (1 sigma inside R^max = 20 m), UAV 1 exactly
    # 20 m from UE 1 and 22 m from UE 0; UE 2 is 50 m from both (never served).
    config = MecConfig(num_uavs=2, num_ues=3, num_slots=1, uav_starts=((10.0, 50.0), (50.0, 50.0)))
    ues = np.array([[28.0, 50.0], [70.0, 50.0], [10.0, 0.0]])
    planner = RolloutPlanner(config, ues, position_noise=2.0)
    served, load, energy = planner.slot_outcome(np.array([[[10.0, 50.0], [50.0, 50.0]]]))
    phi = {1.0: 0.8413447460685429, 0.0: 0.5, -1.0: 0.15865525393145707}  # standard normal CDF
    p0 = 1 - (1 - phi[1.0]) * (1 - phi[-1.0])  # UE 0: either UAV may cover it
    np.testing.assert_allclose(served[0], [p0, phi[0.0], 0.0], atol=1e-12)
    # UE 0 offloads to its nearest UAV (0), UE 1 to UAV 1: the loads are the probabilities.
    np.testing.assert_allclose(load[0], [p0, phi[0.0]], atol=1e-12)
    rho = 1.42e-4 * 2.2846 / 1e-12
    offload = [0.1 * 12e3 / (1e7 * np.log2(1 + rho * 0.1 / (2500 + d**2))) for d in (18.0, 20.0)]
    local = 2.28e-3
    expected = sum(p * e + (1 - p) * local for p, e in zip((p0, phi[0.0]), offload, strict=True)) + local
    assert energy[0] == pytest.approx(expected, rel=1e-9)
    # Almost no noise is the exact model.
    exact = RolloutPlanner(config, ues).slot_outcome(np.array([[[10.0, 50.0], [50.0, 50.0]]]))
    sharp = RolloutPlanner(config, ues, position_noise=1e-6).slot_outcome(np.array([[[10.0, 50.0], [50.0, 51.0]]]))
    assert exact[0].tolist() == [[True, True, False]] and sharp[0].tolist() == [[1.0, 0.0, 0.0]]


def test_rollout_objective_weights_by_hand():
    # S_n = (2, 1, 1): f^e = 16 / (3 * 6) = 8/9; C_m = (3, 1): f^u = 16 / (2 * 10) = 4/5; E = 0.5 J.
    config = MecConfig(num_uavs=2, num_ues=3, num_slots=2, uav_starts=((10.0, 50.0), (50.0, 50.0)))
    ues = np.zeros((3, 2))
    served, load, energy = np.array([[2.0, 1.0, 1.0]]), np.array([[3.0, 1.0]]), np.array([0.5])
    for w, k in ((1.0, 1.0), (2.0, 1.0), (2.0, 3.0), (0.0, 0.0)):
        planner = RolloutPlanner(config, ues, fairness_weight=w, energy_weight=k)
        expected = (8 / 9) ** w * (4 / 5) / 0.5**k
        assert planner.objective(served, load, energy)[0] == pytest.approx(expected, rel=1e-12)


def test_rollout_with_position_noise_scores_at_least_greedy(small):
    config, ue, _ = small
    planner = RolloutPlanner(config, ue, rings=2, directions=12, position_noise=1.5)
    greedy = GreedyPlanner(config, ue, rings=2, directions=12, margin=planner.margin)
    greedy_path = run_episodes(greedy, config, episodes=1, seed=0, name="GREEDY").trajectory[0]
    assert plan_value(planner, planner.waypoints()) >= plan_value(planner, greedy_path) - 1e-9
    exact = RolloutPlanner(config, ue, rings=2, directions=12)
    assert not np.array_equal(planner.waypoints(), exact.waypoints())  # a different plan, not the cached one


def test_rollout_rejects_bad_settings():
    config = MecConfig(**SMALL)
    with pytest.raises(ValueError, match=r"position_noise=-1 is invalid: allowed a finite number >= 0 \(m\)"):
        RolloutPlanner(config, layout(config), position_noise=-1)
    with pytest.raises(ValueError, match="fairness_weight=-1"):
        RolloutPlanner(config, layout(config), fairness_weight=-1)
    with pytest.raises(ValueError, match=r"energy_weight=nan is invalid: allowed a finite number >= 0"):
        RolloutPlanner(config, layout(config), energy_weight=float("nan"))
    with pytest.raises(ValueError, match="margin=60"):
        RolloutPlanner(config, layout(config), margin=60)


RANDOM_VIEW = {**SMALL, "ue_layout": "random", "obs_served": False, "obs_coverage": True, "action_encoding": "cartesian"}


def test_planner_per_layout_flies_greedy_of_each_copys_own_layout():
    from sb3_mat.envs import make_vec_env
    from sb3_mat.uav.baselines import PlannerPerLayout
    from sb3_mat.uav.episodes import layout_for_seed

    config = MecConfig(**RANDOM_VIEW)
    env = make_vec_env(2, seed=3, config=config)
    planner = PlannerPerLayout("GREEDY", env, seed=0)
    obs = env.reset()
    for _ in range(config.num_slots):
        actions, _ = planner.predict(obs)
        obs, _, dones, infos = env.step(actions)
    assert dones.all()
    flown = [infos[k * config.num_uavs]["fairness_ue"] for k in range(2)]
    # GREEDY planned for the layout that reset seed 3 + k draws, flown in the paper's view (S_n observed)
    paper = MecConfig(**{**RANDOM_VIEW, "obs_served": True, "obs_coverage": False, "action_encoding": "polar"})
    layouts = [layout_for_seed(paper, 3 + k) for k in range(2)]
    assert np.abs(layouts[0] - layouts[1]).max() > 1.0  # two copies, two layouts
    expected = [
        run_episodes(GreedyPlanner(paper, ue), paper, 1, seed=3 + k).fairness_ue[0, -1] for k, ue in enumerate(layouts)
    ]
    np.testing.assert_allclose(flown, expected, atol=1e-9)
    with pytest.raises(ValueError, match="are not the current state of the env's 2 copies"):
        planner.predict(np.zeros_like(obs))
    with pytest.raises(ValueError, match="planner 'RANDOM' cannot plan per layout: allowed one of"):
        PlannerPerLayout("RANDOM", env)
