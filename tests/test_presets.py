"""Presets: the paper's hyperparameters as its Section IV and Table III give them; scenario ids."""

import gymnasium
import pytest

from sb3_mat.envs import MecConfig, make_vec_env, scenario_config
from sb3_mat.imitation import MATfD
from sb3_mat.presets import DEFAULT_PRESET, PAPER_EPISODES, Preset, get_preset, paper_kwargs, preset, total_timesteps


def test_paper_preset_matches_the_paper():
    kw = paper_kwargs()
    assert kw["policy_kwargs"]["net_arch"] == [400, 300, 200, 200]
    assert (kw["actor_learning_rate"], kw["learning_rate"]) == (3e-5, 1e-4)
    assert (kw["gamma"], kw["batch_size"], kw["tau"], kw["buffer_size"]) == (0.95, 256, 0.01, 100_000)
    assert kw["replay_buffer_kwargs"] == {"alpha": 0.6, "beta": 0.4, "epsilon": 1e-3}
    assert (kw["noise_sigma"], kw["noise_decay"]) == (1.0, 0.9995)
    assert PAPER_EPISODES == 3000
    assert total_timesteps(3000, 3) == 3000 * 20 * 3


def test_presets_build_models():
    env = make_vec_env(1, num_uavs=2, num_ues=5)
    for name in ("paper", "fast", "demo", "robust", "waypoint", "energy"):
        spec = get_preset(name)
        model = spec.algorithm("MlpPolicy", env, **spec.mat_kwargs(MecConfig(num_uavs=2, num_ues=5)))
        assert isinstance(model, MATfD) == (spec.demonstrations is not None)
        assert model.policy.actor.mlp.weights[0].shape[0] == 2
    with pytest.raises(ValueError, match="preset='huge'"):
        preset("huge")


def test_demo_preset_is_fast_with_demonstrations():
    fast, demo = preset("fast"), preset("demo")
    assert demo["demonstrations"]["planner"] == "ROLLOUT" and demo["demo_coef"] > 0
    assert demo["policy_kwargs"] == fast["policy_kwargs"] and demo["num_envs"] == fast["num_envs"]
    # 4 copies x (5 clean + 15 noisy + 15 DAgger rounds x 10) = 680 demonstration episodes
    spec = demo["demonstrations"]
    episodes = spec["clean_episodes"] + spec["noisy_episodes"] + spec["dagger_rounds"] * spec["dagger_episodes"]
    assert demo["num_envs"] * episodes == 680
    assert demo["learning_starts"] == 0 and spec["select_episodes"] > 0  # RL from the kept stage at once


def test_robust_preset_is_demo_with_a_noise_aware_teacher():
    demo, robust = preset("demo"), preset("robust")
    spec = robust["demonstrations"].pop("planner_kwargs")
    assert spec == {"position_noise": 1.5} and robust == demo


def test_waypoint_presets_are_robust_with_waypoint_actors():
    robust, waypoint, energy = preset("robust"), preset("waypoint"), preset("energy")
    assert DEFAULT_PRESET == "waypoint"
    assert waypoint["policy_kwargs"] == robust["policy_kwargs"] and waypoint["waypoint"]  # the head's geometry: the env's
    policy = get_preset("waypoint").mat_kwargs(MecConfig(num_uavs=3))["policy_kwargs"]
    assert (policy["waypoint_reach"], policy["action_encoding"]) == (0.2, "polar")  # d^max / L = 20 / 100
    wide = get_preset("waypoint").mat_kwargs(MecConfig(num_uavs=3, side_length=200.0))["policy_kwargs"]
    assert wide["waypoint_reach"] == 0.1  # 20 m of 200 m: taken from the scenario, not written in the preset
    assert waypoint["demo_loss"] == "move" and waypoint["demonstrations"]["dagger_rounds"] == 8
    assert waypoint["demonstrations"]["planner_kwargs"] == {"position_noise": 0.5}
    teacher = energy["demonstrations"].pop("planner_kwargs")
    assert teacher == {"position_noise": 0.5, "fairness_weight": 3.0, "energy_weight": 4.0, "rings": 6, "directions": 36}
    waypoint["demonstrations"].pop("planner_kwargs")
    assert energy == waypoint
    own = ("demo_loss", "policy_kwargs", "demonstrations", "waypoint")
    rest = {k: v for k, v in robust.items() if k not in own}
    assert {k: v for k, v in preset("waypoint").items() if k not in own} == rest  # the rest as robust


