"""scripts/diagnose_rl.py's true deviation values rest on the env replaying an episode exactly from its reset seed."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.evaluation import run_episodes

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "diagnose_rl.py"


@pytest.fixture(scope="module")
def diagnose():
    spec = importlib.util.spec_from_file_location("diagnose_rl", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_replayed_returns_are_the_episodes_own(diagnose):
    config = MecConfig(num_uavs=2, num_ues=10, obs_coverage=True, obs_time=True, action_encoding="cartesian")
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, gamma=0.9, policy_kwargs={"net_arch": [16]})
    flown = run_episodes(model, config, 1, seed=3)  # the evaluator's own episode, reset seed 3
    rewards = flown.reward[0]
    env = uav_mec_v0.parallel_env(config=config)
    prefix = list(model.predict(np.zeros((2, env.obs_dim), np.float32))[0][None].repeat(config.num_slots, 0))
    # From slot 0 the prefix is unused: the replay is the policy's episode, its return discounted by hand.
    total, (_, action, positions, served) = diagnose.replayed_return(model, env, 3, prefix, 0)
    assert total == pytest.approx(sum(0.9**t * r for t, r in enumerate(rewards)), rel=1e-9)
    np.testing.assert_allclose(positions, flown.trajectory[0, 0])
    assert served.sum() == 0
    # Replacing an agent's move by its own is no change; another move is one.
    same, _ = diagnose.replayed_return(model, env, 3, prefix, 0, agent=1, move=action[1])
    other, _ = diagnose.replayed_return(model, env, 3, prefix, 0, agent=1, move=-action[1])
    assert same == total and other != total
    # From slot 5, after the policy's own first moves (flown here), the replay gives the episode's return from slot 5.
    obs, _ = env.reset(seed=3)
    own = []
    for _ in range(5):
        own.append(model.predict(np.stack([obs[a] for a in env.possible_agents]), deterministic=True)[0])
        obs, *_ = env.step(dict(zip(env.possible_agents, own[-1], strict=True)))
    later, (_, _, positions, _) = diagnose.replayed_return(model, env, 3, own, 5)
    assert later == pytest.approx(sum(0.9 ** (t - 5) * rewards[t] for t in range(5, config.num_slots)), rel=1e-9)
    np.testing.assert_allclose(positions, flown.trajectory[0, 5])


def test_heldout_moves_score_the_policys_own_episode(diagnose):
    from sb3_mat.evaluation import HELDOUT_LAYOUT_SEEDS, run_layouts

    config = MecConfig(num_uavs=2, num_ues=10, ue_layout="random", obs_coverage=True, obs_time=True,
                       action_encoding="cartesian", fairness_exponent=2.0)  # fmt: skip
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, policy_kwargs={"net_arch": [16]})
    moves = diagnose.heldout_moves(model, config, layouts=2)
    assert moves["cases"] == 2 * config.num_slots * config.num_uavs
    # the own move's next-slot reward is the reward of the policy's own episode on each layout, slot by slot
    flown = run_layouts(lambda _layout: model, config, HELDOUT_LAYOUT_SEEDS[:2])
    assert moves["reward_own"] == pytest.approx(np.mean([r.reward[0] for r in flown]), rel=1e-9)
    for key in ("greedy_pays", "critic_greedy", "critic_own_over_hover"):
        assert 0 <= moves[key] <= 1


def test_heldout_search_takes_the_critics_first_choice(diagnose, monkeypatch):
    """The searched move is the candidate the agent's critic ranks first: with a critic that scores a move by minus
    its distance from a point c, the pick lies next to c, so it outranks the own move (never within 0.05 of c here)."""
    config = MecConfig(num_uavs=2, num_ues=10, ue_layout="random", obs_coverage=True, obs_time=True,
                       action_encoding="cartesian")  # fmt: skip
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, policy_kwargs={"net_arch": [16]})
    c = np.array([0.3, -0.2])

    def near_c(_model, states, joints):
        m = joints.shape[0]
        return np.stack([-np.linalg.norm(joints[k, :, k] - c, axis=-1) for k in range(m)])

    monkeypatch.setattr(diagnose, "critic_q", near_c)
    own = diagnose.heldout_moves(model, config, layouts=1, candidates=0)
    assert "critic_search" not in own
    moves = diagnose.heldout_moves(model, config, layouts=1, candidates=2000)
    assert moves["critic_search"] == 1.0
    assert moves["reward_own"] == own["reward_own"] and moves["critic_greedy"] == own["critic_greedy"]
    assert 0 < moves["search_distance"] <= 2 * np.sqrt(2) and np.isfinite(moves["reward_search"])


def test_a_policy_only_checkpoint_is_refused(diagnose, tmp_path):
    """Every table reads the critics: a model saved without them (as shipped) would be scored by fresh ones."""
    from sb3_mat.training import train

    run = train("UavMec-M2-v0", "fast", episodes=4, folder=tmp_path, eval_every=0)
    env_id, config, model = diagnose.load_run(run, "final")
    assert env_id == "UavMec-M2-v0" and config.num_uavs == 2 and model.critics_loaded
    model.save(run / f"{env_id}.zip", policy_only=True)
    with pytest.raises(SystemExit, match="saved policy-only"):
        diagnose.load_run(run, "final")


def test_credit_noise_own_spread_is_the_same_under_either_credit(diagnose):
    """``R_{-k}`` does not depend on agent k's move, so the same draws of k's own noise spread its difference reward
    exactly as they spread the team's; the others' noise spreads the team's reward, which every agent gets."""
    config = MecConfig(num_uavs=2, num_ues=40, num_slots=6, ue_layout="random", obs_coverage=True, obs_time=True,
                       action_encoding="cartesian", reward_horizon="episode")  # fmt: skip
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, policy_kwargs={"net_arch": [16]})
    c = diagnose.credit_noise(model, config, layouts=1, sigma=0.5, samples=4)
    assert c["cases"] == config.num_slots * config.num_uavs
    assert c["shared_own"] > 0 and c["difference_own"] == pytest.approx(c["shared_own"], rel=1e-9)
    assert c["shared_others"] > 0 and c["difference_others"] != c["shared_others"]


