"""MAT on an env it was not written for: MPE's simple_spread_v3 (mpe2 1.1.1, continuous actions) through the adapter."""

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import vec_env_from_parallel
from sb3_mat.evaluation import team_returns

simple_spread_v3 = pytest.importorskip("mpe2.simple_spread_v3", reason="mpe2 is a dev dependency")


def spread(cycles=5):
    return simple_spread_v3.parallel_env(N=3, max_cycles=cycles, continuous_actions=True)


def test_time_limits_are_bootstrapped_not_terminal():
    venv = vec_env_from_parallel(spread(), 2, seed=0)
    venv.reset()
    for _ in range(5):
        _, _, dones, infos = venv.step(np.full((6, 5), 0.5, np.float32))
    assert dones.all() and all(info["TimeLimit.truncated"] for info in infos)  # max_cycles is a time limit


def test_train_save_load_round_trip_with_episode_noise(tmp_path):
    venv = vec_env_from_parallel(spread(), 2, seed=0)
    model = MAT(
        "MlpPolicy", venv, seed=0, learning_starts=30, batch_size=16, noise_sigma=0.5, noise_decay=0.5,
        noise_decay_unit="episode", policy_kwargs={"net_arch": [32, 32]},
    )  # fmt: skip
    model.learn(6 * 5 * 4)  # 4 episodes of each of the 2 copies (5 cycles, 3 agents)
    assert model.exploration_sigma == pytest.approx(0.5 * 0.5**4)  # decays per episode outside the UAV env too
    assert len(model._team_returns) == 8 and model.replay_buffer.size() > 0
    model.save(tmp_path / "spread")
    loaded = MAT.load(tmp_path / "spread", env=venv)
    obs = venv.reset()
    actions, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, model.predict(obs, deterministic=True)[0])
    assert actions.shape == (6, 5) and (actions >= 0).all() and (actions <= 1).all()  # Box(0, 1) actions
    returns = team_returns(loaded, vec_env_from_parallel(spread(), 1, seed=3), 2)
    assert returns.shape == (2,) and np.isfinite(returns).all()