def test_scenario_ids():
    assert scenario_config("UavMec-M4-v0").num_uavs == 4
    env = gymnasium.make("UavMec-M3-v0")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (3 * 57,)
    _, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert isinstance(reward, float) and not terminated and not truncated and "fairness_ue" in info
    with pytest.raises(ValueError, match="env id 'UavMec-v9' is unknown"):
        scenario_config("UavMec-v9")


def test_rl_preset_has_no_demonstrations_and_the_learner_options():
    rl = preset("rl")
    assert "demonstrations" not in rl and rl.get("demo_coef", 0.0) == 0.0
    view = {"obs_coverage": True, "obs_time": True, "action_encoding": "cartesian"}
    assert rl["env_kwargs"] == {**view, "fairness_exponent": 2.0}
    plain = preset("rl-plain")  # rl before reward centering and the fairness exponent
    assert plain["env_kwargs"] == view and plain.get("reward_centering", 0.0) == 0.0
    assert {k: v for k, v in rl.items() if k not in ("env_kwargs", "reward_centering")} == {
        k: v for k, v in plain.items() if k != "env_kwargs"
    }
    spec = get_preset("rl")
    config = scenario_config("UavMec-M3-v0", **spec.env_kwargs)
    policy = spec.mat_kwargs(config)["policy_kwargs"]
    assert policy["action_encoding"] == "cartesian" and policy["waypoint_reach"] == 0.2 and policy["waypoint_relative"]
    assert policy["share_actor"] and policy["n_critics"] == 2 and policy["critic_layer_norm"]
    assert (rl["noise_decay_unit"], rl["noise_min_sigma"]) == ("episode", 0.05)
    env = make_vec_env(spec.num_envs, seed=0, config=config)
    model = spec.algorithm("MlpPolicy", env, **spec.mat_kwargs(config))
    assert model.exploration_sigma == 0.3 and model.policy.actor.shared
    assert model.reward_centering == 1e-3 and config.fairness_exponent == 2.0


def test_rl_any_preset_is_rl_with_an_observation_of_any_n():
    rl, rl_any = preset("rl-plain"), preset("rl-any")  # the rl learner as rl-any was trained and measured
    assert rl_any["env_kwargs"] == {**rl["env_kwargs"], "obs_served": False}
    assert rl["gamma"] == 0.99 and rl_any["gamma"] == 0.95  # rl-any as it was trained and measured
    same = {"env_kwargs", "gamma"}
    assert {k: v for k, v in rl_any.items() if k not in same} == {k: v for k, v in rl.items() if k not in same}
    spec = get_preset("rl-any")
    sizes = {
        n: make_vec_env(
            1, seed=0, config=scenario_config("UavMec-M3-random-v0", num_ues=n, **spec.env_kwargs)
        ).observation_space.shape
        for n in (25, 50)
    }
    assert sizes[25] == sizes[50]


def test_a_preset_is_typed_and_its_overrides_are_checked():
    rl = get_preset("rl")
    assert isinstance(rl, Preset) and rl.num_envs == 4 and rl.waypoint and rl.demonstrations is None
    assert Preset.from_dict("rl", rl.to_dict()) == rl  # the flat form round-trips
    changed = rl.with_overrides({"num_envs": 2, "batch_size": 64, "waypoint": False})
    assert (changed.num_envs, changed.mat["batch_size"], changed.waypoint) == (2, 64, False)
    assert rl.num_envs == 4 and rl.mat["batch_size"] == 128  # the registry's preset is untouched
    with pytest.raises(ValueError, match=r"preset 'rl': num_envs=0 is invalid: allowed an integer >= 1"):
        rl.with_overrides({"num_envs": 0})
    with pytest.raises(ValueError, match=r"preset 'x' has no num_envs"):
        Preset.from_dict("x", {"batch_size": 3})
    with pytest.raises(ValueError, match=r"waypoint_reach=0.3 does not fit the scenario: allowed d\^max / L = 0.2"):
        rl.with_overrides({"policy_kwargs": {"waypoint_reach": 0.3}}).mat_kwargs(MecConfig(num_uavs=3))


