"""The action encodings and the coverage observation (docs/MODEL.md "Action" and "Coverage observation").

Expected numbers are worked out by hand from the definitions, or from an independent finite difference.
"""

import math

import numpy as np
import pytest

from sb3_mat.envs import system_model as sm
from sb3_mat.envs import uav_mec_v0
from sb3_mat.envs.config import MecConfig
from sb3_mat.uav.baselines import make_baseline
from sb3_mat.uav.episodes import run_episodes
from sb3_mat.uav.experiments import layout_of


@pytest.fixture(params=uav_mec_v0.BACKENDS)
def backend(request):
    return request.param


def test_moves_to_polar_by_hand():
    # north at full length: alpha = pi/2 -> a_0 = 1/2 - 1 = -0.5, a_1 = 2 * 1 - 1 = 1
    # west at half length: alpha = pi -> a_0 = 0, a_1 = 0; east at 0.25: a_0 = -1, a_1 = -0.5
    moves = np.array([[0.0, 1.0], [-0.5, 0.0], [0.25, 0.0]])
    np.testing.assert_allclose(sm.moves_to_polar(moves), [[-0.5, 1.0], [0.0, 0.0], [-1.0, -0.5]], atol=1e-12)
    # longer than 1: shortened along its direction (the square's corner (1, 1) flies d^max to the north-east)
    np.testing.assert_allclose(sm.moves_to_polar(np.array([1.0, 1.0])), [0.25 - 1.0, 1.0], atol=1e-12)


def test_polar_round_trip():
    rng = np.random.default_rng(0)
    angle = rng.uniform(0, 2 * np.pi, 200)
    length = rng.uniform(0.01, 1.0, 200)
    moves = np.stack((length * np.cos(angle), length * np.sin(angle)), axis=-1)
    np.testing.assert_allclose(sm.polar_to_moves(sm.moves_to_polar(moves)), moves, atol=1e-12)
    np.testing.assert_allclose(sm.polar_to_moves(sm.encode_moves(moves, "polar")), moves, atol=1e-12)
    np.testing.assert_array_equal(sm.encode_moves(moves, "cartesian"), moves)


def test_unknown_encoding_is_named():
    with pytest.raises(ValueError, match=r"action_encoding='compass'.*polar.*cartesian"):
        sm.encode_moves(np.zeros(2), "compass")
    with pytest.raises(ValueError, match=r"MecConfig\.action_encoding='compass' is invalid"):
        MecConfig(action_encoding="compass")


@pytest.mark.parametrize(
    ("action", "expected"),
    [
        ((0.5, 0.0), (50.0, 40.0)),  # half of d^max = 10 m east
        ((0.0, -1.0), (40.0, 20.0)),  # d^max south
        ((1.0, 1.0), (40.0 + 20 / math.sqrt(2), 40.0 + 20 / math.sqrt(2))),  # the corner: d^max diagonally
        ((0.0, 0.0), (40.0, 40.0)),  # hover
        ((3.0, 0.0), (60.0, 40.0)),  # clipped to [-1, 1] first
    ],
)
def test_cartesian_moves_in_the_env(backend, action, expected):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=1, uav_starts=[(40.0, 40.0)], action_encoding="cartesian")
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"uav_0": np.array(action, np.float32)})
    np.testing.assert_allclose(infos["uav_0"]["position"], expected, atol=1e-4)
    assert infos["uav_0"]["penalty"] == 0.0


def test_cartesian_action_leaving_the_area_is_refused(backend):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=1, uav_starts=[(5.0, 50.0)], action_encoding="cartesian")
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"uav_0": np.array([-1.0, 0.0], np.float32)})
    np.testing.assert_allclose(infos["uav_0"]["position"], (5.0, 50.0))
    assert infos["uav_0"]["penalty"] == 10.0


def test_cartesian_nan_is_an_error(backend):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=1, action_encoding="cartesian")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN and inf are not allowed"):
        env.step({"uav_0": np.array([np.nan, 0.0], np.float32)})


def test_greedy_flies_the_same_paths_in_both_encodings():
    results = []
    for encoding in ("polar", "cartesian"):
        config = MecConfig(num_uavs=3, action_encoding=encoding)
        planner = make_baseline("GREEDY", config, layout_of(config), seed=0)
        results.append(run_episodes(planner, config, 2, seed=0))
    np.testing.assert_allclose(results[0].trajectory, results[1].trajectory, atol=1e-6)
    np.testing.assert_allclose(results[0].fairness_ue, results[1].fairness_ue)


