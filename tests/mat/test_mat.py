"""MAT: the critic's input, the actor's gradient, the TD target, soft updates, learning, save/load."""

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import Logger, configure

from sb3_mat import MAT
from sb3_mat.common.buffers import MultiAgentReplayBuffer
from sb3_mat.common.noise import DecayingNormalNoise
from sb3_mat.common.prioritized import PrioritizedMultiAgentReplayBuffer
from sb3_mat.common.vec_env import vec_env_from_parallel
from sb3_mat.envs import make_vec_env
from tests.reach_env import ReachEnv

TINY = {"net_arch": [16]}


def uav_model(num_envs=1, num_uavs=3, seed=0, **kwargs):
    env = make_vec_env(num_envs, seed=seed, num_uavs=num_uavs, num_ues=8)
    kwargs.setdefault("policy_kwargs", TINY)
    model = MAT("MlpPolicy", env, seed=seed, learning_starts=0, batch_size=8, **kwargs)
    model.set_logger(Logger(None, []))
    return model


def constant_critics(critics, values):
    """Make each of ``critics``' networks a constant (zero weights, output bias ``values[c]``, or ``values`` for all)."""
    networks = list(critics.q_networks)
    values = values if isinstance(values, list) else [values] * len(networks)
    with th.no_grad():
        for q, value in zip(networks, values, strict=True):
            for w in q.weights:
                w.zero_()
            for bias in q.biases:
                bias.zero_()
            q.biases[-1].fill_(value)


def fill(model, steps):
    """Store ``steps`` VecEnv steps of random actions in the buffer, without training."""
    env = model.env
    obs = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32)
        next_obs, rewards, dones, infos = env.step(actions)
        stored = next_obs.copy()
        for i in np.flatnonzero(dones):
            stored[i] = infos[i]["terminal_observation"]
        model.replay_buffer.add(obs, stored, actions, rewards, dones, infos)
        obs = next_obs


def test_critic_input_is_joint_state_and_action():
    model = uav_model(num_envs=2, num_uavs=3, prioritized=False)
    env = model.env
    obs = env.reset()
    actions = np.random.default_rng(0).uniform(-1, 1, (6, 2)).astype(np.float32)
    next_obs, rewards, dones, infos = env.step(actions)
    model.replay_buffer.add(obs, next_obs, actions, rewards, dones, infos)
    data = model.replay_buffer._get_samples(np.array([[1], [1], [1]]))  # slot 1: copy 1 of row 0
    seen = []
    # Q_m's first layer takes [s, a] as its two inputs (state part, action part).
    hook = model.critic.q_networks[0].register_forward_pre_hook(lambda mod, args: seen.append(th.cat(args, dim=-1)))
    model.critic(data.observations, data.actions)
    hook.remove()
    x = seen[0]
    assert x.shape == (3, 1, 3 * obs.shape[1] + 3 * 2)
    expected = np.concatenate([obs[3:6].reshape(-1), actions[3:6].reshape(-1)])  # copy 1 = sub-envs 3, 4, 5
    for m in range(3):  # every agent's critic sees the same joint state and joint action
        np.testing.assert_allclose(x[m, 0].numpy(), expected, rtol=1e-6)
    assert data.rewards[:, 0, 0].tolist() == pytest.approx(rewards[3:6].tolist())


def recorded_joint_actions(model):
    """Wrap the critic's q1_forward so that each joint action the actor loss builds is kept (with its gradient)."""
    seen, q1 = [], model.critic.q1_forward

    def record(obs, joint):
        joint.retain_grad()
        seen.append(joint)
        return q1(obs, joint)

    model.critic.q1_forward = record
    return seen


