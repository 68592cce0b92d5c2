"""Runs that survive: periodic checkpoints with the replay buffer, resume, and the run folder's own checks."""

import numpy as np
import pytest

from sb3_mat import MAT
from sb3_mat.envs import make_vec_env
from sb3_mat.envs.config import MecConfig
from sb3_mat.uav.experiments import CheckpointMismatch, check_run, evaluate_groups
from sb3_mat.zoo.checkpoints import RunCheckpointCallback, latest_checkpoint
from sb3_mat.zoo.runs import load_env_config, read_yaml, save_env_config, write_yaml
from sb3_mat.zoo.training import resume, train

ENV = "UavMec-M2-v0"
TINY = {"num_envs": 1, "learning_starts": 40, "batch_size": 16, "buffer_size": 2000, "policy_kwargs": {"net_arch": [8]}}
EPISODES = 8  # 8 episodes of T = 20 slots, M = 2: 320 timesteps, 160 VecEnv steps


class Killed(Exception):
    """Stands in for a SIGKILL: nothing after it runs (no final save, no status update)."""


@pytest.fixture
def killed_run(tmp_path, monkeypatch):
    """A run killed right after its second checkpoint (at episode 4 of 8; checkpoints every 2 episodes)."""
    original = RunCheckpointCallback.save

    def save_then_die(self):
        folder = original(self)
        if self.num_timesteps >= 4 * 20 * 2:
            raise Killed
        return folder

    monkeypatch.setattr(RunCheckpointCallback, "save", save_then_die)
    with pytest.raises(Killed):
        train(ENV, "fast", EPISODES, 0, tmp_path, eval_every=1, eval_episodes=1, checkpoint_every=2, hyperparams=TINY)
    monkeypatch.setattr(RunCheckpointCallback, "save", original)
    return tmp_path / "mat" / f"{ENV}_1"


def test_a_killed_run_keeps_one_complete_checkpoint(killed_run):
    status = read_yaml(killed_run / ENV / "status.yml")
    assert status == {"status": "running", "timesteps": 160, "n_timesteps": 320, "checkpoint": 160}
    folder, record = latest_checkpoint(killed_run)
    assert folder.name == "step_160" and record["timesteps"] == 160
    assert [p.name for p in (killed_run / "checkpoints").glob("step_*")] == ["step_160"]  # the older one is gone
    env = make_vec_env(1, seed=0, config=load_env_config(killed_run, ENV))
    model = MAT.load(folder / "model.zip", env=env)
    model.load_replay_buffer(folder / "replay_buffer.npz")
    assert model.num_timesteps == 160 and model.replay_buffer.pos == 80  # one buffer row per VecEnv step
    assert model.actor.optimizer.state  # the optimizers' moments are in the checkpoint
    assert record["evaluations"] == 5  # t = 0 and after episodes 1, 2, 3 and 4


def test_resume_finishes_the_run_where_it_left_off(killed_run):
    resume(killed_run)
    status = read_yaml(killed_run / ENV / "status.yml")
    assert status["status"] == "finished" and status["timesteps"] == 320
    assert not (killed_run / "checkpoints").exists()  # a finished run drops its checkpoints (the buffer is large)
    rows = (killed_run / "0.monitor.csv").read_text().splitlines()
    assert rows[0].startswith("#") and rows[1].startswith("r,l,t")
    assert len(rows) - 2 == EPISODES * 2  # one row per agent per episode: none lost, none counted twice
    with np.load(killed_run / "evaluations.npz") as record:
        assert record["timesteps"].tolist() == [0, *range(40, 321, 40)]  # the schedule of an unbroken run
    model = MAT.load(killed_run / f"{ENV}.zip")
    assert model.num_timesteps == 320
    with pytest.raises(ValueError, match=r"the run is finished \(320 timesteps\): nothing to resume"):
        resume(killed_run)


