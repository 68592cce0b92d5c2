"""The report's verdict against the paper's figures."""

import pytest


def test_paper_level_line():
    from sb3_mat.uav.reporting import paper_level_line

    row = {"policy": "MAT", "fairness_ue": 0.86, "fairness_load": 0.99, "energy_ratio_to_random": 0.74}
    assert paper_level_line(row, 3) == (
        "MAT at the paper's level? f^e 0.860 >= 0.85: yes; f^u 0.990 >= 0.98: yes; energy / RANDOM 0.740 <= 0.70: no."
    )
    assert "f^e 0.860 >= 0.90: no" in paper_level_line(row, 4)
    assert "energy / RANDOM 0.740 <= 0.62: no" in paper_level_line(row, 4)  # the paper's ~0.59 for M = 4


def test_many_trajectory_panels_wrap_onto_rows(tmp_path, monkeypatch):
    """Eight policies' episodes: three rows of three panels, the last blank, one colour bar and one legend; a long
    label wraps."""
    import sb3_mat.uav.reporting as reporting
    from sb3_mat.envs import MecConfig, uav_mec_v0
    from sb3_mat.uav.baselines import make_baseline
    from sb3_mat.uav.episodes import run_episodes

    config = MecConfig(num_uavs=3, num_ues=10, num_slots=4)
    env = uav_mec_v0.parallel_env(backend="numpy", config=config)
    env.reset(seed=0)
    flown = run_episodes(make_baseline("RANDOM", config, env.ue_positions, seed=0), config, 1, seed=0)
    figures, make = [], reporting._figure
    monkeypatch.setattr(reporting, "_figure", lambda *a, **k: figures.append(make(*a, **k)) or figures[-1])
    import dataclasses

    long = dataclasses.replace(flown, name="MAT on random layouts, RL only, any M (UavMec-M3-random-v0_1), refined #2")
    reporting.plot_trajectories([flown] * 7 + [long], config, tmp_path / "eight.png", "eight")
    assert (tmp_path / "eight.png").is_file()
    panels = [ax for ax in figures[0].axes if ax.get_label() != "<colorbar>"]
    grid = {ax.get_subplotspec().get_geometry()[:2] for ax in panels}
    assert grid == {(3, 3)} and sum(ax.axison for ax in panels) == 8
    titles = [ax.get_title().split("\nflight energy (kJ), UAV 0, 1, ...: ") for ax in panels[:8]]
    assert "\n" in titles[7][0] and titles[7][0].replace("\n", " ") == long.name and "\n" not in titles[0][0]
    # each UAV's flight energy, from its path, sums to what the env's info reported over the episode
    assert sum(map(float, titles[0][1].split(", "))) == pytest.approx(flown.flight_energy.sum() / 1e3, abs=0.01)
    (legend,) = figures[0].legends  # one legend for all panels, outside them
    assert [t.get_text() for t in legend.get_texts()][-4:] == [
        "start",
        "end",
        "coverage R^max at the end",
        "UE (colour: times served)",
    ]
