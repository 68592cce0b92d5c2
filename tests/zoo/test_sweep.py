"""sb3-mat sweep: parsing, the summary over seeds by hand, and a 2-trial Optuna + ASHA sweep on a local Ray."""

import json

import numpy as np
import pytest

from sb3_mat.zoo.sweep import grid_trials, parse_assignments, parse_search, summarize

TINY = {"num_envs": 1, "learning_starts": 40, "batch_size": 16, "buffer_size": 2000, "policy_kwargs": {"net_arch": [8]}}


def test_parsing_and_its_errors():
    assert parse_assignments(["batch_size=3", "gamma=0.9", "prioritized=false"], "--variant") == {
        "batch_size": 3, "gamma": 0.9, "prioritized": False,
    }  # fmt: skip
    assert parse_search(["learning_rate=loguniform:1e-4:1e-2", "batch_size=choice:64,128"]) == {
        "learning_rate": ("loguniform", [1e-4, 1e-2]), "batch_size": ("choice", [64, 128]),
    }  # fmt: skip
    with pytest.raises(ValueError, match=r"--variant 'batch_size' is invalid: allowed KEY=VALUE"):
        parse_assignments(["batch_size"], "--variant")
    with pytest.raises(ValueError, match=r"--search 'lr=normal:0:1' is invalid: allowed NAME=KIND:ARGS"):
        parse_search(["lr=normal:0:1"])
    with pytest.raises(ValueError, match=r"allowed LOW < HIGH \(and LOW > 0 for loguniform\)"):
        parse_search(["lr=loguniform:0:1"])
    assert grid_trials({"a": {}, "b": {"batch_size": 3}}, [0, 1]) == [
        {"variant": "a", "seed": 0}, {"variant": "a", "seed": 1}, {"variant": "b", "seed": 0}, {"variant": "b", "seed": 1},
    ]  # fmt: skip


def test_summary_is_the_mean_and_t_interval_over_seeds():
    rows = [
        {"variant": "a", "seed": s, "fairness_ue": fe, "fairness_load": 1.0, "energy_ratio": 0.8}
        for s, fe in enumerate([0.70, 0.80, 0.90])
    ] + [{"variant": "b", "seed": 0, "error": "boom"}]  # a failed trial has no figures
    (entry,) = summarize(rows)
    # by hand: mean 0.8, sample std 0.1, t_{0.975, 2} = 4.3027: half-width 4.3027 * 0.1 / sqrt(3) = 0.2484
    assert entry["seeds"] == [0, 1, 2] and entry["fairness_ue"] == pytest.approx(0.8)
    assert entry["fairness_ue_ci"] == pytest.approx(0.2484, abs=1e-4) and entry["fairness_load_ci"] == 0.0


def test_a_two_trial_optuna_sweep_with_asha_on_a_local_ray(tmp_path):
    pytest.importorskip("ray.tune", reason="the sweep extra")
    pytest.importorskip("optuna", reason="the sweep extra")
    from sb3_mat.zoo.runs import load_env_config
    from sb3_mat.zoo.sweep import run_sweep

    out = run_sweep(
        "UavMec-M2-v0", "fast", [0], 2, tmp_path, variants={"tiny": TINY},
        search={"learning_rate": ("loguniform", [1e-4, 1e-2])}, num_samples=2, asha=True, eval_every=1, eval_episodes=1,
        score_episodes=2, env_kwargs={"num_ues": 7},
    )  # fmt: skip
    trials = out["trials"]
    assert len(trials) == 2 and all(t["error"] is None for t in trials)
    rates = [t["learning_rate"] for t in trials]
    assert all(1e-4 <= r <= 1e-2 for r in rates) and rates[0] != rates[1]  # Optuna drew two configurations
    scored = [t for t in trials if not t["stopped_early"]]  # ASHA may stop the worse one at its first rung
    assert scored and len(out["summary"]) == len(scored) and "learning_rate=" in out["summary"][0]["variant"]
    for trial in scored:  # each trial is a run folder in rl-zoo3's layout, scored on the paper's figures
        run = tmp_path / "tiny" / "mat" / trial["run"].rsplit("/", 1)[-1]
        assert (run / "UavMec-M2-v0.zip").is_file() and (run / "evaluations.npz").is_file()
        assert load_env_config(run, "UavMec-M2-v0").num_ues == 7  # the scenario of env_kwargs, trained and scored
        # the trial's score is its best model flown on seeds 0 and 1: the same by the tests' own loop
        from sb3_mat import MAT
        from tests.own_flight import own_fairness

        flying, model = load_env_config(run, "UavMec-M2-v0").as_evaluated(), MAT.load(run / "best_model.zip")
        own = np.mean([own_fairness(model, flying, seed) for seed in (0, 1)])
        assert trial["fairness_ue"] == pytest.approx(own, abs=1e-12) and trial["energy_ratio"] > 0
    saved = json.loads((tmp_path / "sweep_UavMec-M2-v0.json").read_text())
    assert saved["summary"] == json.loads(json.dumps(out["summary"]))
    assert (tmp_path / "sweep_UavMec-M2-v0.png").read_bytes()[:4] == b"\x89PNG"
    assert np.isnan(out["summary"][0]["fairness_ue_ci"])  # one seed: no interval, and the table says so
