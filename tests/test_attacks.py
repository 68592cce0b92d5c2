"""Crafted files and values against the loading paths (issue 46's attack suite, small enough for the suite): each is
refused with one line, before it costs memory, and nothing from a file runs as code."""

import time
import zipfile

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.common import files
from sb3_mat.envs import make_vec_env
from sb3_mat.envs.config import MecConfig
from sb3_mat.mat import loading
from sb3_mat.mat.loading import load_mat
from sb3_mat.zoo.runs import read_yaml

ENV = {"num_uavs": 2, "num_ues": 5}


def one_line(err):
    text = str(err.value)
    assert "\n" not in text and len(text) < 400, text
    return text


@pytest.fixture
def model(tmp_path):
    env = make_vec_env(1, seed=0, **ENV)
    model = MAT("MlpPolicy", env, seed=0, learning_starts=0, batch_size=4, buffer_size=64, policy_kwargs={"net_arch": [8]})
    model.learn(40)
    return model


def test_a_deflate_bomb_member_is_refused_before_it_is_inflated(model, tmp_path, monkeypatch):
    path = tmp_path / "bomb.zip"
    model.save(path)
    with zipfile.ZipFile(path, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("padding", b"\0" * (8 << 20))  # 8 MiB of zeros: about 8 kB on disk
    assert path.stat().st_size < 1 << 20
    monkeypatch.setattr(files, "MAX_INFLATED_BYTES", 4 << 20)
    with pytest.raises(ValueError, match=r"inflates to \d+ bytes: allowed at most 4194304") as err:
        load_mat(path, model.env)
    one_line(err)


def test_an_oversized_data_entry_is_refused(model, tmp_path, monkeypatch):
    path = tmp_path / "model.zip"
    model.save(path)
    monkeypatch.setattr(loading, "MAX_DATA_BYTES", 100)
    with pytest.raises(ValueError, match="its 'data' entry is over 100 bytes") as err:
        load_mat(path, model.env)
    one_line(err)


@pytest.mark.parametrize("name", ["../policy.pth", "/policy.pth", "sub\\..\\policy.pth"])
def test_a_member_named_as_a_path_outside_the_archive_is_named(model, tmp_path, name):
    """A checkpoint whose member is renamed to a path outside the archive is refused naming that entry (it was "cannot
    be loaded as a MAT model: 'policy.optimizer'")."""
    path, bad = tmp_path / "model.zip", tmp_path / "bad.zip"
    model.save(path)
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(bad, "w") as dst:
        for info in src.infolist():
            dst.writestr(name if info.filename == "policy.pth" else info.filename, src.read(info))
    with pytest.raises(ValueError, match=r"holds an entry named .*policy\.pth.*, a path outside the archive") as err:
        load_mat(bad, model.env)
    one_line(err)
    load_mat(path, model.env)  # the same members under their own names load


def replay_file(model, tmp_path, **changes):
    """The model's saved replay buffer with entries replaced (or added), as a new .npz."""
    path = tmp_path / "buffer.npz"
    model.save_replay_buffer(path)
    with np.load(path) as saved:
        state = {key: saved[key] for key in saved.files}
    state.update(changes)
    bad = tmp_path / "bad.npz"
    np.savez_compressed(bad, **state)
    return bad


def test_an_npz_bomb_is_refused_before_its_arrays_are_read(model, tmp_path):
    bad = replay_file(model, tmp_path, extra=np.zeros(16 << 20, np.uint8))  # 16 MiB, a few kB compressed
    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"holds an entry 'extra.npy': allowed only") as err:
        model.load_replay_buffer(bad)
    one_line(err)
    assert time.perf_counter() - start < 5
    oversized = replay_file(model, tmp_path, observations=np.zeros((4096, 2, 100), np.float32))
    with pytest.raises(ValueError, match=r"its entry 'observations.npy' inflates to \d+ bytes: allowed at most"):
        model.load_replay_buffer(oversized)


