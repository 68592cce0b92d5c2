"""The K nearest UEs as tokens (``obs_nearest_ues``) and a permutation-invariant encoder of them (``set_encoder``)."""

import json

import numpy as np
import pytest
import torch as th

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0, views
from sb3_mat.envs.views import nearest_ue_encoder
from sb3_mat.policies.networks import SetEncoder

VIEW = {
    "obs_coverage": True, "obs_time": True, "obs_served": False, "obs_others": "probes", "action_encoding": "cartesian",
}  # fmt: skip


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_tokens_by_hand(backend):
    # two UAVs at their starts; five UEs placed by hand, R^max = 20 m
    starts = [(50.0, 50.0), (80.0, 50.0)]
    ues = np.array([[55.0, 50.0], [50.0, 80.0], [70.0, 50.0], [10.0, 10.0], [50.0, 44.0]])
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=2, num_ues=5, uav_starts=starts, obs_nearest_ues=3, **VIEW)
    obs, _ = env.reset(seed=0, options={"ue_positions": ues})
    # UAV 0 at (50, 50): distances 5, 30, 20, 56.6, 6 -> nearest UEs 0, 4, 2. UAV 1 at (80, 50): UE 2 (10 m) is
    # within 20 m of both; UE 0 (25 m from UAV 1) and UE 4 (30.6 m) only of UAV 0.
    # At reset nothing is served: S_n = 0, and every Jain weight is 1.
    tokens0 = obs["uav_0"][-15:].reshape(3, 5)
    np.testing.assert_allclose(tokens0[:, :2], [[0.05, 0.0], [0.0, -0.06], [0.2, 0.0]], atol=1e-6)
    np.testing.assert_array_equal(tokens0[:, 2:], [[0, 1, 0], [0, 1, 0], [0, 1, 1]])
    # UAV 1: UE 2 (10 m), UE 0 (25 m), UE 4 (sqrt(30^2 + 6^2) = 30.6 m); UAV 0 covers all three
    tokens1 = obs["uav_1"][-15:].reshape(3, 5)
    np.testing.assert_allclose(tokens1[:, :2], [[-0.1, 0.0], [-0.25, 0.0], [-0.3, -0.06]], atol=1e-6)
    np.testing.assert_array_equal(tokens1[:, 4], [1, 1, 1])
    # hover one slot: the tokens carry the new S_n / T and Jain weights of the UEs they list
    obs, *_ = env.step({a: np.zeros(2, np.float32) for a in env.agents})
    served = env.served.copy()
    weights = 1.0 - served * served.sum() / (served**2).sum()
    tokens0 = obs["uav_0"][-15:].reshape(3, 5)
    np.testing.assert_allclose(tokens0[:, 2], served[[0, 4, 2]] / 20, atol=1e-6)
    np.testing.assert_allclose(tokens0[:, 3], weights[[0, 4, 2]], atol=1e-6)
    assert env.observation_space("uav_0").contains(obs["uav_0"])


def test_the_view_does_not_depend_on_n_nor_on_the_order_of_the_ues():
    sizes = {n: uav_mec_v0.parallel_env(num_ues=n, obs_nearest_ues=16, **VIEW).observation_space("uav_0").shape
             for n in (25, 50, 100)}  # fmt: skip
    assert len(set(sizes.values())) == 1, sizes
    layout = np.random.default_rng(4).uniform(0, 100, (50, 2))
    shuffled = np.random.default_rng(5).permutation(50)
    seen = []
    for ues in (layout, layout[shuffled]):
        env = uav_mec_v0.parallel_env(num_uavs=3, obs_nearest_ues=16, **VIEW)
        obs, _ = env.reset(seed=2, options={"ue_positions": ues})
        seen.append(np.stack([obs[a] for a in env.agents]))
    np.testing.assert_allclose(seen[0], seen[1], atol=1e-6)
    assert not np.allclose(seen[0][:, -80:], 0)


def test_set_encoder_is_permutation_invariant_and_fits_any_number_of_tokens():
    th.manual_seed(0)
    tokens, context = [[0, 1], [2, 3], [4, 5]], [6]
    encoder = SetEncoder(tokens, context, [8, 4], scale=[2.0, 1.0])
    obs = th.randn(2, 5, 7)
    with th.no_grad():
        out = encoder(obs)
    assert out.shape == (2, 5, 1 + 2 * 4)
    permuted = obs.clone()
    permuted[..., :6] = obs[..., [4, 5, 0, 1, 2, 3]]  # the tokens listed in another order
    with th.no_grad():
        th.testing.assert_close(encoder(permuted), out)
    np.testing.assert_array_equal(out[..., 0].numpy(), obs[..., 6].numpy())  # the context passes through
    # by hand: token k's embedding is relu(relu(x W0 + b0) W1 + b1) of x = scale * token; then their mean and max,
    # each normalized over its 4 features
    (w0, w1), (b0, b1) = [w[0].detach() for w in encoder.phi.weights], [b[0, 0].detach() for b in encoder.phi.biases]
    stacked = th.stack([relu(relu((obs[..., [2 * k, 2 * k + 1]] * th.tensor([2.0, 1.0])) @ w0 + b0) @ w1 + b1)
                        for k in range(3)])  # fmt: skip

    def norm(x: th.Tensor) -> th.Tensor:
        return (x - x.mean(-1, keepdim=True)) / th.sqrt(x.var(-1, unbiased=False, keepdim=True) + 1e-5)

    th.testing.assert_close(out[..., 1:5], norm(stacked.mean(0)))
    th.testing.assert_close(out[..., 5:], norm(stacked.amax(0)))
    # the same weights encode two tokens
    two = SetEncoder(tokens[:2], context, [8, 4], scale=[2.0, 1.0])
    two.load_state_dict(encoder.state_dict())
    with th.no_grad():
        th.testing.assert_close(two(obs)[..., 1:5], norm(stacked[:2].mean(0)))