def test_jain_gradient_weights_match_a_finite_difference():
    served = np.array([0.0, 1.0, 3.0, 2.0, 5.0])
    w = sm.jain_gradient_weights(served)
    # by hand: sum S = 11, sum S^2 = 39, w_n = 1 - 11 S_n / 39
    np.testing.assert_allclose(w, 1.0 - 11.0 * served / 39.0)
    a, b = served.sum(), (served**2).sum()
    for n in range(len(served)):
        bumped = served.copy()
        bumped[n] += 1e-6
        derivative = (sm.jain_index(bumped) - sm.jain_index(served)) / 1e-6
        assert derivative == pytest.approx(2 * a / (len(served) * b) * w[n], rel=1e-4, abs=1e-9)
    np.testing.assert_array_equal(sm.jain_gradient_weights(np.zeros(4)), np.ones(4))


def test_coverage_features_by_hand():
    # One UAV at (50, 50), d^max 20, R^max 20, L 100, N = 2 UEs; rings (1,) and 4 directions: probes at
    # (50, 50), (70, 50), (50, 70), (30, 50), (50, 30).
    ues = np.array([[50.0, 60.0], [75.0, 50.0]])  # UE 0 is 10 m north; UE 1 is 25 m east
    served = np.array([0.0, 2.0])  # w = 1 - 2 S_n / 4 = (1, 0)
    points = sm.coverage_points(np.array([[50.0, 50.0]]), 20.0, rings=(1.0,), directions=4)
    f = sm.coverage_features(points, ues, served, 20.0, 100.0)
    # within 20 m of each probe: centre {0}; east (70,50) {0 (dist 22.4 no), 1 (5)} = {1}; north (50,70) {0};
    # west (30,50): none (UE 0 at 22.4); south (50,30): none (UE 0 at 30)
    scale = 100.0**2 / (2 * math.pi * 20.0**2)
    np.testing.assert_allclose(f[0, :5], np.array([1, 1, 1, 0, 0]) * scale)
    np.testing.assert_allclose(f[0, 5:], np.array([1, 0, 1, 0, 0]) * scale)


def test_coverage_observation_in_the_env(backend):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=2, num_ues=3, obs_coverage=True, uav_starts=[(10, 10), (60, 30)])
    ues = np.array([[10.0, 25.0], [80.0, 30.0], [50.0, 90.0]])
    obs, _ = env.reset(seed=0, options={"ue_positions": ues})
    plain = uav_mec_v0.parallel_env(backend=backend, num_uavs=2, num_ues=3).observation_space("uav_0").shape[0]
    probes = 1 + len(uav_mec_v0.COVERAGE_RINGS) * uav_mec_v0.COVERAGE_DIRECTIONS
    assert env.observation_space("uav_0").shape == (plain + 2 * probes + 2,)
    block = obs["uav_1"][plain:]
    # the centre probe of uav_1 at (60, 30): only UE 1 (20 m away) is within R^max = 20
    scale = 100.0**2 / (3 * math.pi * 20.0**2)
    assert block[0] == pytest.approx(scale, rel=1e-6)
    np.testing.assert_allclose(block[-2:], [(10 - 60) / 100, (10 - 30) / 100], atol=1e-7)  # uav_0 seen from uav_1
    # after a slot in which uav_0 hovers over UE 0 (15 m away) and uav_1 over UE 1: S = (1, 1, 0),
    # w = 1 - 1 * 2 / 2 = 0 for both, 1 for UE 2; uav_1's centre probe holds UE 1 with weight 0
    obs, *_ = env.step({"uav_0": np.array([0.0, -1.0], np.float32), "uav_1": np.array([0.0, -1.0], np.float32)})
    block = obs["uav_1"][plain:]
    assert block[0] == pytest.approx(scale, rel=1e-6)
    assert block[probes] == pytest.approx(0.0, abs=1e-7)
    assert env.observation_space("uav_1").contains(obs["uav_1"])


