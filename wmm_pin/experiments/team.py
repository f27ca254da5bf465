"""Team experiments: robots, payload, object path and coordinator, simulated together.

Every robot gets its own :class:`~wmm_pin.sim_options.SimOptions` from ``[sim]`` (a key given
as a list sets one value per robot), so each perturbation of a single robot applies to each
member; the team's seed seeds every robot's random signals (each draws from its own child).
The default ``team.max_wheel_speed`` of 12 rad/s (0.48 m/s on the shipped base) is below the
base URDF's 30 rad/s so that, at a walking-pace object, the wheel limits matter.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from multi.centralised import CentralisedCoordinator
from multi.coordination import Coordinator, SlowingLaw
from multi.decentralised import DecentralisedCoordinator
from multi.object_path import LinePath2, ObjectTrajectory, SCurvePath
from multi.payload import Payload
from multi.team import Team
from multi.team_log import team_metrics
from multi.team_sim import simulate_team
from wmm_pin.experiments.checks import robot_options
from wmm_pin.experiments.collisions import (
    avoidances,
    clearance,
    clearance_figures,
    clearance_series,
    scene_of,
)
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.experiments.plants import physics_figures, team_plant
from wmm_pin.experiments.result import TeamResult
from wmm_pin.experiments.robots import build_robot
from wmm_pin.kinematics import ee_position
from wmm_pin.robot import WMM
from wmm_pin.state import State

#: Speed of the wheels' rim at the default wheel speed limit of a team robot [m/s].
RIM_SPEED = 0.48


def build_robots(exp: Experiment) -> list[WMM]:
    """One robot per member (each its own ``WMM``: robots own their scratch data).

    Each is the ``[robot]`` table's (:func:`~wmm_pin.experiments.robots.build_robot`): its
    complete robot, or the member's ``team.arm`` on its base, at the member's wheel limit.
    """
    count = exp.get("team.robots")
    complete = exp.given("robot.urdf")
    robots = []
    for arm, limit in zip(
        exp.per_robot("team.arm", count), exp.per_robot("team.max_wheel_speed", count), strict=True
    ):
        member = None if complete else arm
        if limit is None:
            limit = RIM_SPEED / _wheel_radius(exp, member)
        robots.append(build_robot(exp, member, max_wheel_speed=limit))
    return robots


def _wheel_radius(exp: Experiment, arm: str | None) -> float:
    """Wheel radius of a member's robot [m] (each robot description read once per process)."""
    robot = {k: v for k, v in exp.values.items() if k.partition(".")[0] == "robot"}
    key = (arm, repr(sorted(robot.items())))
    if key not in _RADII:
        _RADII[key] = build_robot(exp, arm).base.wheel_radius
    return _RADII[key]


#: Wheel radius by (arm, robot table) [m].
_RADII: dict[tuple[str | None, str], float] = {}


def build_payload(exp: Experiment) -> Payload:
    """The payload, sized for the team."""
    kind, length = exp.get("payload.kind"), exp.get("payload.length")
    body = {"mass": exp.get("payload.mass"), "inertia": exp.get("payload.inertia")}
    if kind == "bar":
        return Payload.bar(length or 1.2, **body)
    if kind == "table":
        return Payload.table(length or 1.6, exp.get("payload.width"), **body)
    count = exp.get("team.robots")
    radius = exp.get("payload.radius")
    if radius is None:  # about 0.8 m of rim per robot, at least 0.6 m
        radius = max(0.6, 0.8 * count / (2.0 * math.pi))
    return Payload.plate(radius, count, **body)


def build_trajectory(exp: Experiment, robots: list[WMM]) -> ObjectTrajectory:
    """The object's motion, at ``payload.height`` or the median ready end-effector height."""
    height = exp.get("payload.height")
    if height is None:
        height = float(np.median([ee_position(r, r.ready_state())[2] for r in robots]))
    length = exp.get("path.length")
    if exp.get("path.kind") == "line":
        path: LinePath2 | SCurvePath = LinePath2(length)
    else:
        path = SCurvePath(length, exp.get("path.bend"))
    return ObjectTrajectory(
        path, height, turn=exp.get("path.turn"), speed=exp.get("path.speed"),
        accel=exp.get("path.accel"),
    )  # fmt: skip


def build_team(exp: Experiment) -> tuple[Team, Coordinator, list[State] | None]:
    """The team, its coordinator and the displaced start states (``None``: on the grasps)."""
    robots = build_robots(exp)
    team = Team(
        robots,
        build_payload(exp),
        build_trajectory(exp, robots),
        stiffness=exp.get("team.stiffness"),
    )
    period = exp.get("sim.control_period") or exp.get("sim.dt")
    slowing = SlowingLaw(enabled=exp.get("coordinator.slowing"))
    coordinator: Coordinator
    limits = avoidances(exp, robots)
    if exp.get("coordinator.mode") == "centralised":
        coordinator = CentralisedCoordinator(team, slowing=slowing, period=period, avoidance=limits)
    else:
        coordinator = DecentralisedCoordinator(
            team, consistency=exp.get("coordinator.consistency"), slowing=slowing, period=period,
            avoidance=limits,
        )  # fmt: skip
    states = None
    error = exp.get("sim.initial_error")
    if error:
        states = team.displaced(fan_offsets(team.size, error))
    return team, coordinator, states


def run_team(exp: Experiment, progress: Callable[[int, int], None] | None = None) -> TeamResult:
    """Build the team and simulate it with one set of simulation options per robot.

    Args:
        exp: A team experiment.
        progress: Called as ``progress(k, N)`` during the run.

    Returns:
        The team, its log and :func:`~multi.team_log.team_metrics`.
    """
    team, coordinator, states = build_team(exp)
    plant = team_plant(exp, team, robot_options(exp, team.size))
    log = simulate_team(
        team,
        coordinator,
        plant=plant,
        dt=exp.get("sim.dt"),
        duration=exp.get("sim.duration"),
        settle=exp.get("sim.settle"),
        initial_states=states,
        progress=progress,
    )
    log.meta["experiment"] = exp.tables()
    log.meta.update(physics_figures(plant))
    figures = {**team_metrics(log), **physics_figures(plant)}
    if exp.has_section("collisions"):
        carried = (team.payload.size, log.object.pose)
        measured = clearance(team.robots, log.robots, scene_of(exp), carried=carried)
        figures.update(clearance_figures(measured))
        log.meta["clearance"] = clearance_series(measured)
    return TeamResult(exp, team, log, figures)


def fan_offsets(count: int, size: float, centre: float = 0.5, spread: float = 0.6) -> np.ndarray:
    """Base displacements of length ``size`` [m] in a fan of directions, shape (count, 2).

    Directions centre + spread (i - (count - 1) / 2) [rad]: mostly a common shift (the object
    starts off its path) with a spread (the grasps start inconsistent with one rigid body).
    """
    angles = centre + spread * (np.arange(count) - 0.5 * (count - 1))
    return size * np.column_stack([np.cos(angles), np.sin(angles)])
