"""Drawing of a scene: the area, the UEs coloured by times served, UAV trajectories and coverage.

Used by the env's ``render()`` and by the trajectory figures (paper Figs 6-7). matplotlib is
imported by the callers, lazily.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_mat.envs.config import MecConfig

UAV_COLORS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def draw_scene(
    ax: Any,
    config: MecConfig,
    ue_positions: np.ndarray,
    served: np.ndarray,
    trajectory: np.ndarray,
    t: int,
    title: str | None = None,
    colorbar: bool = False,
    legend: bool = True,
) -> None:
    """Draw one scene on a matplotlib ``Axes``.

    :param ax: the axes to draw on.
    :param config: the scenario (area side, coverage radius, slot count).
    :param ue_positions: UE positions, shape (N, 2), m.
    :param served: S_n, slots in which each UE offloaded so far, shape (N,).
    :param trajectory: UAV positions from the start on, shape (t + 1, M, 2), m.
    :param t: the current slot.
    :param title: the axes title; a default names the slot.
    :param colorbar: add a colour bar of the served counts.
    :param legend: add the legend (:func:`scene_legend`) outside the area, below it; False for a figure that draws
        one legend for all its panels.
    """
    from matplotlib.patches import Circle

    side = config.side_length
    ax.set_xlim(0, side)
    ax.set_ylim(0, side)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"slot {t}/{config.num_slots}")
    points = ax.scatter(
        ue_positions[:, 0], ue_positions[:, 1], c=served, cmap="viridis", vmin=0, vmax=config.num_slots, s=18, zorder=2
    )
    if colorbar:
        ax.figure.colorbar(points, ax=ax, label="times served")
    for m in range(trajectory.shape[1]):
        color = UAV_COLORS[m % len(UAV_COLORS)]
        path = trajectory[:, m]
        ax.plot(path[:, 0], path[:, 1], "-", color=color, lw=1.2, alpha=0.8, zorder=3)
        ax.plot(path[0, 0], path[0, 1], "s", color=color, ms=5, zorder=4)
        ax.plot(path[-1, 0], path[-1, 1], "^", color=color, ms=8, zorder=4, label=f"UAV {m}")
        ax.add_patch(Circle(tuple(path[-1]), config.coverage_radius, fill=False, ls="--", color=color, alpha=0.7))
    if legend:
        ax.legend(*scene_legend(trajectory.shape[1]), loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=7)


def scene_legend(num_uavs: int) -> tuple[list[Any], list[str]]:
    """The handles and labels of :func:`draw_scene`'s marks: each UAV's path, then its start, its end, its coverage
    disk R^max at the end and the UEs (coloured by the times each was served)."""
    from matplotlib.lines import Line2D

    handles: list[Any] = [Line2D([], [], color=UAV_COLORS[m % len(UAV_COLORS)], lw=1.2) for m in range(num_uavs)]
    labels = [f"UAV {m} path" for m in range(num_uavs)]
    marks = (
        (Line2D([], [], ls="", marker="s", color="0.3", ms=5), "start"),
        (Line2D([], [], ls="", marker="^", color="0.3", ms=8), "end"),
        (Line2D([], [], ls="--", color="0.3"), "coverage R^max at the end"),
        (Line2D([], [], ls="", marker="o", color="tab:cyan", ms=5), "UE (colour: times served)"),
    )
    return handles + [h for h, _ in marks], labels + [label for _, label in marks]


def render_frame(env: Any) -> np.ndarray | None:
    """``uav_mec_v0``'s ``render()``: the scene on the env's own figure, as an RGB array (``render_mode="rgb_array"``)
    or in a window (``"human"``); None without a render mode (with a warning)."""
    import gymnasium

    if env.render_mode is None:
        gymnasium.logger.warn("uav_mec_v0: render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
        return None
    if env._fig is None:
        if env.render_mode == "rgb_array":
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            env._fig = Figure(figsize=(5, 5), dpi=100)
            FigureCanvasAgg(env._fig)
        else:
            import matplotlib.pyplot as plt

            env._fig = plt.figure(figsize=(5, 5))
    env._fig.clear()
    ax = env._fig.add_subplot(1, 1, 1)
    draw_scene(ax, env.config, env.ue_positions, env.served, np.array(env.trajectory), env.t, colorbar=True)
    if env.render_mode == "rgb_array":
        env._fig.canvas.draw()
        return np.asarray(env._fig.canvas.buffer_rgba())[..., :3].copy()
    import matplotlib.pyplot as plt

    plt.pause(1.0 / env.metadata["render_fps"])
    return None


def close_frame(env: Any) -> None:
    """Close the env's ``human`` window, if it has one."""
    if env._fig is not None and env.render_mode == "human":
        import matplotlib.pyplot as plt

        plt.close(env._fig)
    env._fig = None
