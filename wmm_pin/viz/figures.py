"""Matplotlib figures of a run, in the layout of the paper's Figures 6-11.

Matplotlib is imported here only, with the non-interactive Agg backend, so the library runs on
machines without a display.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.kinematics import arm_points
from wmm_pin.log import Log
from wmm_pin.robot import WMM
from wmm_pin.state import State

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend, or a named error when matplotlib is missing."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - depends on the install
        raise InvalidParameter(
            "plots", "figures need matplotlib: pip install 'wmm-pin[viz]'"
        ) from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figures_available() -> bool:
    """Whether matplotlib is installed (the ``viz`` extra), so that figures can be drawn."""
    return importlib.util.find_spec("matplotlib") is not None


#: The paper's figures that show the arm's joint angles beside the base velocities (Fig. 7 does,
#: Fig. 10 does not).
_JOINTS_IN_THE_PAPER = (7,)


def figure_subjects(numbers: Sequence[int | None]) -> tuple[str, str, str]:
    """The subjects of the three titles of :func:`write_figures`, panels beyond the paper's named.

    Args:
        numbers: The paper's numbers of the path, velocity and error figures (or ``None``).
    """
    joints = "joint angles" if numbers[1] in _JOINTS_IN_THE_PAPER else "added: joint angles"
    return (
        "path of the mobile manipulator\n(base and end effector; desired and real starts marked)",
        f"desired and real velocities v, w\n({joints}, desired and real)",
        "evolution of the errors: x_e, y_e; phi_e\n(added: joint errors; error norms, log scale)",
    )


def _draw_robot(ax: Any, robot: WMM, state: State, color: str, alpha: float) -> None:
    from matplotlib.patches import Polygon

    points = arm_points(robot, state)
    length = max(0.3, 1.3 * float(np.hypot(*(points[1, :2] - points[0, :2]))))
    width = 2.0 * (robot.base.half_track + 0.03)
    c, s = math.cos(state.phi), math.sin(state.phi)
    corners = np.array([[-0.25, -0.5], [0.75, -0.5], [0.75, 0.5], [-0.25, 0.5]]) * (length, width)
    world = corners @ np.array([[c, s], [-s, c]]) + (state.x, state.y)
    ax.add_patch(Polygon(world, closed=True, fill=False, edgecolor=color, alpha=alpha, lw=1.0))
    ax.plot(points[1:, 0], points[1:, 1], "-o", color=color, alpha=alpha, lw=1.5, ms=2.5)


def _mark_starts(ax: Any, log: Log) -> None:
    """The desired start (hollow) and the real one (filled), of the base and the end effector."""
    style = {"ms": 7, "linestyle": "none"}
    if log.ee_d is not None:
        ax.plot(*log.ee_d[0, :2], "o", mfc="none", mec="tab:green", mew=1.6, **style,
                label="end-effector start, desired")  # fmt: skip
    ax.plot(*log.ee[0, :2], "o", color="tab:green", **style, label="end-effector start, real")
    if log.x_d is not None and log.y_d is not None:
        ax.plot(log.x_d[0], log.y_d[0], "D", mfc="none", mec="tab:blue", mew=1.4, **style,
                label="base start, desired")  # fmt: skip
    ax.plot(log.x[0], log.y[0], "D", color="tab:blue", **style, label="base start, real")


def path_figure(robot: WMM, log: Log, title: str, snapshots: int = 8) -> Figure:
    """Base path (desired and real) and end-effector path, the robot drawn at intervals."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    if log.x_d is not None and log.y_d is not None:
        ax.plot(log.x_d, log.y_d, "--", color="tab:blue", lw=1.2, label="base, desired")
    ax.plot(log.x, log.y, "-", color="tab:blue", lw=1.8, alpha=0.8, label="base, real")
    if log.ee_d is not None:
        ax.plot(
            log.ee_d[:, 0],
            log.ee_d[:, 1],
            "--",
            color="tab:red",
            lw=1.0,
            label="end effector, desired",
        )
    ax.plot(
        log.ee[:, 0],
        log.ee[:, 1],
        "-",
        color="tab:red",
        lw=1.6,
        alpha=0.8,
        label="end effector, real",
    )
    motion_end = log.meta.get("trajectory_duration_s", log.t[-1])
    last = int(np.searchsorted(log.t, min(motion_end, log.t[-1])))
    for i, k in enumerate(np.linspace(0, min(last, log.steps), snapshots).astype(int)):
        state = State(log.x[k], log.y[k], log.phi[k], log.q[k])
        _draw_robot(ax, robot, state, "0.25", 0.35 + 0.65 * i / max(1, snapshots - 1))
    _mark_starts(ax, log)
    ax.plot(log.ee[-1, 0], log.ee[-1, 1], "s", color="tab:purple", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def velocity_figure(robot: WMM, log: Log, title: str) -> Figure:
    """Desired and real v, w and the arm joint angles over time."""
    plt = pyplot()
    rows = 3 if robot.n_arm else 2
    fig, axes = plt.subplots(rows, 1, figsize=(7.5, 2.4 * rows), sharex=True)
    axes[0].plot(log.t, log.v_d, "--", label="v_d")
    axes[0].plot(log.t, log.v, "-", alpha=0.8, label="v")
    axes[0].set_ylabel("v [m/s]")
    axes[1].plot(log.t, log.w_d, "--", label="w_d")
    axes[1].plot(log.t, log.w, "-", alpha=0.8, label="w")
    axes[1].set_ylabel("w [rad/s]")
    if robot.n_arm and log.q_d is not None:
        for i, name in enumerate(robot.arm_joints):
            line = axes[2].plot(log.t, log.q_d[:, i], "--", label=f"{name} desired")[0]
            axes[2].plot(log.t, log.q[:, i], "-", color=line.get_color(), alpha=0.7, label=name)
        axes[2].set_ylabel("joint angle [rad]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8, ncol=2)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig


def error_figure(robot: WMM, log: Log, title: str) -> Figure:
    """Tracking errors over time, a quantity per unit on its own axes.

    Panels: x_e and y_e [m]; phi_e [rad]; the joint errors theta_e (when the robot has an arm);
    |position error| of the base and the end effector on a log scale [m], with the 1 cm and
    1 mm lines.
    """
    plt = pyplot()
    rows = 4 if robot.n_arm else 3
    fig, axes = plt.subplots(rows, 1, figsize=(7.5, 2.2 * rows + 0.6), sharex=True)
    axes[0].plot(log.t, log.x_e, label="x_e")
    axes[0].plot(log.t, log.y_e, label="y_e")
    axes[0].set_ylabel("position error [m]")
    axes[1].plot(log.t, log.phi_e, color="tab:green", label="phi_e")
    axes[1].set_ylabel("heading error [rad]")
    if robot.n_arm:
        for i, name in enumerate(robot.arm_joints):
            axes[2].plot(log.t, log.theta_e[:, i], label=f"theta_e {name}")
        axes[2].set_ylabel("joint errors [rad]")
    floor = 1e-15
    axes[-1].semilogy(log.t, np.maximum(log.position_error, floor), label="|base position error|")
    if log.ee_d is not None:
        ee_error = log.ee_error
        axes[-1].semilogy(log.t, np.maximum(ee_error, floor), label="|end-effector error|")
    for level in (1e-2, 1e-3):
        axes[-1].axhline(level, color="0.6", lw=0.8, ls=":")
    axes[-1].set_ylabel("error norm [m]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig


def write_figures(
    robot: WMM,
    log: Log,
    folder: str | Path,
    figure_numbers: Sequence[int | None] = (None, None, None),
    label: str = "",
) -> list[Path]:
    """Write ``path.png``, ``velocities.png`` and ``errors.png`` into ``folder``.

    Args:
        robot: The robot that ran.
        log: Its log.
        folder: Output folder (created).
        figure_numbers: The paper's figure numbers for the titles (e.g. (9, 10, 11)).
        label: Words for the titles ("Scenario 2").

    Returns:
        The paths written.
    """
    names = ("path", "velocities", "errors")
    subjects = figure_subjects(figure_numbers)
    builders = (path_figure, velocity_figure, error_figure)
    figures = []
    for name, subject, number, build in zip(names, subjects, figure_numbers, builders, strict=True):
        prefix = f"Fig. {number}: " if number else ""
        title = f"{prefix}{label} - {subject}" if label else f"{prefix}{subject}"
        figures.append((name, lambda build=build, title=title: build(robot, log, title)))
    return save_figures(folder, figures)


def save_figures(
    folder: str | Path, figures: Sequence[tuple[str, Callable[[], Figure]]]
) -> list[Path]:
    """Build each figure, write it as ``folder/NAME.png`` and close it.

    Args:
        folder: Output folder (created).
        figures: (name, build) pairs; ``build()`` returns a matplotlib figure.

    Returns:
        The paths written, in order.
    """
    plt = pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, build in figures:
        fig = build()
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