@pytest.mark.parametrize("share_actor", [False, True])
def test_actor_step_moves_only_own_action(share_actor):
    model = uav_model(num_uavs=3, policy_kwargs={"net_arch": [16], "share_actor": share_actor})
    fill(model, 5)
    data = model.replay_buffer.sample(4)
    seen = recorded_joint_actions(model)
    model.actor_q(data)
    joint = seen[0].view(3, 4, 3, 2)
    batch_actions = data.actions.view(3, 4, 3, 2)
    obs = data.observations.view(3, 4, 3, -1)
    for m in range(3):
        own = model.actor(obs[:, :, m])[m]  # actor m on o_m of agent m's batch
        th.testing.assert_close(joint[m, :, m], own)
        for j in range(3):
            if j != m:  # the others' actions come from the batch, detached from every actor
                assert th.equal(joint[m, :, j], batch_actions[m, :, j])
    # The gradient of Q_m reaches the actor only through agent m's slot.
    for m in range(3):
        model.actor.zero_grad()
        seen.clear()
        q, _ = model.actor_q(data)
        q[m].sum().backward()
        slot_grad = seen[0].grad.view(3, 4, 3, 2)
        assert slot_grad[[j for j in range(3) if j != m]].abs().sum() == 0
        if not share_actor:
            weight_grad = model.actor.mlp.weights[0].grad
            assert weight_grad[m].abs().sum() > 0
            assert all(weight_grad[j].abs().sum() == 0 for j in range(3) if j != m)
        else:
            assert model.actor.mlp.weights[0].grad.abs().sum() > 0


@pytest.mark.parametrize("n_critics", [1, 2])
def test_td_target_by_hand(n_critics):
    model = uav_model(num_uavs=2, policy_kwargs={"net_arch": [16], "n_critics": n_critics}, gamma=0.95)
    fill(model, 21)  # an episode boundary is inside
    # Make each target critic a constant: zero weights, output bias c.
    constants = [3.0, 2.0]
    constant_critics(model.critic_target, constants[:n_critics])
    data = model.replay_buffer._get_samples(np.tile(np.arange(21), (2, 1)))
    y = model._td_target(data)
    c = min(constants[:n_critics])
    r = data.rewards.numpy()
    d = data.dones.numpy()
    assert d.sum() == 2 and d[:, 19].all()  # the last slot of the episode is terminal (horizon="terminal")
    np.testing.assert_allclose(y.numpy(), r + 0.95 * (1 - d) * c, rtol=1e-6)
    np.testing.assert_allclose(y.numpy()[:, 19], r[:, 19], rtol=1e-6)  # nothing bootstrapped past slot T


@pytest.mark.parametrize("n_critics", [1, 2])
def test_critic_loss_weights_each_error_by_its_importance_weight(n_critics):
    """Eq. 30: the critics' gradient is that of sum_c sum_m (1/B) sum_b w_{m,b} (y_{m,b} - Q_{c,m}(s_b, a_b))^2, with
    y from constant target critics (r + gamma (1 - d) c, by hand) and non-uniform weights that differ per agent."""
    model = uav_model(num_uavs=2, policy_kwargs={"net_arch": [16], "n_critics": n_critics}, gamma=0.9)
    fill(model, 12)
    constant_critics(model.critic_target, 2.0)
    slots = np.array([[0, 3, 5, 7, 11, 2], [1, 1, 4, 6, 9, 10]])
    weights = th.tensor([[1.0, 0.2, 0.5, 0.05, 0.9, 0.3], [0.1, 1.0, 0.7, 0.4, 0.25, 0.6]])[..., None]
    data = model.replay_buffer._get_samples(slots)._replace(weights=weights)
    model.critic.optimizer.step = lambda *args, **kwargs: None  # keep the weights: compare the gradients
    model._critic_step(data, {"critic_loss": [], "q_mean": []})
    applied = [p.grad.clone() for p in model.critic.parameters()]
    model.critic.optimizer.zero_grad()
    r, d = data.rewards[..., 0], data.dones[..., 0]
    y = r + 0.9 * (1 - d) * 2.0
    loss = th.zeros(())
    for q in model.critic(data.observations, data.actions):
        for m in range(2):
            loss = loss + sum(weights[m, b, 0] * (y[m, b] - q[m, b, 0]) ** 2 for b in range(6)) / 6
    loss.backward()
    for got, expected in zip(applied, (p.grad for p in model.critic.parameters()), strict=True):
        th.testing.assert_close(got, expected, rtol=1e-5, atol=1e-7)


