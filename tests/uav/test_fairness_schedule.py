"""The fairness exponent's curriculum (``MecConfig(fairness_schedule=(k_start, episodes))``): the reward's exponent
moves linearly from ``k_start`` to ``fairness_exponent`` over a copy's first episodes (or between knots);
validation, evaluation and the paper's scoring never see it. Checked against the same episodes flown at a fixed
exponent and by hand."""

import numpy as np
import pytest

from sb3_mat.envs import MecConfig, uav_mec_v0
from sb3_mat.uav.experiments import PAPER_REWARD, paper_view

EPISODE = {"reward_horizon": "episode", "fairness_exponent": 3.0, "reward_energy_exponent": 4.0}


def _episode_rewards(env, seed):
    """One episode of seeded random moves from ``reset(seed=seed)``: uav_0's rewards plus penalties, and the infos."""
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    gains, infos = [], []
    while env.agents:
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        _, rewards, _, _, info = env.step(actions)
        gains.append(rewards["uav_0"] + info["uav_0"]["penalty"])
        infos.append(info["uav_0"])
    return np.array(gains), infos


def test_the_exponent_by_episode_by_hand():
    config = MecConfig(**EPISODE, fairness_schedule=(4.0, 4))
    assert [config.fairness_exponent_at(e) for e in range(7)] == [4.0, 3.75, 3.5, 3.25, 3.0, 3.0, 3.0]
    assert MecConfig(**EPISODE).fairness_exponent_at(0) == 3.0  # no schedule: the exponent throughout


def test_knots_by_episode_by_hand():
    # 4 -> 3 over episodes 0..4, then 3 -> 2.5 over episodes 4..8, then 2.5 (the config's exponent)
    config = MecConfig(**{**EPISODE, "fairness_exponent": 2.5}, fairness_schedule=[(0, 4.0), (4, 3.0), (8, 2.5)])
    assert config.fairness_schedule == ((0, 4.0), (4, 3.0), (8, 2.5))  # normalized to a tuple of pairs
    expected = [4.0, 3.75, 3.5, 3.25, 3.0, 2.875, 2.75, 2.625, 2.5, 2.5, 2.5]
    assert [config.fairness_exponent_at(e) for e in range(11)] == expected
    env = uav_mec_v0.parallel_env(num_uavs=3, config=config)
    seen = []
    for seed in range(6):
        env.reset(seed=seed)
        seen.append(env.fairness_exponent)
    assert seen == expected[:6]
    assert config.as_evaluated().fairness_schedule is None


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_each_episode_is_rewarded_as_at_its_fixed_exponent(backend):
    scheduled = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, fairness_schedule=(5.0, 2), **EPISODE)
    for episode, k in enumerate([5.0, 4.0, 3.0, 3.0]):
        gains, infos = _episode_rewards(scheduled, seed=episode)
        assert scheduled.fairness_exponent == k and scheduled.episodes_begun == episode + 1
        fixed = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, **{**EPISODE, "fairness_exponent": k})
        np.testing.assert_allclose(gains, _episode_rewards(fixed, seed=episode)[0], rtol=1e-12)
        # by hand: the episode's rewards sum to J_T at exponent k (times E_ref^3 for reward_energy_exponent 4)
        n, slots, last = scheduled.config.num_ues, len(infos), infos[-1]
        mean_energy = sum(i["energy"] for i in infos) / (n * slots)
        e_ref = scheduled.config.local_task_energy
        objective = last["fairness_load"] * last["fairness_ue"] ** k / mean_energy * (e_ref / mean_energy) ** 3
        assert gains.sum() == pytest.approx(objective, rel=1e-9)
        assert last["fairness_ue"] < 0.99  # f^e below 1, so the exponent changes J: the check can fail


def test_validation_and_scoring_drop_the_schedule():
    config = MecConfig(**EPISODE, fairness_schedule=[4.0, 100])
    assert config.fairness_schedule == (4.0, 100)  # lists (YAML, JSON) become the pair
    assert config.as_evaluated() == MecConfig(**EPISODE)
    assert config.replace(**PAPER_REWARD) == MecConfig() and paper_view(config) == MecConfig()
    assert MecConfig.from_kwargs(**config.to_dict()) == config  # the env_config.yml round trip
    knots = MecConfig(**EPISODE, fairness_schedule=[[0, 4], [10, 3.5], [20, 3]])  # as YAML gives them back
    assert knots.fairness_schedule == ((0, 4.0), (10, 3.5), (20, 3.0))
    assert MecConfig.from_kwargs(**knots.to_dict()) == knots and knots.as_evaluated() == MecConfig(**EPISODE)


class Killed(Exception):
    """Stands in for a SIGKILL after a checkpoint."""


def test_a_resumed_run_goes_on_where_the_schedule_was(tmp_path, monkeypatch):
    import sb3_mat.zoo.training as training
    from sb3_mat.zoo.checkpoints import RunCheckpointCallback

    save = RunCheckpointCallback.save

    def save_then_die(self):  # killed after the checkpoint at episode 2 of each of the 2 copies (160 timesteps)
        folder = save(self)
        if self.num_timesteps >= 2 * 2 * 2 * 20:
            raise Killed
        return folder

    monkeypatch.setattr(RunCheckpointCallback, "save", save_then_die)
    tiny = {"num_envs": 2, "learning_starts": 40, "batch_size": 16, "policy_kwargs": {"net_arch": [8]}}
    overrides = {**tiny, "env_kwargs": {**EPISODE, "saving_exponent": 0.0, "fairness_schedule": (4.0, 6)}}
    with pytest.raises(Killed):
        training.train("UavMec-M2-v0", "fast", 8, 0, tmp_path, eval_every=0, checkpoint_every=2, hyperparams=overrides)
    monkeypatch.setattr(RunCheckpointCallback, "save", save)
    run = tmp_path / "mat" / "UavMec-M2-v0_1"
    begun, learn = [], training._learn

    def spy(model, *args, **kwargs):  # the copies' count of episodes when the resumed learning starts
        begun.append(model.get_env().get_attr("episodes_begun"))
        return learn(model, *args, **kwargs)

    monkeypatch.setattr(training, "_learn", spy)
    training.resume(run)
    assert begun == [[2, 2, 2, 2]]  # 2 episodes of each copy were flown: k 3.67 next


@pytest.mark.parametrize(
    "value",
    [
        (0.0, 5), (4.0, 0), (4.0, 2.5), (11.0, 5), (4.0,), "4", (4.0, True),
        ((0, 4.0),),  # one knot
        ((1, 4.0), (10, 3.0)),  # not from episode 0
        ((0, 4.0), (10, 3.5), (10, 3.0)),  # episodes not increasing
        ((0, 4.0), (10, 2.5)),  # the last exponent not fairness_exponent
        ((0, 4.0), (10, 3.0, 1)),  # a knot of three
        ((0, 12.0), (10, 3.0)),  # an exponent outside (0, 10]
        ((0, 4.0), (2.5, 3.0)),  # an episode not an integer
    ],
)  # fmt: skip
def test_bad_schedule_is_a_one_line_error(value):
    allowed = r"allowed None, a pair \(k_start in \(0, 10\], episodes an integer >= 1\) or knots \(\(0, k_0\), \.\.\., "
    allowed += r"\(e_n, fairness_exponent=3\)\)"
    with pytest.raises(ValueError, match=f"MecConfig.fairness_schedule=.* is invalid: {allowed}") as info:
        MecConfig(fairness_exponent=3.0, fairness_schedule=value)
    assert "\n" not in str(info.value)
