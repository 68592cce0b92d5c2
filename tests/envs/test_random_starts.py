"""Exploring starts (``random_starts``): training episodes that start the UAVs anywhere; evaluation flies the paper's."""

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.uav.presets import get_preset


def test_random_starts_are_inside_apart_and_reproducible_by_seed():
    env = uav_mec_v0.parallel_env(num_uavs=4, random_starts=1.0, min_separation=5.0)
    starts = []
    for seed in range(50):
        env.reset(seed=seed)
        p = env.positions.copy()
        assert ((p >= 0) & (p <= 100)).all()
        gap = np.linalg.norm(p[:, None] - p[None], axis=-1)[~np.eye(4, dtype=bool)]
        assert gap.min() >= 5.0
        starts.append(p)
    env.reset(seed=7)
    np.testing.assert_array_equal(env.positions, starts[7])  # the same seed, the same starts
    assert not np.allclose(starts[0], starts[1])
    paper = np.array(env.config.start_positions)
    assert not any(np.allclose(p, paper) for p in starts)


def test_random_starts_is_a_probability_per_reset():
    env = uav_mec_v0.parallel_env(num_uavs=3, random_starts=0.5)
    paper = env.config.start_positions
    drawn = 0
    for seed in range(200):
        env.reset(seed=seed)
        drawn += not np.allclose(env.positions, paper)
    assert 70 <= drawn <= 130  # binomial(200, 0.5): 100 +- 30 is beyond 4 standard deviations
    never = uav_mec_v0.parallel_env(num_uavs=3)
    for seed in range(5):  # the default draws nothing: always the paper's starts
        never.reset(seed=seed)
        np.testing.assert_array_equal(never.positions, paper)


def test_evaluation_flies_the_paper_starts(tmp_path):
    from sb3_mat.uav.episodes import run_episodes
    from sb3_mat.uav.experiments import load_model, score_run
    from sb3_mat.zoo.training import train

    overrides = {"learning_starts": 20, "env_kwargs": {**_rl_view(), "random_starts": 1.0}}
    run = train("UavMec-M2-v0", "mat", episodes=8, folder=tmp_path, eval_every=1, eval_episodes=1, threads=1,
                checkpoint_every=0, hyperparams=overrides)  # fmt: skip
    config = get_preset("mat").scenario(MecConfig(num_uavs=2, random_starts=1.0))
    assert config.as_evaluated() == config.replace(random_starts=0.0) and config.as_evaluated().random_starts == 0
    scored = score_run(run, "UavMec-M2-v0", episodes=2)
    flown = config.as_evaluated().replace(fairness_exponent=1.0)
    own = run_episodes(load_model(run / "best_model.zip", flown), flown, 2, seed=0)
    assert scored["fairness_ue"] == pytest.approx(float(own.fairness_ue[:, -1].mean()))
    np.testing.assert_allclose(own.trajectory[:, 0], np.broadcast_to(config.start_positions, (2, 2, 2)))
    drawn = run_episodes(load_model(run / "best_model.zip", config), config, 2, seed=0)  # the control: other starts
    assert not np.allclose(drawn.trajectory[:, 0], own.trajectory[:, 0])


def _rl_view():
    return dict(get_preset("mat").env_kwargs)


@pytest.mark.parametrize("value", [-0.1, 1.5, True, "half"])
def test_bad_random_starts_is_a_one_line_error(value):
    allowed = "allowed a probability in \\[0, 1\\]"
    with pytest.raises(ValueError, match=f"MecConfig.random_starts={value!r} is invalid: {allowed}"):
        MecConfig(random_starts=value)
