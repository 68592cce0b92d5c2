"""The energy budget (``MecConfig(energy_budget=b)``, :class:`sb3_mat.callbacks.EnergyBudgetCallback`): the reward's
fairness exponent moved by a dual step on the measured UE energy, the fairest policy within the budget kept. The
steps and the choice of the best model are recomputed here from the probes' figures, and the best model is flown
again to check that it is the probe's."""

import math

import numpy as np
import pytest

from sb3_mat.callbacks import EnergyBudgetCallback
from sb3_mat.envs import MecConfig, make_vec_env, uav_mec_v0
from sb3_mat.evaluation import run_episodes
from sb3_mat.experiments import load_model
from sb3_mat.mat import MAT
from sb3_mat.zoo import read_yaml

EPISODE = {"reward_horizon": "episode", "fairness_exponent": 3.0, "reward_energy_exponent": 4.0}
TINY = {"learning_starts": 40, "batch_size": 16, "policy_kwargs": {"net_arch": [8]}}


def _episode_gains(env, seed):
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    gains = []
    while env.agents:
        _, rewards, _, _, info = env.step({a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
        gains.append(rewards["uav_0"] + info["uav_0"]["penalty"])
    return np.array(gains)


def test_config_field_and_what_validation_sees():
    config = MecConfig(**EPISODE, energy_budget=0.7, fairness_schedule=(4.0, 5))
    assert config.energy_budget == 0.7 and config.schedule_episodes == 5
    assert config.as_evaluated() == MecConfig(**EPISODE)  # validation and scoring: no budget, no schedule
    assert MecConfig.from_kwargs(**config.to_dict()) == config  # the env_config.yml round trip
    assert MecConfig(**EPISODE, fairness_schedule=((0, 4.0), (7, 3.5), (12, 3.0))).schedule_episodes == 12
    assert MecConfig().schedule_episodes == 0


@pytest.mark.parametrize("value", [0.0, 1.5, float("nan"), "0.7", True, -0.2])
def test_bad_budget_is_a_one_line_error(value):
    allowed = r"allowed None or a fraction of RANDOM's UE energy in \(0, 1\]"
    with pytest.raises(ValueError, match=f"MecConfig.energy_budget=.* is invalid: {allowed}") as info:
        MecConfig(energy_budget=value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_set_exponent_rewards_the_next_episodes_as_a_fixed_one(backend):
    env = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, fairness_schedule=(5.0, 4), **EPISODE)
    env.reset(seed=0)
    assert env.fairness_exponent == 5.0
    env.set_fairness_exponent(2.25)
    assert env.fairness_exponent == 5.0  # this episode keeps its exponent
    gains = _episode_gains(env, seed=1)
    assert env.fairness_exponent == 2.25
    fixed = uav_mec_v0.parallel_env(backend=backend, num_uavs=3, **{**EPISODE, "fairness_exponent": 2.25})
    np.testing.assert_allclose(gains, _episode_gains(fixed, seed=1), rtol=1e-12)
    env.set_fairness_exponent(None)  # the schedule again, at the copy's episode count (the third: 5 - 2 * 0.5)
    env.reset(seed=2)
    assert env.fairness_exponent == 4.0
    for bad in (0.0, 11.0, float("inf"), "3", True):
        with pytest.raises(ValueError, match=r"set_fairness_exponent\(.*\) is invalid: allowed None or a number in"):
            env.set_fairness_exponent(bad)


def _learn(tmp_path, budget, episodes_per_copy, schedule=(4.0, 2), **callback):
    config = MecConfig(num_uavs=2, **EPISODE, energy_budget=budget, fairness_schedule=schedule)
    env = make_vec_env(2, seed=0, config=config)
    model = MAT("MlpPolicy", env, seed=0, **TINY)
    budgeted = EnergyBudgetCallback(config, tmp_path, seed=7, every=1, episodes=1, **callback)
    model.learn(episodes_per_copy * 20 * env.num_envs, callback=budgeted)
    return config, env, model, budgeted


def test_the_dual_steps_and_the_best_model_by_hand(tmp_path):
    config, env, _, budgeted = _learn(tmp_path, budget=0.9, episodes_per_copy=6, step=0.3)
    rows = read_yaml(tmp_path / EnergyBudgetCallback.FILE)["probes"]
    assert [row["episodes"] for row in rows] == list(range(7))  # a probe at the start and after each episode
    # RANDOM's energy over 10 episodes of the probes' seeds, flown here apart
    from sb3_mat.baselines import RandomPolicy

    random = RandomPolicy(config.as_evaluated(), seed=7)
    reference = run_episodes(random, config.as_evaluated(), 10, seed=7).total_energy.mean()
    assert budgeted.random_energy == pytest.approx(reference, rel=1e-12)
    k, lo, hi = 3.0, 2.0, 4.5
    best, best_row = (-1, -math.inf), None
    for row in rows:
        if row["episodes"] >= 2:  # the schedule spans each copy's first 2 episodes: no step before
            k = float(np.clip(math.exp(math.log(k) - 0.3 * math.log(row["energy_ratio"] / 0.9)), lo, hi))
            assert row["exponent"] == pytest.approx(k, rel=1e-12)
        else:  # the schedule's exponent, 4 falling to 3
            assert row["exponent"] == [4.0, 3.5][row["episodes"]]
        within = row["energy_ratio"] <= 0.9
        key = (1, row["fairness_ue"] * row["fairness_load"]) if within else (0, -row["energy_ratio"])
        assert row["best"] == (key > best)
        if key > best:
            best, best_row = key, row
    assert len({row["exponent"] for row in rows}) > 2  # the exponent moved: the check above can fail
    assert env.get_attr("fairness_exponent_set") == [k] * env.num_envs  # the copies pay the last step's exponent
    # the saved best model is the best probe's policy: flown again on its seed, the same figures
    again = run_episodes(load_model(tmp_path / "best_model.zip", config.as_evaluated()), config.as_evaluated(), 1, 7)
    assert again.total_energy.mean() / reference == pytest.approx(best_row["energy_ratio"], rel=1e-9)
    assert again.fairness_ue[0, -1] == pytest.approx(best_row["fairness_ue"], rel=1e-9)


def test_the_exponent_stays_within_its_bounds(tmp_path):
    # a budget no policy meets: k falls each probe until k_min, and the best model is the least energy seen
    _, _, _, budgeted = _learn(tmp_path, budget=0.05, episodes_per_copy=5, schedule=None, step=2.0, bounds=(2.5, 3.5))
    rows = budgeted.rows
    assert rows[-1]["exponent"] == 2.5 and rows[0]["exponent"] < 3.0
    flagged = [row["energy_ratio"] for row in rows if row["best"]]
    assert flagged == sorted(flagged, reverse=True) and flagged[-1] == min(row["energy_ratio"] for row in rows)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"every": 0}, r"every=0 is invalid: allowed an integer >= 1"),
        ({"episodes": 1.5}, r"episodes=1.5 is invalid: allowed an integer >= 1"),
        ({"step": -1.0}, r"step=-1.0 is invalid: allowed a number > 0"),
        ({"bounds": (3.5, 4.0)}, r"bounds=\(3.5, 4.0\) is invalid: allowed 0 < k_min <= fairness_exponent=3 <= k_max"),
    ],
)
def test_bad_callback_arguments_are_one_line_errors(tmp_path, kwargs, message):
    config = MecConfig(**EPISODE, energy_budget=0.7)
    with pytest.raises(ValueError, match=message):
        EnergyBudgetCallback(config, tmp_path, **kwargs)
    with pytest.raises(ValueError, match=r"config.energy_budget is None"):
        EnergyBudgetCallback(MecConfig(**EPISODE), tmp_path)