def test_soft_update_arithmetic():
    model = uav_model(num_uavs=2, tau=0.25, prioritized=False)
    fill(model, 5)
    before_target = [p.detach().clone() for p in model.critic_target.parameters()]
    actor_before_target = [p.detach().clone() for p in model.actor_target.parameters()]
    model.train(gradient_steps=1, batch_size=8)
    for old, online, target in zip(before_target, model.critic.parameters(), model.critic_target.parameters(), strict=False):
        np.testing.assert_allclose(
            target.detach().numpy(), 0.25 * online.detach().numpy() + 0.75 * old.numpy(), rtol=1e-5, atol=1e-7
        )
    for old, online, target in zip(
        actor_before_target, model.actor.parameters(), model.actor_target.parameters(), strict=False
    ):
        np.testing.assert_allclose(
            target.detach().numpy(), 0.25 * online.detach().numpy() + 0.75 * old.numpy(), rtol=1e-5, atol=1e-7
        )


def test_policy_delay_skips_actor():
    model = uav_model(
        num_uavs=2,
        policy_delay=2,
        policy_kwargs={"net_arch": [16], "n_critics": 2},
        target_policy_noise=0.2,
        target_noise_clip=0.5,
    )
    fill(model, 5)
    actor_before = [p.detach().clone() for p in model.actor.parameters()]
    model._n_updates = 0
    model.train(gradient_steps=1, batch_size=8)  # update 1: critics only
    assert all(th.equal(a, b) for a, b in zip(actor_before, model.actor.parameters(), strict=False))
    model.train(gradient_steps=1, batch_size=8)  # update 2: the actor too
    assert not all(th.equal(a, b) for a, b in zip(actor_before, model.actor.parameters(), strict=False))


def test_priorities_updated_after_training():
    model = uav_model(num_uavs=2)
    fill(model, 10)
    buffer = model.replay_buffer
    assert isinstance(buffer, PrioritizedMultiAgentReplayBuffer)
    assert np.allclose(buffer.trees.leaves(np.tile(np.arange(10), (2, 1))), 1.0)  # max priority on insertion
    model.train(gradient_steps=1, batch_size=8)
    assert not np.allclose(buffer.trees.leaves(np.tile(np.arange(10), (2, 1))), 1.0)


def test_noise_schedules():
    step = DecayingNormalNoise(2, sigma=1.0, decay=0.9, unit="step")
    episode = DecayingNormalNoise(2, sigma=1.0, decay=0.9, unit="episode", min_sigma=0.5)
    step.update(steps=20, episodes=1)
    episode.update(steps=20, episodes=2)
    assert step.sigma == pytest.approx(0.9**20)
    assert episode.sigma == pytest.approx(0.81)
    episode.update(steps=200, episodes=20)
    assert episode.sigma == 0.5  # the floor
    np.random.seed(0)
    samples = np.array([step() for _ in range(4000)])
    assert samples.shape == (4000, 2) and samples.std() == pytest.approx(0.9**20, rel=0.05)
    with pytest.raises(ValueError, match="unit='slot'"):
        DecayingNormalNoise(2, unit="slot")


def test_noise_decays_in_training():
    model = uav_model(num_envs=2, num_uavs=2, noise_sigma=1.0, noise_decay=0.99, noise_decay_unit="step")
    model.learn(2 * 2 * 30)  # 30 VecEnv steps
    assert model.exploration_sigma == pytest.approx(0.99**30)
    model = uav_model(num_envs=2, num_uavs=2, noise_sigma=1.0, noise_decay=0.9, noise_decay_unit="episode")
    model.learn(2 * 2 * 40)  # 2 episodes of each copy
    assert model.exploration_sigma == pytest.approx(0.81)


def test_replay_settings_of_the_other_buffer_are_named():
    env = make_vec_env(1, num_uavs=2, num_ues=5)
    with pytest.raises(ValueError, match=r"\['alpha', 'beta'\] are invalid for MultiAgentReplayBuffer .*prioritized=True"):
        MAT("MlpPolicy", env, prioritized=False, replay_buffer_kwargs={"alpha": 0.6, "beta": 0.4})
    with pytest.raises(ValueError, match=r"\['alpah'\] are invalid for PrioritizedMultiAgentReplayBuffer: allowed \['alpha'"):
        MAT("MlpPolicy", env, replay_buffer_kwargs={"alpah": 0.6})
    model = MAT("MlpPolicy", env, prioritized=False, replay_buffer_kwargs={"reward_scale": 0.01})
    assert type(model.replay_buffer) is MultiAgentReplayBuffer


