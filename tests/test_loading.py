"""Loading checkpoints never runs code from them unless asked to (sb3_mat.loading)."""

import base64
import contextlib
import json
import zipfile

import cloudpickle
import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.loading import UnsafeCheckpoint, load_mat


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

    from sb3_mat.cli import app
    from sb3_mat.envs.config import MecConfig
    from sb3_mat.zoo import save_env_config

    _, _, path = saved
    run = tmp_path / "logs" / "mat" / "UavMec-M2-v0_1"
    (run / "UavMec-M2-v0").mkdir(parents=True)
    save_env_config(run, "UavMec-M2-v0", MecConfig(num_uavs=2, num_ues=5))
    marker = tmp_path / "ran"
    crafted(path, run / "UavMec-M2-v0.zip", "train_freq_evil", marker)
    result = CliRunner().invoke(app, ["evaluate", "-f", str(tmp_path / "logs"), "--env", "UavMec-M2-v0", "--episodes", "1"])
    assert result.exit_code == 2 and "does not rebuild" in result.output and "Traceback" not in result.output
    assert not marker.exists()