def test_resume_restores_the_learner_of_the_checkpoint(tmp_path, monkeypatch):
    """What the killed learner held when it wrote its last checkpoint (captured from the live model, not from the
    files) is what the resumed one starts with: the buffer's contents and priorities, the optimizers' moments and
    counters, and torch's and numpy's random states."""
    import copy

    import torch as th

    from sb3_mat.zoo import training

    original, held = RunCheckpointCallback.save, {}

    def save_then_die(self):
        folder = original(self)
        if self.num_timesteps >= 4 * 20 * 2:
            buffer = self.model.replay_buffer
            held.update(
                obs=buffer.observations.copy(), rewards=buffer.rewards.copy(), pos=buffer.pos, trees=buffer.trees.tree.copy(),
                actor=copy.deepcopy(self.model.actor.optimizer.state_dict()),
                critic=copy.deepcopy(self.model.critic.optimizer.state_dict()),
                torch_rng=th.get_rng_state().clone(), numpy_rng=np.random.get_state()[1].copy(),
            )  # fmt: skip
            raise Killed
        return folder

    monkeypatch.setattr(RunCheckpointCallback, "save", save_then_die)
    with pytest.raises(Killed):
        train(ENV, "fast", EPISODES, 0, tmp_path, eval_every=1, eval_episodes=1, checkpoint_every=2, hyperparams=TINY)
    monkeypatch.setattr(RunCheckpointCallback, "save", original)
    th.manual_seed(12345)  # whatever ran since, the resumed run must not keep it
    np.random.seed(12345)
    started = {}

    def capture(model, *args, **kwargs):
        started.update(model=model, torch_rng=th.get_rng_state().clone(), numpy_rng=np.random.get_state()[1].copy())

    monkeypatch.setattr(training, "_learn", capture)
    resume(tmp_path / "mat" / f"{ENV}_1")
    model = started["model"]
    buffer = model.replay_buffer
    assert buffer.pos == held["pos"] == 80
    np.testing.assert_array_equal(buffer.observations, held["obs"])
    np.testing.assert_array_equal(buffer.rewards, held["rewards"])
    np.testing.assert_array_equal(buffer.trees.tree, held["trees"])
    assert not np.allclose(held["trees"][:, -buffer.trees.tree.shape[1] // 2 :][:, :80], 1.0)  # priorities were learnt
    for name in ("actor", "critic"):
        got, expected = getattr(model, name).optimizer.state_dict()["state"], held[name]["state"]
        assert got.keys() == expected.keys() and got
        for key in expected:
            for moment in ("step", "exp_avg", "exp_avg_sq"):
                th.testing.assert_close(got[key][moment], expected[key][moment], rtol=0, atol=0)
    assert th.equal(started["torch_rng"], held["torch_rng"])
    np.testing.assert_array_equal(started["numpy_rng"], held["numpy_rng"])


def test_resume_needs_a_checkpoint(tmp_path, monkeypatch):
    def interrupt(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(MAT, "learn", interrupt)
    run = train(ENV, "fast", EPISODES, 0, tmp_path, eval_every=0, checkpoint_every=0, hyperparams=TINY)
    assert read_yaml(run / ENV / "status.yml")["status"] == "interrupted"
    with pytest.raises(FileNotFoundError, match=r"has no checkpoint to resume from .*--checkpoint-every > 0"):
        resume(run)
    with pytest.raises(FileNotFoundError, match="no such run folder"):
        resume(tmp_path / "nowhere")


def test_cli_resume_and_bad_checkpoint_every(tmp_path):
    from typer.testing import CliRunner

    from sb3_mat.zoo.cli import app

    runner = CliRunner()
    result = runner.invoke(app, ["train", "--checkpoint-every", "-1", "-f", str(tmp_path)])
    assert result.exit_code == 2 and "--checkpoint-every -1 is invalid: allowed an integer >= 0" in result.output
    result = runner.invoke(app, ["train", "--resume", str(tmp_path / "mat" / "UavMec-M3-v0_7")])
    assert result.exit_code == 2 and "no such run folder" in result.output and "Traceback" not in result.output


@pytest.mark.parametrize(
    ("content", "message"),
    [("", "is empty"), ("3\n", "is a int"), ("[[a, 1]\n", r"is not valid YAML \(line 2\)"), ("- [a]\n", "is a list")],
)
def test_bad_yml_files_are_one_line_errors(tmp_path, content, message):
    run = tmp_path / "mat" / f"{ENV}_1"
    (run / ENV).mkdir(parents=True)
    (run / ENV / "env_config.yml").write_text(content)
    with pytest.raises(ValueError, match=rf"env_config.yml {message}.*allowed a mapping or a list of \[key, value\] pairs"):
        load_env_config(run, ENV)


def test_a_renamed_or_edited_run_is_named(tmp_path):
    run = tmp_path / "mat" / f"{ENV}_1"
    (run / ENV).mkdir(parents=True)
    write_yaml(run / ENV / "args.yml", {"env": "UavMec-M3-v0", "seed": 0})
    with pytest.raises(CheckpointMismatch, match=r"named for UavMec-M2-v0 but was trained on UavMec-M3-v0.*renamed"):
        check_run(run, ENV, MecConfig(num_uavs=2))
    write_yaml(run / ENV / "args.yml", {"env": ENV, "seed": 0})
    paper = MecConfig(num_uavs=2)
    assert check_run(run, ENV, paper) == []
    assert check_run(run, ENV, paper.replace(obs_coverage=True)) == []  # a view, not another scenario
    assert check_run(run, ENV, paper.replace(tx_power=0.2, num_ues=40)) == ["num_ues", "tx_power"]


def test_an_edited_env_config_is_labelled_in_the_table(tmp_path):
    run = train(ENV, "fast", 2, 0, tmp_path, eval_every=0, checkpoint_every=0, hyperparams=TINY)
    save_env_config(run, ENV, load_env_config(run, ENV).replace(tx_power=0.2))  # edited after training
    with pytest.warns(UserWarning, match=r"not UavMec-M2-v0's scenario \(it differs in \['tx_power'\]\)"):
        summary = evaluate_groups([("MAT", tmp_path, [0])], ENV, tmp_path / "out", 1, 0, baselines=("RANDOM",))
    assert summary["results"][0]["policy"] == "MAT (UavMec-M2-v0_1, modified: tx_power)"


def test_an_interrupt_during_the_demonstrations_leaves_a_loadable_model(tmp_path, monkeypatch):
    import sb3_mat.zoo.training as training
    from sb3_mat.mat.loading import load_mat
    from sb3_mat.zoo.runs import get_model_path

    def interrupted(*args, **kwargs):  # Ctrl-C while the planner's demonstrations are collected
        raise KeyboardInterrupt

    monkeypatch.setattr(training, "learn_from_demonstrations", interrupted)
    run = train(ENV, "demo", 2, 0, tmp_path, eval_every=0, hyperparams=TINY)
    assert read_yaml(run / ENV / "status.yml") == {"status": "interrupted", "timesteps": 0, "n_timesteps": 80}
    env = make_vec_env(1, seed=0, config=load_env_config(run, ENV))
    assert load_mat(run / f"{ENV}.zip", env).predict(env.reset())[0].shape == (2, 2)
    with pytest.raises(FileNotFoundError, match=r"no finished run .*UavMec-M2-v0_1 \(interrupted\).*--exp-id"):
        get_model_path(tmp_path, ENV)


def test_sigterm_during_training_leaves_an_interrupted_loadable_run(tmp_path):
    """``kill`` (SIGTERM) on ``sb3-mat train`` in its own process: the run stops as Ctrl-C stops it."""
    import signal
    import subprocess
    import sys
    import time

    code = "from sb3_mat.zoo.cli import app; app()"
    args = ["train", "--num-uavs", "2", "--episodes", "4000", "--preset", "fast", "-f", str(tmp_path), "--eval-every", "0",
            "--no-progress", "--threads", "1", "--checkpoint-every", "0"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    status = tmp_path / "mat" / f"{ENV}_1" / ENV / "status.yml"
    deadline = time.time() + 120
    while not status.is_file() and time.time() < deadline:
        time.sleep(0.5)
    time.sleep(3)  # into learn()
    proc.send_signal(signal.SIGTERM)
    output = proc.communicate(timeout=120)[0].decode()
    assert proc.returncode == 0, output
    record = read_yaml(status)
    assert record["status"] == "interrupted" and 0 < record["timesteps"] < record["n_timesteps"]
    env = make_vec_env(1, seed=0, config=load_env_config(status.parent.parent, ENV))
    assert MAT.load(status.parent.parent / f"{ENV}.zip", env=env).num_timesteps == record["timesteps"]


def test_a_long_checkpoint_interval_has_a_wall_clock_floor(tmp_path, monkeypatch):
    """With checkpoints every 100 episodes but 11 minutes of (fake) wall time per episode, the run checkpoints at
    the first episode boundary, and a kill there resumes."""
    from sb3_mat.zoo import checkpoints

    clock = {"t": 0.0}

    def monotonic():
        clock["t"] += 700.0  # the callback reads the clock at its start and at each episode's end
        return clock["t"]

    monkeypatch.setattr(checkpoints.time, "monotonic", monotonic)
    original = RunCheckpointCallback.save

    def save_then_die(self):
        original(self)
        raise Killed

    monkeypatch.setattr(RunCheckpointCallback, "save", save_then_die)
    with pytest.raises(Killed):
        train(ENV, "fast", EPISODES, 0, tmp_path, eval_every=0, checkpoint_every=100, hyperparams=TINY)
    run = tmp_path / "mat" / f"{ENV}_1"
    folder, record = latest_checkpoint(run)
    assert record["timesteps"] == 40 and folder.name == "step_40"  # the end of episode 1 (20 slots x M = 2)


def test_the_progress_bar_counts_episodes(tmp_path, monkeypatch):
    from sb3_mat.zoo.training import EpisodeProgressBar

    seen = {}
    original = EpisodeProgressBar._on_training_end

    def record(self):
        seen.update(n=self.bar.n, total=self.bar.total, unit=self.bar.unit)
        original(self)

    monkeypatch.setattr(EpisodeProgressBar, "_on_training_end", record)
    train(ENV, "fast", EPISODES, 0, tmp_path, eval_every=0, checkpoint_every=0, hyperparams=TINY, progress_bar=True)
    assert seen == {"n": EPISODES, "total": EPISODES, "unit": "episode"}  # 8 episodes, not 320 agent steps


def test_a_run_without_a_gradient_step_is_never_reported_as_trained(tmp_path):
    from sb3_mat.zoo.runs import get_model_path

    with pytest.warns(UserWarning, match="took no gradient step: its model is untrained"):
        run = train(ENV, "fast", 2, 0, tmp_path, eval_every=0, checkpoint_every=0, hyperparams={**TINY, "gradient_steps": 0})
    assert read_yaml(run / ENV / "status.yml")["status"] == "untrained"
    with pytest.raises(FileNotFoundError, match=r"no finished run of mat on UavMec-M2-v0 .*UavMec-M2-v0_1 \(untrained\)"):
        get_model_path(tmp_path, ENV)
    with pytest.raises(ValueError, match=r"the run is untrained \(80 timesteps\): nothing to resume"):
        resume(run)
