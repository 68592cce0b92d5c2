"""Baselines: RANDOM stays inside, CIRCLE follows its circle, GREEDY covers at least as well as any single candidate."""

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.uav.baselines import CirclePolicy, GreedyPlanner, RandomPolicy, make_baseline
from sb3_mat.uav.episodes import run_episodes


def layout(config):
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=0)
    return env.ue_positions.copy()


@pytest.mark.parametrize("m", [1, 3, 4])
def test_random_stays_inside(m):
    config = MecConfig(num_uavs=m)
    result = run_episodes(RandomPolicy(config, seed=0), config, episodes=5, seed=0, name="RANDOM")
    assert (result.trajectory >= 0).all() and (result.trajectory <= config.side_length).all()
    assert result.penalties.sum() == 0  # never asked to leave the area
    moved = np.hypot(*np.diff(result.trajectory, axis=1).transpose(3, 0, 1, 2))
    assert moved.max() <= config.max_flight + 1e-9 and moved.mean() > 1.0


def test_circle_follows_the_described_path():
    config = MecConfig(num_uavs=4)
    ue = layout(config)
    policy = CirclePolicy(config, ue)
    center = ue.mean(axis=0)
    result = run_episodes(policy, config, episodes=1, seed=0, name="CIRCLE")
    path = result.trajectory[0]  # (T + 1, M, 2)
    radius = np.hypot(*(path - center).transpose(2, 0, 1))
    # From the paper's corner starts (35-60 m from the centroid) a UAV chases its moving point at d^max and
    # catches it within 6 slots, then stays on it: at slot t it is at the point of angle phi_m + 4 pi t / T.
    # (The policy reads positions from float32 observations, hence the 1e-3 m tolerance.)
    assert radius[0].min() > config.coverage_radius + 10
    np.testing.assert_allclose(radius[6:], config.coverage_radius, atol=1e-3)
    for t in range(6, config.num_slots + 1):
        angle = policy.phase + 4 * np.pi * t / config.num_slots
        expected = center + config.coverage_radius * np.stack((np.cos(angle), np.sin(angle)), axis=-1)
        np.testing.assert_allclose(path[t], expected, atol=1e-3)
    assert result.penalties.sum() == 0


def test_greedy_first_slot_beats_every_single_candidate():
    config = MecConfig(num_uavs=3)
    ue = layout(config)
    planner = GreedyPlanner(config, ue)
    env = uav_mec_v0.parallel_env(config=config)
    obs, _ = env.reset(seed=0)
    stacked = np.stack([obs[a] for a in env.possible_agents])
    actions, _ = planner.predict(stacked)
    _, _, _, _, infos = env.step(dict(zip(env.possible_agents, actions, strict=True)))
    served = int((infos["uav_0"]["offload"] > 0).sum())
    best_single = 0
    for m in range(3):
        for point in planner.candidates(config.start_positions[m], []):
            best_single = max(best_single, int((np.hypot(*(ue - point).T) <= config.coverage_radius).sum()))
    assert best_single > 0
    assert served >= best_single
    assert all(infos[a]["penalty"] == 0 for a in env.possible_agents)


def test_greedy_prefers_rarely_served():
    config = MecConfig(num_uavs=1, num_ues=4, uav_starts=[(50.0, 50.0)])
    ue = np.array([[25.0, 50.0], [22.0, 50.0], [75.0, 50.0], [78.0, 50.0]])
    # Two UEs on each side, out of range of a hover; those on the left were served 3 times already.
    served = np.array([3.0, 3.0, 0.0, 0.0])
    start = np.array([[50.0, 50.0]])
    target = GreedyPlanner(config, ue, fairness=2.0, lookahead=0.0).plan(start, served)[0]
    assert target[0] > 50.0 and np.hypot(*(ue[2:] - target).T).max() <= 20.0  # flies right and covers both
    # Counting UEs alone (fairness 0), both sides are worth 2: either is fine, hovering is not.
    target = GreedyPlanner(config, ue, fairness=0.0, lookahead=0.0).plan(start, served)[0]
    assert (np.hypot(*(ue - target).T) <= 20.0).sum() == 2


def test_greedy_beats_random_and_circle():
    config = MecConfig(num_uavs=3)
    ue = layout(config)
    fe = {name: run_episodes(make_baseline(name, config, ue, seed=0), config, 3, seed=0).fairness_ue[:, -1].mean()
          for name in ("RANDOM", "CIRCLE", "GREEDY")}  # fmt: skip
    assert fe["GREEDY"] > max(fe["RANDOM"], fe["CIRCLE"])


def test_bad_input():
    config = MecConfig(num_uavs=3)
    with pytest.raises(ValueError, match="per-agent observations"):
        RandomPolicy(config).predict(np.zeros((4, 10)))
    with pytest.raises(ValueError, match="baseline 'SMART' is unknown"):
        make_baseline("SMART", config, layout(config))
    with pytest.raises(ValueError, match="fairness"):
        GreedyPlanner(config, layout(config), fairness=-1)
