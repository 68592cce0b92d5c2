"""scripts/rl_sweep.py: every variant is a valid preset with overrides, merged entry by entry as its comment says."""

import importlib.util
from pathlib import Path

import pytest

from sb3_mat.envs import make_vec_env, scenario_config
from sb3_mat.presets import get_preset, preset


@pytest.fixture(scope="module")
def rl_sweep():
    path = Path(__file__).resolve().parents[1] / "scripts" / "rl_sweep.py"
    spec = importlib.util.spec_from_file_location("rl_sweep", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_overrides_merge_the_mappings_entry_by_entry(rl_sweep):
    base = preset("rl")
    name, overrides = rl_sweep.overrides_of("rl-shared-critic-fe4")
    assert name == "rl"
    # the two new entries are added, and every other entry of the preset's mappings is kept as it was
    assert overrides["policy_kwargs"] == {**base["policy_kwargs"], "share_critic": True}
    assert overrides["env_kwargs"] == {**base["env_kwargs"], "fairness_exponent": 4.0}
    # an entry set to None removes it (variant E drops the critics' layer norm and the time feature)
    _, e = rl_sweep.overrides_of("E")
    assert "critic_layer_norm" not in e["policy_kwargs"] and "obs_time" not in e["env_kwargs"]
    assert e["gamma"] == 0.95 and set(e["policy_kwargs"]) == set(preset("rl-plain")["policy_kwargs"]) - {"critic_layer_norm"}
    # a variant that changes neither mapping leaves them to the preset
    assert set(rl_sweep.overrides_of("rl-search")[1]) == {"action_search", "action_search_sigma"}


def test_every_variant_builds_its_model(rl_sweep):
    for variant in rl_sweep.VARIANTS:
        name, overrides = rl_sweep.overrides_of(variant)
        spec = get_preset(name).with_overrides(overrides)
        ues = max(30, spec.env_kwargs.get("obs_nearest_ues", 0))  # a view of K UE tokens needs N >= K
        config = scenario_config("UavMec-M2-v0", num_ues=ues, **dict(spec.env_kwargs))
        env = make_vec_env(1, seed=0, config=config)
        model = spec.algorithm("MlpPolicy", env, **spec.mat_kwargs(config))
        policy_kwargs = spec.mat.get("policy_kwargs", {})
        assert model.policy.share_critic == bool(policy_kwargs.get("share_critic", False)), variant
        assert (model.policy.set_encoder is not None) == ("set_encoder" in policy_kwargs), variant
        assert (model.policy.critic_reach is not None) == ("critic_reach" in policy_kwargs), variant
        env.close()