def test_the_policy_writes_moves_in_the_envs_encoding():
    """The critics' reach decodes the joint action in the policy's action_encoding: a preset without a waypoint head
    on a scenario that writes moves as (dx, dy) must not fall back to the policy's polar default."""
    spec = get_preset("rl-reach").with_overrides({"waypoint": False})
    cartesian = MecConfig(num_uavs=3, obs_nearest_ues=4, action_encoding="cartesian")
    assert spec.mat_kwargs(cartesian)["policy_kwargs"]["action_encoding"] == "cartesian"
    model = spec.algorithm("MlpPolicy", make_vec_env(1, seed=0, config=cartesian), **spec.mat_kwargs(cartesian))
    assert model.policy.critic.action_encoding == "cartesian"
    polar = MecConfig(num_uavs=3, obs_nearest_ues=4)
    assert spec.mat_kwargs(polar)["policy_kwargs"]["action_encoding"] == "polar"
    with pytest.raises(ValueError, match=r"action_encoding='polar' does not fit the scenario: allowed 'cartesian'"):
        spec.with_overrides({"policy_kwargs": {"action_encoding": "polar"}}).mat_kwargs(cartesian)


def test_demo_any_preset_is_rl_any_taught_by_greedy_per_layout():
    rl_any, demo_any = preset("rl-any"), preset("demo-any")
    assert demo_any["env_kwargs"] == rl_any["env_kwargs"] and demo_any["policy_kwargs"] == rl_any["policy_kwargs"]
    assert demo_any["demonstrations"]["planner"] == "GREEDY" and demo_any["demo_loss"] == "move"
    assert demo_any["gamma"] == 0.99 and demo_any["demo_coef"] > 0 and demo_any["learning_starts"] == 0
    spec = get_preset("demo-any")
    assert spec.algorithm is MATfD and spec.waypoint
    # 4 copies x (10 clean + 30 noisy + 8 DAgger rounds x 10) = 480 demonstration episodes, 3000 + 8 x 1000 updates
    assert "480 more episodes" in spec.cost(400) and "11000 cloning updates" in spec.cost(400)


def test_demo_any_reach_preset_is_rl_any_reach_taught_as_demo_any():
    rl_any_reach, demo_any, demo_reach = preset("rl-any-reach"), preset("demo-any"), preset("demo-any-reach")
    view = {"env_kwargs", "policy_kwargs"}
    assert {k: demo_reach[k] for k in view} == {k: rl_any_reach[k] for k in view}  # the view, actors and critics
    recipe = {k: v for k, v in demo_any.items() if k not in view}
    assert {k: demo_reach[k] for k in recipe} == recipe  # GREEDY per layout, DAgger, the cloning term
    assert demo_reach["reward_centering"] == rl_any_reach["reward_centering"]  # what demo-any lacks stays
    spec = get_preset("demo-any-reach")
    assert spec.algorithm is MATfD and spec.waypoint and "480 more episodes" in spec.cost(400)


def test_rl_episode_presets_are_the_measured_variants():
    """The presets are rl_sweep's rl-reach-episode-e2, -e3 and -e4, as they were trained and measured."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
    from rl_sweep import overrides_of

    for name, variant in (
        ("rl-episode", "rl-reach-episode-e2"),
        ("rl-episode-e3", "rl-reach-episode-e3"),
        ("rl-episode-energy", "rl-reach-episode-e4"),
        ("rl-episode-energy-pn", "rl-reach-episode-e4-g2-pn"),
        ("rl-episode-energy-avg", "rl-reach-episode-e4-g2-pn-fs4-k295-avg"),
        ("rl-any-episode", "rl-any-reach-episode-e3-g2-pn"),
        ("rl-any-episode-n8", "rl-any-reach-episode-e3-g2-pn-n8"),
    ):
        base, changes = overrides_of(variant)
        assert preset(name) == {**preset(base), **changes}
    episode = preset("rl-episode")["env_kwargs"]
    assert (episode["reward_horizon"], episode["fairness_exponent"], episode["reward_energy_exponent"]) == ("episode", 4, 2)
    assert get_preset("rl-episode").demonstrations is None and get_preset("rl-episode-energy").algorithm is not MATfD
