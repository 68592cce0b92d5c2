"""The reward's fairness exponent (``MecConfig(fairness_exponent=k)``): ``f^u (f^e)^k / mean(E) - p``, checked by hand
from the slot's own f^e, f^u and energy on both backends, with difference rewards, and its errors."""

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0

BACKENDS = ["numpy", "numba"]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("k", [2.0, 0.5])
def test_reward_is_fairness_to_the_power_k_over_mean_energy(backend, k):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, fairness_exponent=k)
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(6):
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        info = infos["uav_0"]
        mean_energy = info["energy"] / env.config.num_ues
        for agent in env.agents:  # from the slot's own figures, by hand
            expected = info["fairness_load"] * info["fairness_ue"] ** k / mean_energy - infos[agent]["penalty"]
            assert rewards[agent] == pytest.approx(expected, rel=1e-9)
        assert 0 < info["fairness_ue"] < 1  # f^e^k differs from f^e: the check can fail


@pytest.mark.parametrize("backend", BACKENDS)
def test_exponent_one_is_the_papers_reward(backend):
    paper, one = uav_mec_v0.parallel_env(backend=backend), uav_mec_v0.parallel_env(backend=backend, fairness_exponent=1)
    paper.reset(seed=1)
    one.reset(seed=1)
    actions = {a: np.array([0.3, 0.9], np.float32) for a in paper.agents}
    assert paper.step(actions)[1] == one.step(actions)[1]


@pytest.mark.parametrize("value", [0, -1.0, 11.0, float("nan"), True, "2"])
def test_fairness_exponent_errors(value):
    with pytest.raises(ValueError, match=r"fairness_exponent=.* is invalid: allowed a number in \(0, 10\]"):
        MecConfig(fairness_exponent=value)