def test_true_values_against_critics_that_always_prefer_one_move(diagnose, monkeypatch):
    """A critic that ranks GREEDY's move above every other agrees with the true order exactly where GREEDY's move raises
    the true return; one that ranks the own move first agrees exactly where it does not."""
    config = MecConfig(num_uavs=2, num_ues=20, num_slots=6, ue_layout="random", obs_coverage=True, obs_time=True,
                       action_encoding="cartesian")  # fmt: skip
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, policy_kwargs={"net_arch": [16]})
    found = {}
    for preferred in (0, 1):  # joints[0] is the own move, joints[1] GREEDY's

        def prefers(_model, _obs, joints, _k, preferred=preferred):
            q = np.zeros(len(joints))
            q[preferred] = 1.0
            return q

        monkeypatch.setattr(diagnose, "agent_q", prefers)
        found[preferred] = diagnose.heldout_deviations(model, config, layouts=1, every=3, candidates=3)
    own, greedy = found[0], found[1]
    assert own["cases"] == greedy["cases"] == 2 * config.num_uavs
    assert own["greedy_pays"] == greedy["greedy_pays"] > 0  # the true values do not depend on the critic
    assert greedy["critic_agrees"] == pytest.approx(greedy["greedy_pays"])
    assert own["critic_agrees"] == pytest.approx(1 - own["greedy_pays"])
    assert greedy["critic_greedy_where_pays"] == 1.0 and own["critic_greedy_where_pays"] == 0.0