def relu(x: th.Tensor) -> th.Tensor:
    return th.clamp_min(x, 0.0)


def test_an_actor_with_the_encoder_learns_through_it_and_round_trips(tmp_path):
    config = MecConfig(num_uavs=3, ue_layout="random", obs_nearest_ues=8, **VIEW)
    env = make_vec_env(1, seed=0, config=config)
    kwargs = {"net_arch": [32], "share_actor": True, "actor_agent_id": False, "set_encoder": nearest_ue_encoder(config)}
    model = MAT("MlpPolicy", env, seed=0, learning_starts=20, batch_size=16, buffer_size=500, policy_kwargs=kwargs)
    encoder = model.policy.actor.encoder
    assert encoder is not None and encoder.token_index.shape == (8, 5)
    before = [p.detach().clone() for p in encoder.parameters()]
    model.learn(120)
    assert all(not th.equal(b, p) for b, p in zip(before, encoder.parameters(), strict=True))  # the actor step reaches it
    obs = env.reset()
    path = tmp_path / "m.zip"
    model.save(path)
    loaded = MAT.load(path, env=env)
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    assert json.loads(json.dumps(loaded.policy.set_encoder)) == model.policy.set_encoder
    # the UEs in another order: the same actions (the tokens are sorted by distance, the encoder pools them)
    raw = uav_mec_v0.parallel_env(config=config.replace(ue_layout="fixed"))
    layout = np.random.default_rng(1).uniform(0, 100, (50, 2))
    acts = []
    for ues in (layout, layout[::-1]):
        o, _ = raw.reset(seed=0, options={"ue_positions": ues})
        acts.append(model.predict(np.stack([o[a] for a in raw.agents]), deterministic=True)[0])
    np.testing.assert_allclose(acts[0], acts[1], atol=1e-6)


def test_errors_name_the_field():
    with pytest.raises(ValueError, match=r"MecConfig.obs_nearest_ues=51 is invalid: allowed an integer in \[0, 50\]"):
        MecConfig(obs_nearest_ues=51)
    with pytest.raises(ValueError, match="obs_nearest_ues=0 is invalid"):
        nearest_ue_encoder(MecConfig())
    env = make_vec_env(1, seed=0, num_uavs=2, obs_nearest_ues=2, **VIEW)
    dim = env.observation_space.shape[0]
    message = rf"set_encoder tokens of shape \(2,\) are invalid: allowed \(K, F\), K >= 1, integer indices in 0..{dim - 1}"
    with pytest.raises(ValueError, match=message):
        MAT("MlpPolicy", env, policy_kwargs={"set_encoder": {"tokens": [0, 1], "context": []}})
    with pytest.raises(ValueError, match="set_encoder hidden=\\[\\] is invalid"):
        MAT("MlpPolicy", env, policy_kwargs={"set_encoder": {"tokens": [[0, 1]], "context": [], "hidden": []}})
    with pytest.raises(ValueError, match=r"set_encoder scale of shape \(3,\) is invalid: allowed 2 finite numbers"):
        MAT("MlpPolicy", env, policy_kwargs={"set_encoder": {"tokens": [[0, 1]], "context": [], "scale": [1, 1, 1]}})
    with pytest.raises(ValueError, match=r"set_encoder=.* is invalid: allowed None or a mapping with tokens and context"):
        MAT("MlpPolicy", env, policy_kwargs={"set_encoder": {"tokens": [[0, 1]]}})