@pytest.mark.parametrize(
    ("entry", "value", "match"),
    [
        ("layout", np.array(3), r"layout has shape \(\)"),
        ("observations", np.zeros(()), r"observations have shape \(\)"),
        ("reward_scale", np.ones(3), "rewards are scaled by"),
        ("position", np.array([10**9, 0]), r"position 1000000000 \(full=0\) is invalid: allowed 0 <= position < 64"),
        ("position", np.array([-1, 0]), "position -1"),
        ("trees", lambda a: np.full_like(a, np.nan), "priorities hold NaN"),
        ("trees", lambda a: -a, "priorities hold NaN, inf or negative"),
        ("max_priority", np.array([np.nan, 1.0]), "max_priority"),
        ("observations", lambda a: np.full_like(a, np.nan), "observations hold NaN or inf"),
        ("observations", lambda a: a[:-1], r"observations have shape \(19, 1, 20\) \(float32\): allowed \(20, 1, 20\)"),
    ],
)
def test_a_crafted_replay_buffer_is_one_line(model, tmp_path, entry, value, match):
    path = tmp_path / "buffer.npz"
    model.save_replay_buffer(path)
    with np.load(path) as saved:
        original = saved[entry]
    if callable(value):
        value = value(original)
    bad = replay_file(model, tmp_path, **{entry: value})
    before = model.replay_buffer.observations.copy()
    with pytest.raises(ValueError, match=match) as err:
        model.load_replay_buffer(bad)
    one_line(err)
    np.testing.assert_array_equal(model.replay_buffer.observations, before)  # nothing was written


BOMB = """a: &a ["x","x","x","x","x","x","x","x","x"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
"""


@pytest.mark.parametrize("name", ["env_config.yml", "args.yml", "status.yml", "latest.yml", "config.yml"])
def test_a_yaml_alias_bomb_is_refused(tmp_path, name):
    path = tmp_path / name
    path.write_text(BOMB)  # 9^8 = 43 million strings once expanded
    with pytest.raises(ValueError, match=r"uses a YAML alias \(\*name\), which a record never needs") as err:
        read_yaml(path)
    assert str(path) in one_line(err)


def test_an_oversized_yaml_record_is_refused(tmp_path):
    path = tmp_path / "args.yml"
    path.write_text("seed: " + "1" * (files.MAX_YAML_BYTES + 10))
    with pytest.raises(ValueError, match=r"is larger than 1048576 bytes") as err:
        read_yaml(path)
    one_line(err)


def test_an_error_shows_a_cut_value():
    with pytest.raises(ValueError, match=r"MecConfig.layout_seed='xxx.*\.\.\. is invalid") as err:
        MecConfig(layout_seed="x" * 100_000)
    one_line(err)


@pytest.fixture(scope="module")
def killed_run(tmp_path_factory):
    """A run killed after its checkpoint at episode 4 of 8 (M = 2, tiny networks)."""
    from sb3_mat.zoo.checkpoints import RunCheckpointCallback
    from sb3_mat.zoo.training import train
    from tests.zoo.test_resume import EPISODES, TINY, Killed

    folder = tmp_path_factory.mktemp("killed")
    original = RunCheckpointCallback.save

    def save_then_die(self):
        result = original(self)
        if self.num_timesteps >= 160:
            raise Killed
        return result

    RunCheckpointCallback.save = save_then_die
    try:
        with pytest.raises(Killed):
            train("UavMec-M2-v0", "fast", EPISODES, 0, folder, eval_every=1, eval_episodes=1, checkpoint_every=2,
                  hyperparams=TINY)  # fmt: skip
    finally:
        RunCheckpointCallback.save = original
    return folder / "mat" / "UavMec-M2-v0_1"


@pytest.mark.parametrize(
    ("name", "field", "value", "match"),
    [
        (
            "checkpoints/latest.yml",
            "monitor_bytes",
            10**12,
            r"monitor_bytes=1000000000000 is invalid: allowed at most the monitor's",
        ),
        ("checkpoints/latest.yml", "monitor_bytes", -1, r"monitor_bytes=-1 is invalid: allowed an integer in \[0, "),
        (
            "checkpoints/latest.yml",
            "folder",
            "../../elsewhere",
            r"folder='../../elsewhere' is invalid: allowed 'step_<timesteps>'",
        ),
        ("checkpoints/latest.yml", "timesteps", 10**30, r"timesteps=1000000000000000000000000000000 is invalid"),
        ("UavMec-M2-v0/args.yml", "seed", 1e60, r"seed=1e\+60 is invalid: allowed an integer in \[0, 4294967295\]"),
        ("UavMec-M2-v0/args.yml", "checkpoint_every", -1, r"checkpoint_every=-1 is invalid"),
        ("UavMec-M2-v0/args.yml", "eval_every", [1], r"eval_every=\[1\] is invalid: allowed an integer"),
        ("UavMec-M2-v0/args.yml", "eval_every", "often", r"eval_every='often' is invalid"),
        ("UavMec-M2-v0/config.yml", "num_envs", 10**8, r"num_envs=100000000 is invalid: allowed an integer in \[1, 4096\]"),
        ("UavMec-M2-v0/config.yml", "n_timesteps", 1e30, r"n_timesteps=1e\+30 is invalid"),
        ("UavMec-M2-v0/status.yml", "status", "done", r"status='done' is invalid: allowed one of"),
    ],
)
def test_a_bad_record_field_is_one_line_naming_file_and_field(killed_run, tmp_path, name, field, value, match):
    import shutil

    from sb3_mat.zoo.runs import write_yaml
    from sb3_mat.zoo.training import resume

    run = tmp_path / killed_run.name
    shutil.copytree(killed_run, run)
    record = read_yaml(run / name)
    record[field] = value
    write_yaml(run / name, record)
    monitor = (run / "0.monitor.csv").read_bytes()
    with pytest.raises((ValueError, FileNotFoundError), match=match) as err:
        resume(run)
    assert name.rsplit("/", 1)[-1] in one_line(err)
    assert (run / "0.monitor.csv").read_bytes() == monitor  # nothing was cut or extended