def test_coverage_probes_set_by_the_config(backend):
    # One ring of 4 probes at d^max = 20 m around uav_0 at (50, 50): the same sums as the hand count above.
    ues = np.array([[50.0, 60.0], [75.0, 50.0]])
    env = uav_mec_v0.parallel_env(
        backend=backend, num_uavs=1, num_ues=2, obs_coverage=True, coverage_rings=[1.0], coverage_directions=4,
        uav_starts=[(50, 50)],
    )  # fmt: skip
    obs, _ = env.reset(seed=0, options={"ue_positions": ues})
    plain = uav_mec_v0.parallel_env(backend=backend, num_uavs=1, num_ues=2).observation_space("uav_0").shape[0]
    assert env.observation_space("uav_0").shape == (plain + 2 * 5,)
    scale = 100.0**2 / (2 * math.pi * 20.0**2)
    np.testing.assert_allclose(obs["uav_0"][plain : plain + 5], np.array([1, 1, 1, 0, 0]) * scale, rtol=1e-6)
    config = env.config
    assert config.coverage_rings == (1.0,) and MecConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match=r"MecConfig.coverage_rings=\(\) is invalid: allowed 1 to 16 radii"):
        MecConfig(coverage_rings=())
    with pytest.raises(ValueError, match=r"MecConfig\.coverage_directions=0 is invalid: allowed an integer in"):
        MecConfig(coverage_directions=0)


def test_both_backends_agree_with_coverage_and_cartesian():
    runs = []
    for backend in uav_mec_v0.BACKENDS:
        env = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, obs_coverage=True, action_encoding="cartesian")
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(1)
        trace = []
        for _ in range(20):
            actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
            obs, rewards, *_ = env.step(actions)
            trace.append(np.concatenate([obs[a] for a in env.possible_agents] + [list(rewards.values())]))
        runs.append(np.array(trace))
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-5, atol=1e-5)


