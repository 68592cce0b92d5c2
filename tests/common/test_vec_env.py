"""The SuperSuit adapter: layout convention, seeding, horizon rule, and SB3 compatibility."""

import numpy as np
import pytest
from stable_baselines3 import DDPG

from sb3_mat.common.vec_env import vec_env_from_parallel
from sb3_mat.envs import make_vec_env, uav_mec_v0


def test_shapes_and_convention():
    venv = make_vec_env(3, seed=0, num_uavs=2, num_ues=10)
    assert venv.num_envs == 6 and venv.num_agents == 2 and venv.num_copies == 3
    obs = venv.reset()
    assert obs.shape == (6, 2 + 1 + 10 + 2) and obs.dtype == np.float32
    # Sub-env i is agent i % M of copy i // M: compare with a parallel_env reset with seed + copy.
    for copy in range(3):
        env = uav_mec_v0.parallel_env(num_uavs=2, num_ues=10)
        ref, _ = env.reset(seed=0 + copy)
        for m in range(2):
            np.testing.assert_array_equal(obs[copy * 2 + m], ref[f"uav_{m}"])
    # and stepping keeps the mapping: give copy 1's agent 0 a distinctive move
    actions = np.zeros((6, 2), np.float32)
    actions[:, 1] = -1.0  # everybody hovers
    actions[2] = [-1.0, 1.0]  # copy 1, uav_0: east 20 m
    obs, rewards, dones, infos = venv.step(actions)
    assert rewards.shape == (6,) and dones.shape == (6,)
    assert infos[2]["position"].tolist() == pytest.approx([30.0, 10.0])
    assert infos[0]["position"].tolist() == pytest.approx([10.0, 10.0])
    assert venv.get_attr("t") == [1] * 6


def test_seeded_reset_is_reproducible():
    def run(seed):
        venv = make_vec_env(2, seed=seed, ue_layout="random")
        first = venv.reset()
        actions = np.random.default_rng(0).uniform(-1, 1, (25, 8, 2)).astype(np.float32)
        return np.array([first] + [venv.step(a)[0] for a in actions])  # across an episode boundary

    np.testing.assert_array_equal(run(7), run(7))
    assert not np.array_equal(run(7), run(8))


def test_unseeded_copies_differ():
    venv = make_vec_env(2, ue_layout="random", num_uavs=1)
    venv.reset()
    venv.step(np.zeros((2, 2), np.float32))
    positions = venv.get_attr("ue_positions")
    assert not np.array_equal(positions[0], positions[1])


@pytest.mark.parametrize(("horizon", "truncated"), [("terminal", False), ("truncated", True)])
def test_horizon_rule(horizon, truncated):
    venv = make_vec_env(1, seed=0, num_uavs=2, num_slots=3, horizon=horizon)
    venv.reset()
    for _t in range(3):
        _, _, dones, infos = venv.step(np.zeros((2, 2), np.float32))
    assert dones.all()
    assert all(info["TimeLimit.truncated"] is truncated for info in infos)
    assert all("terminal_observation" in info for info in infos)
    assert infos[0]["episode"]["l"] == 3


def test_bad_arguments():
    with pytest.raises(ValueError, match="horizon"):
        make_vec_env(1, horizon="forever")
    with pytest.raises(ValueError, match="num_envs"):
        make_vec_env(0)
    with pytest.raises(ValueError, match="num_uavs"):
        make_vec_env(1, num_uavs=-2)


def test_sb3_ddpg_trains_on_the_vec_env_reproducibly_by_seed():
    """Plain SB3 DDPG runs on the adapter's VecEnv (one sub-env per agent), updates its actor, and two runs of one
    seed end with the same weights while another seed's differ (the adapter seeds every copy)."""

    def train(seed):
        venv = make_vec_env(2, num_uavs=2, num_ues=10)
        model = DDPG("MlpPolicy", venv, seed=seed, learning_starts=50, policy_kwargs={"net_arch": [16]}, verbose=0)
        start = model.policy.actor.mu[0].weight.detach().numpy().copy()
        model.learn(200)
        end = model.policy.actor.mu[0].weight.detach().numpy().copy()
        assert model._n_updates > 0 and not np.array_equal(start, end)  # it trained
        return end

    np.testing.assert_array_equal(train(0), train(0))
    assert not np.array_equal(train(0), train(1))


def test_any_env_time_limits_are_read_from_its_truncations():
    """An outside env (the reach env truncates at its horizon, never terminates): its last step is a time limit."""
    from tests.reach_env import ReachEnv

    class Terminating(ReachEnv):
        def step(self, actions):
            obs, rewards, _, truncations, infos = super().step(actions)
            return obs, rewards, truncations, dict.fromkeys(truncations, False), infos  # ends as true terminations

    for par_env, truncated in ((ReachEnv(horizon=3), True), (Terminating(horizon=3), False)):
        venv = vec_env_from_parallel(par_env, 2, seed=0)
        venv.reset()
        ends = [venv.step(np.zeros((4, 2), np.float32))[2].all() for _ in range(2)]
        _, _, dones, infos = venv.step(np.zeros((4, 2), np.float32))
        assert dones.all() and not any(ends)  # the third step ends the episode, not before
        assert [info["TimeLimit.truncated"] for info in infos] == [truncated] * 4
        assert all(info["terminal_observation"].shape == (4,) for info in infos)


def test_raw_supersuit_path_names_the_adapter():
    import supersuit as ss

    from sb3_mat import MAT
    from tests.reach_env import ReachEnv

    raw = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(ReachEnv()), 2, num_cpus=0, base_class="stable_baselines3")
    with pytest.raises(ValueError, match=r"vec_env_from_parallel\(parallel_env, num_envs\)"):
        MAT("MlpPolicy", raw)
    with pytest.raises(ValueError, match=r"vec_env_from_parallel\(parallel_env, num_envs\)"):
        MAT("MlpPolicy", raw, num_agents=2, seed=0)
