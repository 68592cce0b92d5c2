"""Pointer actors over the coverage observation's probe points (``policy_kwargs`` ``pointer``)."""

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.envs.uav_mec_v0 import COVERAGE_DIRECTIONS, COVERAGE_RINGS, coverage_pointer
from sb3_mat.policies.networks import MultiAgentActor
from sb3_mat.presets import get_preset

VIEW = {"obs_coverage": True, "obs_time": True, "obs_served": False, "action_encoding": "cartesian"}


@pytest.mark.parametrize("served", [True, False])
def test_coverage_pointer_indexes_the_probe_sums_and_the_context(served):
    config = MecConfig(num_uavs=3, **{**VIEW, "obs_served": served})
    pointer = coverage_pointer(config)
    env = uav_mec_v0.parallel_env(config=config)
    env.reset(seed=0)
    env.step({a: np.array([0.5, 0.5], np.float32) for a in env.agents})
    o = env._visible()[1]  # uav_1's observation after a slot
    probes = 1 + len(COVERAGE_RINGS) * COVERAGE_DIRECTIONS
    coverage = env._coverage()[1]  # counts (P), weights (P), then the other UAVs' offsets
    features = np.asarray(pointer["features"])
    np.testing.assert_array_equal(o[features[:, 0]], coverage[:probes].astype(np.float32))
    np.testing.assert_array_equal(o[features[:, 1]], coverage[probes : 2 * probes].astype(np.float32))
    context = o[pointer["context"]]
    np.testing.assert_allclose(context[:2], env.positions[1] / 100, rtol=1e-6)
    np.testing.assert_allclose(context[2:6], coverage[2 * probes :], rtol=1e-6)
    assert context[6] == pytest.approx(1 / 20)  # t / T after one slot
    # the offsets, by hand: the own position, then 8 headings from east on rings 0.5, 1, 2, 3 (units of d^max)
    offsets = np.asarray(pointer["offsets"])
    np.testing.assert_allclose(offsets[0], [0, 0])
    np.testing.assert_allclose(offsets[1], [0.5, 0], atol=1e-12)
    np.testing.assert_allclose(offsets[2], [0.5 / np.sqrt(2), 0.5 / np.sqrt(2)], atol=1e-12)
    np.testing.assert_allclose(offsets[-1], [3 / np.sqrt(2), -3 / np.sqrt(2)], atol=1e-12)
    with pytest.raises(ValueError, match="obs_coverage=False is invalid"):
        coverage_pointer(MecConfig(num_uavs=3))


def _actor(k=5, f=2, c=3, obs_dim=20, shared=True):
    rng = np.random.default_rng(0)
    pointer = {
        "offsets": rng.uniform(-3, 3, (k, 2)).tolist(),
        "features": rng.integers(0, obs_dim, (k, f)).tolist(),
        "context": rng.integers(0, obs_dim, c).tolist(),
    }
    th.manual_seed(0)
    return MultiAgentActor(2, obs_dim, 2, [16], th.nn.ReLU, shared, pointer=pointer, action_encoding="cartesian"), pointer


def test_pointer_moves_are_the_softmax_mean_of_the_offsets_shortened_to_one():
    actor, pointer = _actor()
    obs = th.randn(2, 7, 20)
    scores = actor.candidate_scores(obs)
    target = th.softmax(scores, -1) @ th.tensor(pointer["offsets"], dtype=th.float32)
    norm = target.norm(dim=-1, keepdim=True)
    expected = th.where(norm > 1, target / norm, target)
    th.testing.assert_close(actor.moves(obs), expected)
    th.testing.assert_close(actor(obs), expected)  # cartesian: the action is the move
    assert (actor(obs).norm(dim=-1) <= 1 + 1e-6).all()
    # the same scorer for every candidate: listing the candidates in another order moves the same
    order = np.random.default_rng(1).permutation(5)
    reordered = {key: ([v[i] for i in order] if key != "context" else v) for key, v in pointer.items()}
    shuffled = MultiAgentActor(2, 20, 2, [16], th.nn.ReLU, True, action_encoding="cartesian", pointer=reordered)
    shuffled.load_state_dict(actor.state_dict())
    th.testing.assert_close(shuffled(obs), actor(obs))
    th.testing.assert_close(shuffled.candidate_scores(obs), scores[..., order])


def test_pointer_gradients_reach_the_scorer_and_the_features():
    actor, pointer = _actor(shared=False)
    obs = th.randn(2, 4, 20, requires_grad=True)
    actor(obs)[..., 0].sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in actor.parameters())
    used = sorted({i for row in pointer["features"] for i in row} | set(pointer["context"]))
    unused = sorted(set(range(20)) - set(used))
    assert obs.grad[..., used].abs().sum() > 0 and obs.grad[..., unused].abs().sum() == 0


@pytest.mark.parametrize(
    "pointer, message",
    [
        ({"offsets": [[0, 0]], "features": [[0]]}, "a mapping with offsets, features and context"),
        ({"offsets": [[0, 0, 0]], "features": [[0]], "context": [1]}, "offsets of shape"),
        ({"offsets": [[0, 0]], "features": [[0], [1]], "context": [1]}, "one row per offset"),
        ({"offsets": [[0, 0]], "features": [[0]], "context": [99]}, "allowed integer indices in 0..9"),
    ],
)
def test_bad_pointer_is_a_one_line_error(pointer, message):
    from gymnasium import spaces

    from sb3_mat.policies import MATPolicy

    box = spaces.Box(-1, 1, (10,))
    with pytest.raises(ValueError, match=message):
        MATPolicy(box, spaces.Box(-1, 1, (2,)), lambda _: 1e-3, num_agents=2, pointer=pointer)


def test_rl_pointer_preset_trains_saves_and_loads(tmp_path):
    spec = get_preset("rl-pointer")
    config = MecConfig(num_uavs=2, **spec.env_kwargs)
    kwargs = spec.mat_kwargs(config)
    assert kwargs["policy_kwargs"]["pointer"] == coverage_pointer(config) and "waypoint_reach" not in kwargs["policy_kwargs"]
    env = make_vec_env(1, seed=0, config=config)
    model = spec.algorithm("MlpPolicy", env, seed=0, **{**kwargs, "learning_starts": 20, "batch_size": 8, "buffer_size": 500})
    model.learn(60)
    obs = env.reset()
    before = model.predict(obs, deterministic=True)[0]
    model.save(tmp_path / "m.zip")
    loaded = MAT.load(tmp_path / "m.zip", env=env)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], before, rtol=1e-6)
    assert loaded.policy.actor.pointer
