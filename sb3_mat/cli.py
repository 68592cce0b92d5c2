"""The ``sb3-mat`` command line."""

from __future__ import annotations

import csv
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import numpy as np
import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, help="MAT for multi-UAV mobile edge computing.")

F = TypeVar("F", bound=Callable[..., Any])


@app.callback()
def _group() -> None:
    """MAT for multi-UAV mobile edge computing: train, evaluate, reproduce the paper."""


class CliError(Exception):
    """An error reported to the user as one line, without a traceback."""


def one_line_errors(fn: F) -> F:
    """Turn the errors a user can cause (bad values, missing files) into one clear line and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (CliError, ValueError, FileNotFoundError, KeyError) as err:
            message = err.args[0] if err.args else str(err)
            typer.secho(f"error: {message}", err=True, fg=typer.colors.RED)
            raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]


@app.command()
@one_line_errors
def rollout(
    num_uavs: Annotated[int, typer.Option(help="M, the number of UAVs")] = 4,
    num_ues: Annotated[int, typer.Option(help="N, the number of UEs")] = 50,
    seed: Annotated[int, typer.Option(help="seed of the env and the random policy")] = 0,
    out: Annotated[Path, typer.Option(help="folder for rollout.png and metrics.csv")] = Path("results/rollout"),
) -> None:
    """Fly one episode under the random policy; write a rendered PNG and the per-step metrics."""
    from sb3_mat.envs import uav_mec_v0

    env = uav_mec_v0.parallel_env(render_mode="rgb_array", num_uavs=num_uavs, num_ues=num_ues)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rows = []
    while env.agents:
        actions = {agent: rng.uniform(-1, 1, 2).astype(np.float32) for agent in env.agents}
        _, rewards, _, _, infos = env.step(actions)
        info = infos[env.possible_agents[0]]
        rows.append(
            {
                "slot": env.t,
                "fairness_ue": info["fairness_ue"],
                "fairness_load": info["fairness_load"],
                "energy_j": info["energy"],
                "offloaded": int((info["offload"] > 0).sum()),
                "mean_reward": float(np.mean(list(rewards.values()))),
                "penalties": sum(i["penalty"] > 0 for i in infos.values()),
            }
        )
    out.mkdir(parents=True, exist_ok=True)
    import matplotlib.pyplot as plt

    plt.imsave(out / "rollout.png", env.render())
    with open(out / "metrics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    last = rows[-1]
    typer.echo(
        f"random policy, M={num_uavs}, N={num_ues}, seed={seed}: f^e={last['fairness_ue']:.3f} "
        f"f^u={last['fairness_load']:.3f} total UE energy={sum(r['energy_j'] for r in rows):.4f} J"
    )
    typer.echo(f"wrote {out / 'rollout.png'} and {out / 'metrics.csv'}")


def main() -> None:
    """Entry point of ``python -m sb3_mat.cli``."""
    app()


if __name__ == "__main__":
    main()