def test_the_model_gain_in_numpy_is_the_critics(diagnose):
    """Two implementations of the gain MAT's ``model_gain`` climbs: the script's in numpy and metres from the tokens,
    the critic's in torch and units of L."""
    import torch as th

    from sb3_mat.envs.geometry import decode_moves_t

    config = MecConfig(num_uavs=3, num_ues=15, ue_layout="random", obs_coverage=True, obs_time=True, obs_served=False,
                       obs_nearest_ues=6, action_encoding="cartesian")  # fmt: skip
    env = uav_mec_v0.parallel_env(backend="numpy", config=config)
    obs, _ = env.reset(seed=5)
    for _ in range(3):
        obs, *_ = env.step({a: np.array([0.5, -0.4], np.float32) for a in env.agents})
    kwargs = {"critic_reach": uav_mec_v0.nearest_ue_reach(config), "net_arch": [8]}
    critic = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), policy_kwargs=kwargs).critic
    for agent in env.agents:
        for move in ([0.0, 0.0], [0.9, 0.2], [-0.3, -0.7]):
            action = np.array(move)
            want = critic.reach_gain(th.as_tensor(obs[agent]), decode_moves_t(th.as_tensor(action).float(), "cartesian"), 2.0)
            assert diagnose.model_gain(config, obs[agent], action, 2.0) == pytest.approx(float(want), rel=1e-4, abs=1e-7)


def test_local_signs_flip_with_the_critic_and_the_model(diagnose, monkeypatch):
    """Each local case counts whether a change has the true change's sign; a negated critic (or model) gets exactly the
    cases the other missed."""
    config = MecConfig(num_uavs=2, num_ues=20, num_slots=6, ue_layout="random", obs_coverage=True, obs_time=True,
                       obs_nearest_ues=5, action_encoding="cartesian")  # fmt: skip
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, policy_kwargs={"net_arch": [16]})
    kwargs = {"layouts": 1, "every": 3, "candidates": 2, "sigma": 0.3}
    plain = diagnose.heldout_deviations(model, config, **kwargs)
    critic, gain = diagnose.agent_q, diagnose.model_gain
    monkeypatch.setattr(diagnose, "agent_q", lambda *args: -critic(*args))
    monkeypatch.setattr(diagnose, "model_gain", lambda *args: -gain(*args))
    negated = diagnose.heldout_deviations(model, config, **kwargs)
    for key in ("local_critic", "local_critic_next", "local_model", "local_model_next"):
        assert 0 < plain[key] < 1
        assert plain[key] + negated[key] == pytest.approx(1.0)


def test_gain_maxima_against_gains_that_peak_or_dip_at_the_own_move(diagnose, monkeypatch):
    """A policy that always hovers, against a gain that peaks at the hover (every other move gains less: a maximum, local
    and global) and one that dips there (every other move gains more)."""
    config = MecConfig(num_uavs=2, num_ues=20, num_slots=4, ue_layout="random", obs_coverage=True, obs_time=True,
                       obs_nearest_ues=5, action_encoding="cartesian")  # fmt: skip
    model = MAT("MlpPolicy", make_vec_env(1, seed=0, config=config), seed=0, policy_kwargs={"net_arch": [16]})
    monkeypatch.setattr(model, "predict", lambda obs, deterministic=True: (np.zeros((len(obs), 2), np.float32), None))
    obs = np.asarray(make_vec_env(1, seed=0, config=config).reset()[0], np.float64)
    moves = np.random.default_rng(0).uniform(-1, 1, (6, 2))
    batched = diagnose.model_gains(config, obs, moves, 3.0)  # one call, as each move alone
    assert batched.shape == (6,) and np.any(batched > 0)
    np.testing.assert_allclose(batched, [diagnose.model_gain(config, obs, move, 3.0) for move in moves], rtol=1e-12)
    found = {}
    for sign in (-1.0, 1.0):
        monkeypatch.setattr(diagnose, "model_gains", lambda _c, _o, moves, _f, sign=sign: sign * np.sum(moves**2, axis=-1))
        found[sign] = diagnose.gain_maxima(model, config, layouts=1, candidates=8, local=4)
    peak, dip = found[-1.0], found[1.0]
    assert peak["cases"] == dip["cases"] == config.num_slots * config.num_uavs
    assert peak["local_up"] == 0.0 and peak["own_at_best"] == 1.0 and peak["best"] < peak["own"] == 0.0
    assert dip["local_up"] == 1.0 and dip["own_at_best"] == 0.0 and dip["best"] > dip["own"] == 0.0
