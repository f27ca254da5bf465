"""Matplotlib figures of an end-effector tracking run (``wmm track --plots``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from wmm_pin.log import Log
from wmm_pin.robot import WMM
from wmm_pin.tracking import joint_limit_ratio
from wmm_pin.viz.figures import path_figure, pyplot, save_figures

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def tracking_figure(robot: WMM, log: Log, title: str) -> Figure:
    """End-effector error (log scale) and the limit ratios over time."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 6.0), sharex=True)
    error = log.ee_error
    axes[0].semilogy(log.t, np.maximum(error, 1e-12), label="|end-effector error| [m]")
    axes[0].axhline(1e-3, color="0.6", lw=0.8, ls=":", label="1 mm")
    axes[0].set_ylabel("error [m]")
    axes[1].plot(log.t, joint_limit_ratio(robot, log.q), label="joint position / limit")
    if robot.n_arm:
        velocity = np.abs(log.qdot) / np.asarray(robot.qdot_max)
        axes[1].plot(log.t, velocity.max(axis=1), label="joint velocity / limit")
    wheels = np.abs(log.wheel_speeds).max(axis=1)
    axes[1].plot(log.t, wheels / robot.base.max_wheel_speed, label="wheel speed / limit")
    axes[1].axhline(1.0, color="0.4", lw=0.8, ls="--")
    axes[1].set_ylabel("ratio")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig


def write_tracking_figures(robot: WMM, log: Log, folder: str | Path, label: str) -> list[Path]:
    """Write ``path.png`` (top view) and ``tracking.png`` into ``folder``; return the paths."""
    return save_figures(
        folder,
        [
            (
                "path",
                lambda: path_figure(robot, log, f"{label} - path of the base and the end effector"),
            ),
            (
                "tracking",
                lambda: tracking_figure(robot, log, f"{label} - end-effector error and limits"),
            ),
        ],
    )