def test_an_rl_any_reach_run_flies_held_out_layouts_of_another_n_and_m(tmp_path):
    from sb3_mat.uav.heldout import evaluate_heldout
    from sb3_mat.zoo.training import train

    run = train("UavMec-M3-random-v0", "mat-any", episodes=6, folder=tmp_path, eval_every=0, threads=1,
                checkpoint_every=0, hyperparams={"learning_starts": 20})  # fmt: skip
    summary = evaluate_heldout([run], tmp_path / "held", layouts=1, baselines=("GREEDY",), num_ues=25, num_uavs=4,
                               figures=0, load_best=False)  # fmt: skip
    assert summary["env"] == "UavMec-M4-random-v0-N25"
    flown = summary["results"][f"MAT {tmp_path.name}/{run.name}, trained with M = 3"]
    # the same flight by the tests' own loop: the run's shared actor on 4 UAVs over layout 0's 25 UEs
    from sb3_mat import MAT
    from sb3_mat.envs import make_vec_env
    from sb3_mat.uav.episodes import HELDOUT_LAYOUT_SEEDS
    from sb3_mat.zoo.runs import load_env_config
    from tests.own_flight import own_fairness

    config = load_env_config(run, "UavMec-M3-random-v0").as_evaluated().replace(num_uavs=4, uav_starts=None, num_ues=25)
    model = MAT.load(run / "UavMec-M3-random-v0.zip").with_agents(make_vec_env(1, seed=0, config=config))
    assert flown["fairness_ue"][0] == pytest.approx(own_fairness(model, config, HELDOUT_LAYOUT_SEEDS[0]), abs=1e-12)


def test_critic_reach_by_hand():
    from torch import nn

    from sb3_mat.policies.networks import MultiAgentCritic
    from sb3_mat.uav.policy import MoveReach

    # one agent whose observation lists two points: offsets (0.1, 0) and (0, -0.3), each with one feature (2 and 5);
    # radius 0.2, the longest move 0.2, softness 0.01 (offsets' units), cartesian moves
    reach = {"offsets": [[0, 1], [2, 3]], "features": [[4], [5]], "radius": 0.2, "reach": 0.2, "softness": 0.01,
             "action_encoding": "cartesian"}  # fmt: skip
    features = MoveReach(1, **reach)
    critic = MultiAgentCritic(1, 6, 2, [8], nn.ReLU, shared=False, action_features=features)
    state = th.tensor([[[0.1, 0.0, 0.0, -0.3, 2.0, 5.0]]])
    move = th.tensor([[[0.5, -0.5]]], requires_grad=True)  # ends at (0.1, -0.1): 0.1 from the first, 0.224 from the second
    got = critic.action_features(state, move)
    sig = lambda x: 1 / (1 + np.exp(-x))  # noqa: E731
    w = np.array([sig((0.2 - 0.1) / 0.01), sig((0.2 - np.hypot(0.1, 0.2)) / 0.01)])
    np.testing.assert_allclose(got.detach().numpy()[0, 0], [w.sum(), w @ [2.0, 5.0]], rtol=1e-5)
    got[..., 1].sum().backward()  # the second point's edge is near: the sum moves with the action
    assert move.grad is not None and float(move.grad.abs().sum()) > 0
    assert critic.q_networks[0].side_weight.shape[1] == 2 + 2  # the joint action, then the count and the feature
    env = make_vec_env(1, seed=0, num_uavs=2, obs_nearest_ues=2, **VIEW)
    given = {k: v for k, v in reach.items() if k != "action_encoding"}
    with pytest.raises(ValueError, match="critic_reach softness=0 is invalid: allowed a finite number > 0"):
        MAT("UavPolicy", env, policy_kwargs={"critic_reach": {**given, "softness": 0}})
    with pytest.raises(ValueError, match=r"critic_reach offsets of shape \(2, 1\) are invalid"):
        MAT("UavPolicy", env, policy_kwargs={"critic_reach": {**given, "offsets": [[0], [1]]}})


def test_nearest_ue_reach_reads_the_tokens():
    config = MecConfig(num_uavs=2, obs_nearest_ues=3, **VIEW)
    reach, encoder = views.nearest_ue_reach(config), nearest_ue_encoder(config)
    assert [row[:2] for row in encoder["tokens"]] == reach["offsets"]
    assert [row[2:] for row in encoder["tokens"]] == reach["features"]
    assert reach["radius"] == pytest.approx(0.2) and reach["reach"] == pytest.approx(0.2)
    env = make_vec_env(1, seed=0, config=config)
    kwargs = {"critic_reach": reach, "net_arch": [16], "action_encoding": "cartesian"}
    model = MAT("UavPolicy", env, policy_kwargs=kwargs)
    obs = th.as_tensor(env.reset(), dtype=th.float32)
    state = obs.reshape(1, 1, -1).expand(2, -1, -1)
    hover = th.zeros(2, 1, 4)
    covered = model.critic.action_features(state, hover)  # (2, 1, 2 * 4): per agent, the count and 3 sums
    # hovering reaches the tokens by their own distance from the UAV, read off the observation
    for k in range(2):
        offsets, features = obs[k, reach["offsets"]].numpy(), obs[k, reach["features"]].numpy()
        edge = 1 / (1 + np.exp(-(0.2 - np.hypot(offsets[:, 0], offsets[:, 1])) / 0.02))
        np.testing.assert_allclose(covered[0, 0, 4 * k : 4 * k + 4].numpy(), [edge.sum(), *(edge @ features)], rtol=1e-5)
