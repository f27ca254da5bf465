"""Matplotlib figures of a team run (``wmm team --plots``); matplotlib is imported lazily here.

``paths.png``: top view of the object's desired and actual path, every base and end-effector
path, the payload drawn at intervals; ``errors.png``: object position and heading error, each
robot's end-effector error, the time scale; ``forces.png``: each grasp's internal force and its
stretch component, the largest grasp-distance deviation.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from multi.team import Team
from multi.team_log import TeamLog
from wmm_pin.viz.figures import pyplot, save_figures

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def paths_figure(team: Team, log: TeamLog, title: str, snapshots: int = 6) -> Figure:
    """Top view: object (desired, actual), bases and end effectors, payload outlines."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.0, 6.5))
    obj = log.object
    ax.plot(obj.pose_d[:, 0], obj.pose_d[:, 1], "--", color="k", lw=1.2, label="object, desired")
    ax.plot(obj.pose[:, 0], obj.pose[:, 1], "-", color="k", lw=2.0, alpha=0.5, label="object")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, robot_log in enumerate(log.robots):
        color = colors[i % len(colors)]
        label = f"{i}: {team.robots[i].name}"
        ax.plot(robot_log.x, robot_log.y, "-", color=color, lw=1.0, label=f"base {label}")
        ax.plot(robot_log.ee[:, 0], robot_log.ee[:, 1], ":", color=color, lw=1.2)
    for k in np.linspace(0, log.steps, snapshots).astype(int):
        outline = team.payload.outline(obj.pose[k])
        closed = np.vstack([outline, outline[:1]])
        ax.plot(closed[:, 0], closed[:, 1], "-", color="0.5", lw=0.8)
        ends = np.array([r.ee[k] for r in log.robots])
        ax.plot(ends[:, 0], ends[:, 1], "o", color="0.3", ms=3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def errors_figure(team: Team, log: TeamLog, title: str) -> Figure:
    """Object position and heading error, end-effector errors (log scale), the time scale."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    obj = log.object
    floor = 1e-12
    axes[0].semilogy(log.t, np.maximum(obj.position_error, floor), label="object position [m]")
    axes[0].semilogy(
        log.t, np.maximum(np.abs(obj.heading_error), floor), label="object heading [rad]"
    )
    axes[0].axhline(1e-3, color="0.6", lw=0.8, ls=":")
    for i, robot_log in enumerate(log.robots):
        error = robot_log.ee_error
        axes[1].semilogy(robot_log.t, np.maximum(error, floor), lw=0.9, label=f"robot {i}")
    axes[1].set_ylabel("|ee - grasp| [m]")
    coordinator = log.coordinator
    axes[2].plot(log.t, coordinator.time_scale, color="k", label="time scale")
    axes[2].plot(log.t, coordinator.rate_use.max(axis=1), lw=0.9, label="largest rate use")
    axes[2].plot(log.t, coordinator.position_use.max(axis=1), lw=0.9, label="largest position use")
    axes[2].set_ylabel("ratio")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig


def forces_figure(team: Team, log: TeamLog, title: str) -> Figure:
    """Each grasp's internal force and stretch, and the largest grasp-distance deviation."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    obj = log.object
    names = team.grasp_names
    magnitude = np.linalg.norm(obj.forces, axis=2)
    for i, name in enumerate(names):
        axes[0].plot(log.t, magnitude[:, i], lw=0.9, label=f"|f| {name}")
        axes[1].plot(log.t, obj.stretch[:, i], lw=0.9, label=f"stretch {name}")
    axes[0].set_ylabel("force [N]")
    axes[1].set_ylabel("stretch (+) / squeeze (-) [N]")
    axes[2].plot(log.t, obj.grasp_distance_deviation * 1e3, color="k")
    axes[2].set_ylabel("grasp distance deviation [mm]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for ax in axes[:2]:
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig


def write_team_figures(team: Team, log: TeamLog, folder: str | Path, label: str) -> list[Path]:
    """Write ``paths.png``, ``errors.png`` and ``forces.png`` into ``folder``; return the paths."""
    builders: list[tuple[str, Callable[[Team, TeamLog, str], Figure], str]] = [
        ("paths", paths_figure, "paths of the object, bases and end effectors"),
        ("errors", errors_figure, "errors and time scale"),
        ("forces", forces_figure, "internal forces"),
    ]
    return save_figures(
        folder,
        [
            (name, functools.partial(build, team, log, f"{label} - {subject}"))
            for name, build, subject in builders
        ],
    )
