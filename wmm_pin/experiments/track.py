"""Track experiments: an end-effector path, followed by the task-space tracker.

Paths start at the end effector's start position plus ``path.initial_error`` (so the initial
end-effector error is its norm) and stay horizontal. A line leaves along ``path.heading`` (the
base's heading by default); a circle leaves along ``path.heading``, by default chosen so that
its centre lies beyond the end effector as seen from the arm's mount, which takes the far side
of the circle out of the arm's reach. CSV waypoints (``x,y,z`` rows) are offsets from the
start point [m].
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from controllers.task_space import TaskSpaceTracker
from controllers.task_space_gains import TaskSpaceGains
from wmm_pin import ee_paths
from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.checks import robot_options, section_object
from wmm_pin.experiments.collisions import (
    avoidances,
    clearance,
    clearance_figures,
    clearance_series,
    scene_of,
)
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.experiments.plants import physics_figures, robot_plant
from wmm_pin.experiments.result import Result
from wmm_pin.experiments.robots import build_robot, start_state
from wmm_pin.kinematics import ee_position, mount_position
from wmm_pin.robot import WMM
from wmm_pin.sim import simulate
from wmm_pin.state import State
from wmm_pin.tracking import tracking_figures

#: Time simulated after the path ends when ``sim.duration`` is not given [s].
SETTLE = 3.0


def ee_path(exp: Experiment, robot: WMM, state: State) -> ee_paths.EETrajectory:
    """The end-effector path of ``exp`` from ``state`` (see the module docstring).

    Raises:
        InvalidParameter: A waypoint file that is missing, malformed or holds fewer than two
            points (field ``path.kind``); waypoints whose spline is refused (field
            ``waypoints``: repeated points, a cusp, see :class:`~wmm_pin.ee_paths.SplinePath`).
    """
    start = ee_position(robot, state) + np.asarray(exp.get("path.initial_error"), dtype=float)
    options = {name: exp.get(f"path.{name}") for name in ("speed", "accel", "jerk")}
    kind, heading = exp.get("path.kind"), exp.get("path.heading")
    if kind == "line":
        heading = state.phi if heading is None else heading
        direction = np.array([math.cos(heading), math.sin(heading), 0.0])
        return ee_paths.line(start, start + exp.get("path.length") * direction, **options)
    if kind == "circle":
        if heading is None:
            outward = (ee_position(robot, state) - mount_position(robot, state))[:2]
            if np.linalg.norm(outward) < 1e-6:
                outward = np.array([math.cos(state.phi), math.sin(state.phi)])
            heading = math.atan2(outward[1], outward[0]) - math.pi / 2
        return ee_paths.circle(start, exp.get("path.radius"), heading=heading, **options)
    try:
        waypoints = ee_paths.read_waypoints(kind)
    except InvalidParameter as exc:
        raise exc.renamed("path.kind") from None
    if waypoints.shape[0] < 2:
        raise InvalidParameter("path.kind", "the waypoint file needs at least two points")
    return ee_paths.spline(start + waypoints, **options)


def run_track(exp: Experiment, progress: Callable[[int, int], None] | None = None) -> Result:
    """Build the robot and its path, track it with the task-space tracker, simulate.

    Args:
        exp: A track experiment.
        progress: Called as ``progress(k, N)`` during the run.

    Returns:
        The robot, the path, the log and :func:`~wmm_pin.tracking.tracking_figures`.
    """
    robot = build_robot(exp)
    state = start_state(robot)
    trajectory = ee_path(exp, robot, state)
    (options,) = robot_options(exp)
    dt = exp.get("sim.dt")
    limits = avoidances(exp, [robot])
    tracker = TaskSpaceTracker(
        robot,
        section_object(exp, "gains", TaskSpaceGains),
        period=options.control_period or dt,
        avoidance=limits[0] if limits else None,
    )
    duration = exp.get("sim.duration")
    plant = robot_plant(exp, robot, options)
    log = simulate(
        robot,
        tracker,
        trajectory,
        plant=plant,
        duration=trajectory.duration + SETTLE if duration is None else duration,
        dt=dt,
        initial_state=state,
        progress=progress,
    )
    log.meta["experiment"] = exp.tables()
    figures = {**tracking_figures(robot, log, exp.get("sim.settle_from")), **physics_figures(plant)}
    log.meta.update(physics_figures(plant))
    if limits:
        measured = clearance([robot], [log], scene_of(exp))
        figures.update(clearance_figures(measured))
        log.meta["clearance"] = clearance_series(measured)
    return Result(exp, (robot,), log, figures, trajectory)