class Killed(Exception):
    """Stands in for a SIGKILL."""


def test_a_run_with_a_budget_keeps_its_best_model_and_resumes(tmp_path, monkeypatch):
    import sb3_mat.training as training

    probe = EnergyBudgetCallback._probe

    def probe_then_die(self):  # killed at the probe after each copy's episode 20, before its checkpoint
        probe(self)
        if self._episodes >= 20 and not getattr(EnergyBudgetCallback, "resumed", False):
            raise Killed

    monkeypatch.setattr(EnergyBudgetCallback, "_probe", probe_then_die)
    overrides = {**TINY, "num_envs": 2, "env_kwargs": {**EPISODE, "energy_budget": 0.8}}
    with pytest.raises(Killed):
        training.train("UavMec-M2-v0", "fast", 60, 0, tmp_path, eval_every=5, eval_episodes=1, checkpoint_every=10,
                       overrides=overrides)  # fmt: skip
    run = tmp_path / "mat" / "UavMec-M2-v0_1"
    before = read_yaml(run / EnergyBudgetCallback.FILE)["probes"]
    assert [row["episodes"] for row in before] == [0, 10, 20]
    assert (run / "best_model.zip").is_file()  # the budget's, not validation's (which runs, and saves none)
    monkeypatch.setattr(EnergyBudgetCallback, "resumed", True, raising=False)
    training.resume(run)
    after = read_yaml(run / EnergyBudgetCallback.FILE)["probes"]
    assert [row["episodes"] for row in after] == [0, 10, 20, 30]  # from the checkpoint at 10: its probes, then on
    assert after[:2] == before[:2]
    assert after[2]["timesteps"] == before[2]["timesteps"]