def test_episode_noise_schedule_counts_episodes_of_any_env():
    """An env without the UAV env's info keys (here the reach env, 10 steps) still decays sigma per episode."""
    from sb3_mat.common.vec_env import vec_env_from_parallel

    env = vec_env_from_parallel(ReachEnv(), 2, seed=0)
    model = MAT(
        "MlpPolicy", env, noise_sigma=1.0, noise_decay=0.9, noise_decay_unit="episode", learning_starts=10,
        batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0,
    )  # fmt: skip
    model.learn(2 * 2 * 30)  # 30 VecEnv steps: 3 episodes of each copy
    assert model.exploration_sigma == pytest.approx(0.9**3)


def evaluate(model, env, episodes=8):
    returns = []
    env.seed(123)
    obs = env.reset()
    total = np.zeros(env.num_envs)
    while len(returns) < episodes:
        actions, _ = model.predict(obs, deterministic=True)
        obs, rewards, dones, _ = env.step(actions)
        total += rewards
        for i in np.flatnonzero(dones[:: env.num_agents]):
            returns.append(total[i * env.num_agents])
            total[i * env.num_agents : (i + 1) * env.num_agents] = 0
    return float(np.mean(returns))


class Standstill:
    """Action 0: nobody moves."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 2), np.float32), state


class StraightToTarget:
    """The reach task's optimal policy, derived independently of any learner: a move is at most 0.25 along each axis,
    so the positions reachable in k steps form a square of half-side 0.25 k, and moving each axis straight to the
    target (clipped) is the nearest point of it at every step; it minimizes each step's distance, hence the return."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        return np.clip((obs[:, 2:4] - obs[:, 0:2]) / 0.25, -1, 1), state


@pytest.mark.parametrize("prioritized", [True, False])
def test_learns_cooperative_reach(prioritized):
    """A learning check that fits the suite (about 5 s): 4000 steps with [32, 32] networks close at least 70% of the
    gap between standing still and the optimal policy, on the same seeded episodes (about 0.75-0.9 over seeds 0-3)."""
    env = vec_env_from_parallel(ReachEnv(), num_envs=2, seed=0)
    model = MAT(
        "MlpPolicy", env, seed=0, learning_starts=200, batch_size=64, learning_rate=1e-3, actor_learning_rate=1e-3,
        gamma=0.9, tau=0.02, noise_sigma=0.3, noise_decay=1.0, prioritized=prioritized, policy_kwargs={"net_arch": [32, 32]},
    )  # fmt: skip
    eval_env = vec_env_from_parallel(ReachEnv(), num_envs=2)
    still, best = evaluate(Standstill(), eval_env), evaluate(StraightToTarget(), eval_env)
    assert best > still + 5  # the optimum is well clear of standing still (about -1.3 against -8.5)
    model.learn(4000)
    learnt = evaluate(model, eval_env)
    assert (learnt - still) / (best - still) >= 0.7, (still, learnt, best)


