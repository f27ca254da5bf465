"""Scenario experiments: the paper's manoeuvre, or one between two postures, tracked."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from wmm_pin.experiments.checks import robot_options, section_object
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.experiments.plants import physics_figures, robot_plant
from wmm_pin.experiments.result import Result
from wmm_pin.experiments.robots import build_robot
from wmm_pin.metrics import metrics
from wmm_pin.robot import WMM
from wmm_pin.scenarios import displaced_start, scenario
from wmm_pin.sim import simulate
from wmm_pin.trajectory import MotionLimits, Posture, PostureTrajectory


def postures(exp: Experiment) -> tuple[Posture, Posture, tuple[float, float, float]]:
    """Start and goal postures, and the initial error of the real base [m, m, rad]."""
    if exp.has_section("start"):
        start, goal = (
            Posture(exp.get(f"{name}.ee"), exp.get(f"{name}.phi"), exp.get(f"{name}.q"))
            for name in ("start", "goal")
        )
        error = (0.0, 0.0, 0.0)
    else:
        table = scenario(exp.get("scenario.name"))
        start, goal, error = table.start, table.goal, table.initial_error
    if exp.given("scenario.initial_error"):
        error = exp.get("scenario.initial_error")
    return start, goal, error


def scenario_label(exp: Experiment) -> str | None:
    """The paper scenario's name, or ``None`` for a run between two given postures."""
    return None if exp.has_section("start") else str(exp.get("scenario.name"))


def tracker_gains(exp: Experiment, robot: WMM, trajectory: PostureTrajectory) -> SlidingModeGains:
    """The ``[gains]`` table, its command limits raised to leave the reference 1.5x headroom.

    See :meth:`~controllers.sliding_mode_gains.SlidingModeGains.with_headroom`; a limit the
    table sets is kept.
    """
    gains = section_object(exp, "gains", SlidingModeGains)
    a = trajectory.sample_arrays(np.linspace(0.0, trajectory.duration, PEAK_SAMPLES))
    given = {key.partition(".")[2] for key in exp.values if key.startswith("gains.")}
    return gains.with_headroom(
        float(np.max(np.abs(a["v"]))),
        float(np.max(np.abs(a["v_dot"]))),
        float(np.max(np.abs(a["w_dot"]))),
        robot.base.half_track,
        robot.base.wheel_radius,
        keep=given,
    )


#: Samples of the reference its peaks are read from.
PEAK_SAMPLES = 4001


def run_scenario(exp: Experiment, progress: Callable[[int, int], None] | None = None) -> Result:
    """Plan the manoeuvre, track it with the sliding-mode tracker, simulate.

    Args:
        exp: A scenario experiment.
        progress: Called as ``progress(k, N)`` during the run.

    Returns:
        The robot, the trajectory, the log and :func:`~wmm_pin.metrics.metrics`.
    """
    robot = build_robot(exp)
    start, goal, error = postures(exp)
    trajectory = PostureTrajectory(robot, start, goal, section_object(exp, "limits", MotionLimits))
    (options,) = robot_options(exp)
    tracker = SlidingModeTracker(
        robot,
        tracker_gains(exp, robot, trajectory),
        period=options.control_period or exp.get("sim.dt"),
    )
    plant = robot_plant(exp, robot, options)
    log = simulate(
        robot,
        tracker,
        trajectory,
        plant=plant,
        duration=exp.get("sim.duration"),
        dt=exp.get("sim.dt"),
        initial_state=displaced_start(trajectory.at(0.0), error),
        progress=progress,
    )
    log.meta["scenario"] = scenario_label(exp)
    log.meta["initial_error"] = list(error)
    log.meta["experiment"] = exp.tables()
    figures = {**metrics(log), **physics_figures(plant)}
    log.meta.update(physics_figures(plant))
    return Result(exp, (robot,), log, figures, trajectory)