def test_a_missing_record_is_one_line(killed_run, tmp_path):
    import shutil

    from sb3_mat.zoo.training import resume

    run = tmp_path / killed_run.name
    shutil.copytree(killed_run, run)
    (run / "UavMec-M2-v0" / "args.yml").unlink()
    with pytest.raises(FileNotFoundError, match=r"args.yml does not exist: the run folder is incomplete") as err:
        resume(run)
    one_line(err)


def test_one_writer_per_run_and_a_dead_writers_lock_is_taken_over(killed_run, tmp_path):
    import os
    import shutil

    from sb3_mat.zoo.runs import RunLocked, run_lock
    from sb3_mat.zoo.training import resume

    run = tmp_path / killed_run.name
    shutil.copytree(killed_run, run)
    monitor = (run / "0.monitor.csv").read_bytes()
    with run_lock(run):  # another writer holds the run (here: this process, as a second resume would find it)
        with pytest.raises(RunLocked, match=rf"is being written by process {os.getpid()} \(it holds .*\.lock\)") as err:
            resume(run)
        one_line(err)
    assert (run / "0.monitor.csv").read_bytes() == monitor  # the refused resume cut nothing back
    (run / ".lock").write_text("999999")  # left by a killed writer: the kernel released its flock
    resume(run)
    assert read_yaml(run / "UavMec-M2-v0" / "status.yml")["status"] == "finished"


def test_disk_full_is_one_line_and_the_run_says_failed(killed_run, tmp_path, monkeypatch):
    import errno
    import shutil

    from typer.testing import CliRunner

    from sb3_mat.zoo.checkpoints import RunCheckpointCallback
    from sb3_mat.zoo.cli import app

    run = tmp_path / killed_run.name
    shutil.copytree(killed_run, run)
    latest = (run / "checkpoints" / "latest.yml").read_bytes()

    def full(self):
        raise OSError(errno.ENOSPC, "No space left on device", str(run / "checkpoints" / "step_240" / "model.zip"))

    monkeypatch.setattr(RunCheckpointCallback, "save", full)
    result = CliRunner().invoke(app, ["train", "--resume", str(run)])
    assert result.exit_code == 2, result.output
    line = result.output.strip().splitlines()[-1]
    assert line.startswith("error: no space left on device while writing ") and "step_240" in line, line
    assert line.endswith(f"the last complete checkpoint is step_160 (--resume {run})"), line
    assert read_yaml(run / "UavMec-M2-v0" / "status.yml")["status"] == "failed"
    assert (run / "checkpoints" / "latest.yml").read_bytes() == latest  # the last complete checkpoint stays named
    assert not list(run.rglob("*.tmp"))


def test_a_torn_evaluations_record_is_one_line_and_orphans_are_cleaned(killed_run, tmp_path):
    import shutil

    from sb3_mat.zoo.training import resume

    run = tmp_path / killed_run.name
    shutil.copytree(killed_run, run)
    assert not list(run.rglob(".evaluations.tmp.npz"))  # the record is written beside itself, then renamed
    with np.load(run / "evaluations.npz") as record:
        assert len(record["timesteps"]) >= 5
    whole = (run / "evaluations.npz").read_bytes()
    (run / "evaluations.npz").write_bytes(whole[: len(whole) // 2])  # torn, as by a kill during a plain np.savez
    monitor = (run / "0.monitor.csv").read_bytes()
    with pytest.raises(ValueError, match=r"evaluations.npz is unreadable \(torn by a kill") as err:
        resume(run)
    one_line(err)
    assert (run / "0.monitor.csv").read_bytes() == monitor
    (run / "evaluations.npz").write_bytes(whole)
    orphans = [run / ".best_model.zip.abc123.tmp", run / "UavMec-M2-v0" / ".status.yml.x1.tmp", run / ".evaluations.tmp.npz"]
    for path in orphans:
        path.write_bytes(b"half")
    resume(run)
    assert not any(path.exists() for path in orphans)