def test_uav_run_logs_metrics(tmp_path):
    model = uav_model(num_envs=2, num_uavs=3)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    from sb3_mat.uav.callbacks import PaperMetricsCallback

    model.learn(2 * 3 * 45, log_interval=1, callback=PaperMetricsCallback())
    import csv

    with open(tmp_path / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    keys = rows[-1].keys()
    expected = ["rollout/fairness_ue", "rollout/fairness_load", "rollout/ue_energy", "rollout/ep_rew_mean"]
    expected += ["train/noise_sigma", "train/q_mean", "train/critic_loss_0", "train/critic_loss_2", "train/actor_loss_1"]
    for key in expected:
        assert key in keys, key
    last = [r for r in rows if r["rollout/fairness_ue"]][-1]
    assert 0 <= float(last["rollout/fairness_ue"]) <= 1 and float(last["rollout/ue_energy"]) > 0


@pytest.mark.parametrize(
    "variant",
    [
        {},
        {"policy_kwargs": {"net_arch": [16], "share_actor": True, "share_critic": True}},
        {
            "policy_kwargs": {"net_arch": [16], "n_critics": 2},
            "policy_delay": 2,
            "target_policy_noise": 0.2,
            "target_noise_clip": 0.5,
        },
        {"prioritized": False},
    ],
    ids=["per-agent", "shared", "matd3", "uniform"],
)
@pytest.mark.parametrize("with_buffer", [False, True])
def test_save_load_round_trip(tmp_path, variant, with_buffer):
    model = uav_model(num_envs=2, num_uavs=2, **variant)
    model.learn(2 * 2 * 25)
    obs = model.env.reset()
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model")
    if with_buffer:
        model.save_replay_buffer(tmp_path / "buffer")
    loaded = MAT.load(tmp_path / "model", env=model.env)
    got, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(got, expected)
    assert loaded.num_agents == 2 and loaded.policy.share_actor == model.policy.share_actor
    assert loaded.policy.n_critics == model.policy.n_critics
    for a, b in zip(model.critic_target.parameters(), loaded.critic_target.parameters(), strict=False):
        assert th.equal(a, b)
    if with_buffer:
        loaded.load_replay_buffer(tmp_path / "buffer")
        assert loaded.replay_buffer.size() == model.replay_buffer.size()
        np.testing.assert_array_equal(loaded.replay_buffer.observations, model.replay_buffer.observations)
        if isinstance(model.replay_buffer, PrioritizedMultiAgentReplayBuffer):
            np.testing.assert_array_equal(loaded.replay_buffer.trees.tree, model.replay_buffer.trees.tree)
            np.testing.assert_array_equal(loaded.replay_buffer.max_priority, model.replay_buffer.max_priority)
        loaded.learn(2 * 2 * 5, reset_num_timesteps=False)  # training goes on


def test_seeded_runs_are_reproducible():
    def weights():
        model = uav_model(num_envs=2, num_uavs=2, seed=3)
        model.learn(2 * 2 * 30)
        return th.cat([p.detach().flatten() for p in model.actor.parameters()])

    assert th.equal(weights(), weights())


def test_predict_checks_rows():
    model = uav_model(num_uavs=3)
    obs = model.env.reset()
    with pytest.raises(ValueError, match="multiple of num_agents=3"):
        model.predict(obs[:2])


def test_bad_settings():
    env = make_vec_env(1, num_uavs=2, num_ues=5)
    with pytest.raises(ValueError, match="noise unit"):
        MAT("MlpPolicy", env, noise_decay_unit="forever")
    with pytest.raises(ValueError, match="replay_buffer_class"):
        from stable_baselines3.common.buffers import ReplayBuffer

        MAT("MlpPolicy", env, replay_buffer_class=ReplayBuffer)
    with pytest.raises(ValueError, match="multiple of num_agents=3"):
        MAT("MlpPolicy", env, num_agents=3)
    assert type(MAT("MlpPolicy", env, prioritized=False).replay_buffer) is MultiAgentReplayBuffer  # uniform, not PER
    assert type(MAT("MlpPolicy", env).replay_buffer) is PrioritizedMultiAgentReplayBuffer


def test_action_reg_keeps_actor_out_of_tanh_tails():
    def pre_squash_size(action_reg):
        model = uav_model(num_uavs=2, action_reg=action_reg, prioritized=False, actor_learning_rate=1e-2)
        fill(model, 10)
        model.train(gradient_steps=40, batch_size=8)
        data = model.replay_buffer.sample(32)
        return model.actor_q(data)[1].abs().mean().item()

    assert pre_squash_size(10.0) < 0.5 * pre_squash_size(0.0)


def test_save_is_atomic(tmp_path, monkeypatch):
    """A save that fails half-way leaves the earlier file as it was, and no temporary file behind."""
    from stable_baselines3.common import base_class

    env = make_vec_env(1, num_uavs=2, num_ues=5)
    model = MAT("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, seed=0)
    model.save(tmp_path / "model")  # SB3's naming: a path without a suffix gets .zip
    good = (tmp_path / "model.zip").read_bytes()

    def broken(save_path, data=None, params=None, pytorch_variables=None):
        save_path.write(b"PK half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(base_class, "save_to_zip_file", broken)
    with pytest.raises(KeyboardInterrupt):
        model.save(tmp_path / "model.zip")
    assert (tmp_path / "model.zip").read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]
    monkeypatch.undo()
    model.save(tmp_path / "run.v1")  # another suffix is kept, as SB3 keeps it
    assert MAT.load(tmp_path / "run.v1", env=env).num_agents == 2


def test_generic_defaults_are_common_maddpg_practice():
    """MAT's own defaults suit any env; the paper's settings live in the paper preset."""
    from sb3_mat.common.vec_env import vec_env_from_parallel
    from sb3_mat.envs import MecConfig
    from sb3_mat.uav.presets import get_preset

    model = MAT("MlpPolicy", vec_env_from_parallel(ReachEnv(), 1, seed=0))
    assert model.learning_rate == 1e-3 and model.actor_learning_rate == 1e-3
    assert model.exploration_sigma == 0.1 and model.noise_decay == 1.0
    assert [w.shape[-1] for w in model.actor.mlp.weights] == [256, 256, 2]
    spec, config = get_preset("paper"), MecConfig(num_uavs=2, num_ues=5)
    paper = MAT(spec.policy, make_vec_env(1, config=config), **spec.mat_kwargs(config))
    assert [w.shape[-1] for w in paper.actor.mlp.weights] == [400, 300, 200, 200, 2]
    assert (paper.learning_rate, paper.actor_learning_rate, paper.exploration_sigma) == (1e-4, 3e-5, 1.0)


def test_team_return_is_logged_and_evaluated_for_any_env():
    """On the reach env (shared reward r each step, 10 steps) the team return is 2 agents x the episode's sum of r."""
    from sb3_mat.common.evaluation import team_returns
    from sb3_mat.common.vec_env import vec_env_from_parallel

    env = vec_env_from_parallel(ReachEnv(), 2, seed=0)
    model = MAT("MlpPolicy", env, learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0)
    model.learn(2 * 2 * 20)  # 2 episodes of each copy
    assert len(model._team_returns) == 4
    per_agent = [e["r"] for e in model.ep_info_buffer]  # VecMonitor: one entry per agent and episode
    assert sorted(model._team_returns) == pytest.approx(sorted(2 * r for r in per_agent[::2]))
    returns = team_returns(model, vec_env_from_parallel(ReachEnv(), 2, seed=5), 3)
    # by hand, independently: fly the parallel env and sum both agents' rewards
    par = ReachEnv()
    obs, _ = par.reset(seed=5)
    total = 0.0
    for _ in range(10):
        stacked = np.stack([obs[a] for a in par.possible_agents])
        actions, _ = model.predict(stacked, deterministic=True)
        obs, rewards, *_ = par.step(dict(zip(par.possible_agents, actions, strict=True)))
        total += sum(rewards.values())
    assert returns.shape == (3,) and returns[0] == pytest.approx(total, rel=1e-5)


def test_save_without_optimizers_is_smaller_and_predicts_the_same(tmp_path):
    model = uav_model(num_envs=2, num_uavs=2)
    model.set_logger(Logger(None, []))
    model.learn(50)  # Adam keeps two moments per weight once it has stepped
    model.save(tmp_path / "full.zip")
    model.save(tmp_path / "slim.zip", optimizers=False)
    assert (tmp_path / "slim.zip").stat().st_size < 0.75 * (tmp_path / "full.zip").stat().st_size
    loaded = MAT.load(tmp_path / "slim.zip", env=model.env)
    obs = model.env.reset()
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    loaded.set_logger(Logger(None, []))
    loaded.learn(50)  # trains on with fresh optimizer states
    loaded.save(tmp_path / "again.zip")  # and saves whole again
    assert (tmp_path / "again.zip").stat().st_size > (tmp_path / "slim.zip").stat().st_size


def test_a_saturated_actor_is_logged_and_warned_once():
    """An actor whose last layer outputs +-10 before tanh sits at its bounds on every component: train/saturated is 1
    and one warning names the remedy; a fresh actor (outputs near 0) logs a share near 0 and does not warn."""
    import warnings

    model = uav_model(num_uavs=2, prioritized=False)
    fill(model, 8)
    model.train(gradient_steps=2, batch_size=8)
    assert model.logger.name_to_value["train/saturated"] < 0.2
    with th.no_grad():
        last = model.actor.mlp.biases[-1]
        last.copy_(th.where(th.arange(last.shape[-1]) % 2 == 0, 10.0, -10.0).expand_as(last))
        model.actor.mlp.weights[-1].zero_()
    with pytest.warns(UserWarning, match=r"100% of the actors' action components sit above 0.99 .*try action_reg > 0"):
        model.train(gradient_steps=2, batch_size=8)
    assert model.logger.name_to_value["train/saturated"] == 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model.train(gradient_steps=2, batch_size=8)  # once per model
