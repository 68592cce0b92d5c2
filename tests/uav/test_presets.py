"""Presets: one RL recipe (``mat``) for every scenario, what it derives from the scenario (by hand), the paper's
hyperparameters as its Section IV and Table III give them, and the registered scenario ids."""

import math

import gymnasium
import pytest

from sb3_mat.envs import MecConfig, make_vec_env, scenario_config
from sb3_mat.mat import MAT
from sb3_mat.uav.imitation import MATfD
from sb3_mat.uav.policy import UavPolicy
from sb3_mat.uav.presets import DEFAULT_PRESET, PAPER_EPISODES, Preset, derived, get_preset, preset, presets, total_timesteps


def test_the_presets_are_few_and_mat_is_the_default():
    assert DEFAULT_PRESET == "mat"
    assert list(presets()) == ["mat", "mat-any", "fast", "paper", "demo"]
    mat = get_preset("mat")
    assert mat.demonstrations is None and "demo_coef" not in mat.mat and mat.algorithm is MAT  # RL alone
    assert get_preset("demo").algorithm is MATfD
    for name, spec in presets().items():
        assert spec.help, name


def test_derived_by_hand():
    """K = round(N pi (d^max + R^max)^2 / L^2) in [1, N]; reach d^max / L."""
    paper = MecConfig(num_uavs=3)  # N = 50, L = 100 m, d^max = R^max = 20 m
    assert derived(paper) == {"obs_nearest_ues": 25, "waypoint_reach": 0.2, "action_encoding": "polar"}  # 25.13
    wide = MecConfig(num_uavs=5, num_ues=80, side_length=150.0)  # 80 pi 1600 / 22500 = 17.87
    assert derived(wide)["obs_nearest_ues"] == 18 and math.isclose(derived(wide)["waypoint_reach"], 20 / 150)
    dense = MecConfig(num_uavs=2, num_ues=10, side_length=30.0)  # 10 pi 1600 / 900 = 55.9, capped at N
    assert derived(dense)["obs_nearest_ues"] == 10
    sparse = MecConfig(num_uavs=2, num_ues=1, side_length=1000.0, max_flight=5.0, coverage_radius=5.0)
    assert derived(sparse)["obs_nearest_ues"] == 1  # at least one token


def test_mat_is_one_recipe_whose_only_scenario_settings_are_derived():
    """Two scenarios get the same hyperparameters; only what derived() gives differs."""
    spec = get_preset("mat")
    small, wide = MecConfig(num_uavs=3), MecConfig(num_uavs=5, num_ues=80, side_length=150.0)
    a, b = spec.mat_kwargs(spec.scenario(small)), spec.mat_kwargs(spec.scenario(wide))
    pa, pb = a.pop("policy_kwargs"), b.pop("policy_kwargs")
    assert a == b
    assert math.isclose(pa.pop("waypoint_reach"), 0.2) and math.isclose(pb.pop("waypoint_reach"), 20 / 150)
    # the UE tokens' columns follow K and the observation's layout, nothing else
    assert len(pa.pop("set_encoder")["tokens"]) == 25 and len(pb.pop("set_encoder")["tokens"]) == 18
    assert len(pa.pop("critic_reach")["offsets"]) == 25 and len(pb.pop("critic_reach")["offsets"]) == 18
    assert pa == pb
    assert spec.scenario(small).obs_nearest_ues == 25 and spec.scenario(wide).obs_nearest_ues == 18
    assert spec.scenario(small).replace(obs_nearest_ues=0) == small.replace(**spec.env_kwargs)  # the view, and K


def test_presets_build_models_that_act():
    config = MecConfig(num_uavs=2, num_ues=6)
    for name in ("mat", "mat-any", "fast", "paper", "demo"):
        spec = get_preset(name)
        scenario = spec.scenario(config)
        env = make_vec_env(1, seed=0, config=scenario)
        model = spec.algorithm(spec.policy, env, **spec.mat_kwargs(scenario))
        assert isinstance(model.policy, UavPolicy)
        actions, _ = model.predict(env.reset(), deterministic=True)
        assert actions.shape == (2, 2) and abs(actions).max() <= 1.0
    with pytest.raises(ValueError, match="preset='huge' is unknown"):
        preset("huge")


def test_paper_preset_matches_the_paper():
    kw = get_preset("paper").mat_kwargs(MecConfig(num_uavs=3))
    assert kw["policy_kwargs"]["net_arch"] == [400, 300, 200, 200]
    assert (kw["actor_learning_rate"], kw["learning_rate"]) == (3e-5, 1e-4)
    assert (kw["gamma"], kw["batch_size"], kw["tau"], kw["buffer_size"]) == (0.95, 256, 0.01, 100_000)
    assert kw["replay_buffer_kwargs"] == {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3}
    assert (kw["noise_sigma"], kw["noise_decay"]) == (1.0, 0.9995)
    assert PAPER_EPISODES == 3000
    assert total_timesteps(3000, 3) == 3000 * 20 * 3


def test_a_preset_is_typed_and_its_overrides_are_checked():
    mat = get_preset("mat")
    assert isinstance(mat, Preset) and mat.num_envs == 4 and mat.waypoint
    assert Preset.from_dict("mat", mat.to_dict()) == mat  # the flat form round-trips
    changed = mat.with_overrides({"num_envs": 2, "batch_size": 64, "policy_kwargs": {"n_critics": 1}})
    assert (changed.num_envs, changed.mat["batch_size"]) == (2, 64)
    assert changed.mat["policy_kwargs"]["n_critics"] == 1 and changed.mat["policy_kwargs"]["share_actor"]  # merged
    assert mat.num_envs == 4 and mat.mat["batch_size"] == 128  # the registry's preset is untouched
    with pytest.raises(ValueError, match=r"preset 'mat': num_envs=0 is invalid: allowed an integer >= 1"):
        mat.with_overrides({"num_envs": 0})
    with pytest.raises(ValueError, match=r"preset 'x' has no num_envs"):
        Preset.from_dict("x", {"batch_size": 3})
    with pytest.raises(ValueError, match=r"waypoint_reach=0.3 does not fit the scenario: allowed d\^max / L = 0.2"):
        mat.with_overrides({"policy_kwargs": {"waypoint_reach": 0.3}}).mat_kwargs(MecConfig(num_uavs=3))


def test_the_policy_writes_moves_in_the_envs_encoding():
    spec = get_preset("mat")
    cartesian = spec.scenario(MecConfig(num_uavs=3))
    assert cartesian.action_encoding == "cartesian"
    assert spec.mat_kwargs(cartesian)["policy_kwargs"]["action_encoding"] == "cartesian"
    with pytest.raises(ValueError, match=r"action_encoding='polar' does not fit the scenario: allowed 'cartesian'"):
        spec.with_overrides({"policy_kwargs": {"action_encoding": "polar"}}).mat_kwargs(cartesian)


def test_scenario_ids():
    assert scenario_config("UavMec-M4-v0").num_uavs == 4
    env = gymnasium.make("UavMec-M3-v0")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (3 * 57,)
    _, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert isinstance(reward, float) and not terminated and not truncated and "fairness_ue" in info
    with pytest.raises(ValueError, match="env id 'UavMec-v9' is unknown"):
        scenario_config("UavMec-v9")
