"""Loading checkpoints never runs code from them unless asked to (sb3_mat.mat.loading)."""

import base64
import contextlib
import json
import zipfile

import cloudpickle
import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.mat.loading import UnsafeCheckpoint, load_mat


class Payload:
    """Unpickling this creates the marker file: the stand-in for arbitrary code."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def crafted(source, target, key, marker):
    """A copy of the zip ``source`` whose ``data`` entry ``key`` is the payload, pickled as SB3 pickles objects."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            content = zin.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                blob = base64.b64encode(cloudpickle.dumps(Payload(marker))).decode()
                data[key] = {":type:": "<class 'type'>", ":serialized:": blob}
                content = json.dumps(data).encode()
            zout.writestr(item, content)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=5)
    model = MAT("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, learning_starts=10, batch_size=8, seed=0)
    model.learn(100)
    path = tmp_path_factory.mktemp("ckpt") / "model.zip"
    model.save(path)
    return env, model, path


def test_safe_load_predicts_as_sb3_load(saved):
    env, model, path = saved
    obs = env.reset()
    safe = load_mat(path, env)
    np.testing.assert_array_equal(safe.predict(obs)[0], model.predict(obs)[0])
    np.testing.assert_array_equal(safe.predict(obs)[0], MAT.load(path, env=env).predict(obs)[0])
    assert safe.num_timesteps == model.num_timesteps and safe.exploration_sigma == model.noise_sigma


@pytest.mark.parametrize("key", ["policy_class", "lr_schedule", "observation_space", "something_new"])
def test_a_crafted_payload_does_not_run(saved, tmp_path, key):
    env, _, path = saved
    marker = tmp_path / "ran"
    bad = tmp_path / "bad.zip"
    crafted(path, bad, key, marker)
    if key == "something_new":  # a pickled entry the loader does not know is refused, not unpickled
        with pytest.raises(UnsafeCheckpoint, match=r"'something_new' entry is a pickled object.*trusted=True"):
            load_mat(bad, env)
    else:
        load_mat(bad, env)  # rebuilt from the plain entries: the pickle is never read
    assert not marker.exists()
    with contextlib.suppress(Exception):  # SB3's full load does run it (and may then fail on what it got)
        MAT.load(bad, env=env)
    assert marker.exists()


def test_not_a_checkpoint_is_one_clear_error(tmp_path):
    env = make_vec_env(1, seed=0, num_uavs=2, num_ues=5)
    (tmp_path / "junk.zip").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(UnsafeCheckpoint, match="is not an SB3 checkpoint"):
        load_mat(tmp_path / "junk.zip", env)


def test_cli_evaluate_refuses_a_crafted_file(saved, tmp_path):
    """sb3-mat evaluate loads safely by default: a payload in a run folder's model does not run."""
    from typer.testing import CliRunner

    from sb3_mat.envs.config import MecConfig
    from sb3_mat.zoo.cli import app
    from sb3_mat.zoo.runs import save_env_config

    _, _, path = saved
    run = tmp_path / "logs" / "mat" / "UavMec-M2-v0_1"
    (run / "UavMec-M2-v0").mkdir(parents=True)
    save_env_config(run, "UavMec-M2-v0", MecConfig(num_uavs=2, num_ues=5))
    marker = tmp_path / "ran"
    crafted(path, run / "UavMec-M2-v0.zip", "train_freq_evil", marker)
    result = CliRunner().invoke(app, ["evaluate", "-f", str(tmp_path / "logs"), "--env", "UavMec-M2-v0", "--episodes", "1"])
    assert result.exit_code == 2 and "does not rebuild" in result.output and "Traceback" not in result.output
    assert not marker.exists()


def test_a_truncated_checkpoint_is_one_clear_error(saved, tmp_path):
    env, _, path = saved
    raw = path.read_bytes()
    (tmp_path / "cut.zip").write_bytes(raw[: len(raw) // 2])  # a save killed half way (before saves were atomic)
    with pytest.raises(UnsafeCheckpoint, match=r"cut.zip is not an SB3 checkpoint.*truncated or not a zip") as err:
        load_mat(tmp_path / "cut.zip", env)
    assert "\n" not in str(err.value)


def test_nan_weights_are_refused_on_load(saved, tmp_path):
    import torch as th

    from sb3_mat.mat.loading import CorruptCheckpoint

    env, _model, _ = saved
    broken = MAT("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, seed=0)
    with th.no_grad():
        broken.policy.actor.state_dict()[next(iter(broken.policy.actor.state_dict()))].fill_(float("nan"))
    broken.save(tmp_path / "nan.zip")
    for trusted in (False, True):
        with pytest.raises(CorruptCheckpoint, match=r"nan.zip: its weights 'actor\..*' hold NaN or inf"):
            load_mat(tmp_path / "nan.zip", env, trusted=trusted)


def test_replay_buffer_round_trip_without_pickle(saved, tmp_path):
    env, model, _ = saved
    model.save_replay_buffer(tmp_path / "buffer")  # the .npz suffix is added
    assert (tmp_path / "buffer.npz").is_file()
    with np.load(tmp_path / "buffer.npz", allow_pickle=False) as arrays:  # plain arrays: nothing to unpickle
        assert arrays["observations"].shape[0] == model.replay_buffer.pos
    other = MAT("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, learning_starts=10, batch_size=8, seed=1)
    other.load_replay_buffer(tmp_path / "buffer.npz")
    a, b = model.replay_buffer, other.replay_buffer
    assert (b.pos, b.full) == (a.pos, a.full)
    for name in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    np.testing.assert_array_equal(b.trees.tree, a.trees.tree)  # the priorities too
    np.testing.assert_array_equal(b.max_priority, a.max_priority)


def test_replay_buffer_of_another_model_is_refused(saved, tmp_path):
    _env, model, _ = saved
    model.save_replay_buffer(tmp_path / "buffer.npz")
    three = MAT("MlpPolicy", make_vec_env(1, seed=0, num_uavs=3, num_ues=5), policy_kwargs={"net_arch": [8]})
    with pytest.raises(ValueError, match=r"buffer.npz: the replay buffer does not fit this model: it has num_agents 2 \(this"):
        three.load_replay_buffer(tmp_path / "buffer.npz")
    model.save_replay_buffer(tmp_path / "buffer.pkl")  # SB3's pickle
    with pytest.raises(ValueError, match=r"buffer.pkl is a pickle, which runs code when loaded: allowed an .npz"):
        three.load_replay_buffer(tmp_path / "buffer.pkl")
    with pytest.raises(ValueError, match=r"holds a replay buffer of \(agents, observation size, copies\) \(2,"):
        three.load_replay_buffer(tmp_path / "buffer.pkl", trusted=True)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match=r"junk.npz is not a replay buffer saved by MAT.save_replay_buffer"):
        three.load_replay_buffer(tmp_path / "junk.npz")


# What mutation testing (docs/mutation.md) found unchecked in the loading path.


def with_data(source, target, change):
    """A copy of the zip ``source`` whose ``data`` mapping is replaced by ``change(data)``."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            content = zin.read(item.filename)
            if item.filename == "data":
                content = json.dumps(change(json.loads(content))).encode()
            zout.writestr(item, content)
    return target


def test_register_policy_takes_matpolicy_subclasses_only():
    from sb3_mat.mat.loading import POLICIES, register_policy
    from sb3_mat.policies.mat_policy import MATPolicy

    for bad in (int, "MATPolicy"):
        with pytest.raises(ValueError, match=rf"^register_policy\({bad!r}\) is invalid: allowed a MATPolicy subclass$"):
            register_policy(bad)

    class TestedPolicy(MATPolicy):
        pass

    assert register_policy(TestedPolicy) is TestedPolicy
    key = f"{__name__}.test_register_policy_takes_matpolicy_subclasses_only.<locals>.TestedPolicy"
    assert POLICIES.pop(key) is TestedPolicy
    assert MAT.policy_aliases.pop("TestedPolicy") is TestedPolicy  # MAT("TestedPolicy", env) names it


def test_an_unregistered_policy_name_is_named_and_cut_short(saved, tmp_path):
    env, _, path = saved
    name = "x" * 100
    bad = with_data(path, tmp_path / "bad.zip", lambda data: {**data, "policy_name": name})
    with pytest.raises(UnsafeCheckpoint, match=r"its policy_name 'x{80}' is not a registered policy: allowed \[") as err:
        load_mat(bad, env)
    assert "'sb3_mat.policies.mat_policy.MATPolicy'" in str(err.value)
    assert str(err.value).endswith(
        "(import the module that defines it first, as sb3_mat.uav.policy, which calls "
        "sb3_mat.mat.loading.register_policy); load it with trusted=True only if you trust the file"
    )


@pytest.mark.parametrize("key", ["waypoint_reach", "critic_reach", "action_encoding", "waypoint_relative"])
def test_a_checkpoint_from_before_policy_name_is_read_by_its_kwargs(key):
    """Checkpoints saved before ``policy_name`` was recorded name the UAV policy when their kwargs hold one of its
    keys, MATPolicy otherwise (and a saved policy_name wins)."""
    from sb3_mat.mat.loading import _legacy_policy_name, _policy_class
    from sb3_mat.policies.mat_policy import MATPolicy
    from sb3_mat.uav.policy import UavPolicy

    assert _legacy_policy_name({"policy_kwargs": {key: 1, "net_arch": [8]}}) == "sb3_mat.uav.policy.UavPolicy"
    assert _policy_class({"policy_kwargs": {key: 1}}, None) is UavPolicy
    assert _policy_class({"policy_kwargs": {"net_arch": [8]}}, None) is MATPolicy
    assert _policy_class({"policy_kwargs": None}, None) is MATPolicy
    named = {"policy_name": "sb3_mat.policies.mat_policy.MATPolicy", "policy_kwargs": {key: 1}}
    assert _policy_class(named, None) is MATPolicy


def test_a_data_entry_that_is_not_a_mapping_is_named(saved, tmp_path):
    env, _, path = saved
    bad = with_data(path, tmp_path / "bad.zip", lambda data: [1, 2])
    with pytest.raises(UnsafeCheckpoint, match=r"bad\.zip is not an SB3 checkpoint: its 'data' entry is not a mapping$"):
        load_mat(bad, env)


def test_trusted_loading_is_sb3s_own_and_keeps_the_env(saved, monkeypatch):
    """``trusted=True`` hands the path, the env and the device to MAT.load; the safe path passes the env and device
    too, with its rebuilt objects."""
    env, _, path = saved
    calls = []
    real = MAT.load.__func__

    def spy(cls, *args, **kwargs):
        calls.append(kwargs)
        return real(cls, *args, **kwargs)

    monkeypatch.setattr(MAT, "load", classmethod(spy))
    load_mat(path, env, device="cpu", trusted=True)
    load_mat(path, env, device="cpu")
    assert calls[0] == {"env": env, "device": "cpu"}
    assert calls[1]["env"] is env and calls[1]["device"] == "cpu" and "policy_class" in calls[1]["custom_objects"]


def test_an_unknown_pickled_entry_says_how_to_load_it_anyway(saved, tmp_path):
    env, _, path = saved
    crafted(path, tmp_path / "bad.zip", "something_new", tmp_path / "marker")
    with pytest.raises(UnsafeCheckpoint) as err:
        load_mat(tmp_path / "bad.zip", env)
    assert str(err.value).endswith(
        "bad.zip: its 'something_new' entry is a pickled object that sb3_mat does not rebuild; load it with "
        "trusted=True (sb3-mat --trusted) only if you trust the file"
    )


def test_the_data_cap_allows_its_own_size(saved, tmp_path, monkeypatch):
    from sb3_mat.mat import loading

    env, _, path = saved
    with zipfile.ZipFile(path) as archive:
        size = archive.getinfo("data").file_size
    monkeypatch.setattr(loading, "MAX_DATA_BYTES", size)
    load_mat(path, env)  # exactly at the cap: allowed
    monkeypatch.setattr(loading, "MAX_DATA_BYTES", size - 1)
    with pytest.raises(UnsafeCheckpoint, match=rf"its 'data' entry is over {size - 1} bytes"):
        load_mat(path, env)


@pytest.mark.parametrize("value", [True, "1e-3", None])
def test_a_schedule_that_is_not_a_number_is_refused(value):
    from sb3_mat.mat.loading import _schedule

    with pytest.raises(UnsafeCheckpoint, match=r"^its learning_rate is not a number \(a pickled schedule\)$"):
        _schedule({"learning_rate": value}, "learning_rate")
    assert _schedule({"learning_rate": 3}, "learning_rate")(0.5) == 3.0 and _schedule({"x": 2e-4}, "x")(1.0) == 2e-4