def test_cartesian_waypoint_actor_emits_its_moves_and_passes_gradients():
    import torch as th

    from sb3_mat.uav.policy import WaypointActor

    actor = WaypointActor(2, 4, 2, [8], th.nn.ReLU, True, reach=0.2, action_encoding="cartesian", relative=False)
    obs = th.tensor([[[0.5, 0.5, 0.0, 0.0]], [[0.1, 0.9, 0.0, 0.0]]], requires_grad=True)  # (M=2, B=1, 4)
    with th.no_grad():
        for w in actor.mlp.weights:
            w.zero_()
        actor.mlp.biases[-1].copy_(th.tensor([[0.0, 0.0]]))  # point sigmoid(0) = (0.5, 0.5), the centre
    actions = actor(obs)
    # agent 0 sits on the point: no move; agent 1 at (0.1, 0.9) is 0.4 sqrt(2) L away: d^max toward (+1, -1)
    np.testing.assert_allclose(actions[0, 0].detach().numpy(), [0.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(actions[1, 0].detach().numpy(), [1 / math.sqrt(2), -1 / math.sqrt(2)], atol=1e-6)
    actions[1].sum().backward()
    assert all(b.grad is not None and th.isfinite(b.grad).all() for b in actor.mlp.biases)
    assert actor.mlp.biases[-1].grad.abs().sum() > 0


def test_actions_read_as_moves_in_each_encoding():
    import torch as th

    from sb3_mat.envs.geometry import decode_moves_t

    a = th.rand(2, 3, 2) * 2 - 1
    np.testing.assert_allclose(decode_moves_t(a, "cartesian").numpy(), a.numpy())
    x = a.numpy()  # polar: heading pi (a_0 + 1), distance (a_1 + 1) / 2
    by_hand = 0.5 * (x[..., 1:] + 1) * np.stack((np.cos(np.pi * (x[..., 0] + 1)), np.sin(np.pi * (x[..., 0] + 1))), -1)
    np.testing.assert_allclose(decode_moves_t(a, "polar").numpy(), by_hand, atol=1e-6)


def test_noise_floor_holds_in_training():
    from sb3_mat import MAT
    from sb3_mat.envs import make_vec_env

    env = make_vec_env(2, seed=0, num_uavs=2, num_ues=5, num_slots=3)
    model = MAT(
        "MlpPolicy", env, noise_sigma=0.5, noise_decay=0.5, noise_decay_unit="episode", noise_min_sigma=0.1,
        learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0,
    )  # fmt: skip
    model.learn(2 * 2 * 3 * 4)  # 4 episodes of each copy: 0.5 * 0.5^4 = 0.03 < the floor
    assert model.exploration_sigma == pytest.approx(0.1)


def test_critic_layer_norm_matches_a_plain_computation():
    import torch as th

    from sb3_mat.policies.mat_policy import BatchedMLP, MATPolicy

    th.manual_seed(0)
    mlp = BatchedMLP(2, 3, [5, 4], 1, th.nn.ReLU, side_dim=2, layer_norm=True)
    x, side = th.randn(2, 7, 3), th.randn(2, 7, 2)
    for g in range(2):  # member g by hand: [x, side] W + b, then (h - mean) / sqrt(var + 1e-5), ReLU
        h = th.cat((x[g], side[g]), -1) @ th.cat((mlp.weights[0][g], mlp.side_weight[g])) + mlp.biases[0][g]
        for i in (1, 2):
            h = (h - h.mean(-1, keepdim=True)) / th.sqrt(h.var(-1, unbiased=False, keepdim=True) + 1e-5)
            h = th.relu(h) @ mlp.weights[i][g] + mlp.biases[i][g]
        th.testing.assert_close(mlp(x, side)[g], h)
    space = __import__("gymnasium").spaces.Box(-1, 1, (2,))
    policy = MATPolicy(space, space, lambda _: 1e-3, num_agents=2, net_arch=[4], critic_layer_norm=True)
    assert all(q.layer_norm for q in policy.critic.q_networks) and not policy.actor.mlp.layer_norm
    assert policy._get_constructor_parameters()["critic_layer_norm"] is True


def test_random_layout_scenario_is_reproducible_by_seed_and_held_out_seeds_are_refused():
    from sb3_mat.envs.registration import scenario_config
    from sb3_mat.uav.episodes import HELDOUT_LAYOUT_SEEDS, HELDOUT_SEED_FLOOR, layout_for_seed
    from sb3_mat.zoo.training import train

    config = scenario_config("UavMec-M3-random-v0")
    assert config.ue_layout == "random" and scenario_config("UavMec-M3-v0").ue_layout == "fixed"
    a, b = layout_for_seed(config, 7), layout_for_seed(config, 7)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, layout_for_seed(config, 8))
    held_out = [layout_for_seed(config, s) for s in HELDOUT_LAYOUT_SEEDS]
    assert len(HELDOUT_LAYOUT_SEEDS) >= 20 and min(HELDOUT_LAYOUT_SEEDS) >= HELDOUT_SEED_FLOOR
    for s in (0, 1, 2):  # the first layouts a training run of seed s meets (copy k resets with s + k)
        assert not any(np.allclose(layout_for_seed(config, s), h) for h in held_out)
    with pytest.raises(ValueError, match=r"--seed 900000 is invalid.*held-out layouts"):
        train("UavMec-M3-random-v0", "mat", 1, HELDOUT_SEED_FLOOR)
    with pytest.raises(ValueError, match=r"M=99 UAVs: allowed M in 1\.\.8"):
        scenario_config("UavMec-M99-v0")


def test_run_layouts_plans_each_layout():
    from sb3_mat.envs.registration import scenario_config
    from sb3_mat.uav.episodes import layout_for_seed, run_layouts

    config = scenario_config("UavMec-M2-random-v0", num_ues=10)
    seeds = (1_000_000, 1_000_001)
    made = []

    def greedy_for(layout):
        made.append(layout)
        return make_baseline("GREEDY", config, layout, seed=0)

    results = run_layouts(greedy_for, config, seeds, name="GREEDY")
    assert len(results) == 2 and all(r.fairness_ue.shape == (1, 20) for r in results)
    for result, layout, s in zip(results, made, seeds, strict=True):
        np.testing.assert_array_equal(result.ue_positions, layout)  # flown on the layout it was planned for
        np.testing.assert_array_equal(layout, layout_for_seed(config, s))
        alone = run_episodes(make_baseline("GREEDY", config, layout, seed=0), config, 1, seed=s)
        np.testing.assert_array_equal(result.fairness_ue, alone.fairness_ue)
    with pytest.raises(ValueError, match="needs a random-layout scenario"):
        run_layouts(greedy_for, MecConfig(num_uavs=2), seeds)
