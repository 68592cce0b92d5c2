"""The README's Python examples run as written, at tiny budgets (the only edits: the numbers of steps)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
BUDGETS = {"total_timesteps(episodes=1500, num_uavs=3)": "total_timesteps(episodes=2, num_uavs=3)",
           "model.learn(30_000 * 3)": "model.learn(300)", "episodes=10": "episodes=1"}  # fmt: skip


def examples():
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


@pytest.mark.parametrize("index", range(2))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    code = examples()[index]
    for long, short in BUDGETS.items():
        code = code.replace(long, short)
    assert "1500" not in code and "30_000" not in code  # every long budget was cut
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README example {index}", "exec"), {})


def test_the_readme_stays_a_guide():
    assert len(examples()) == 2 and len(README.read_text().splitlines()) <= 200
