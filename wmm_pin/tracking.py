"""End-effector tracking runs: a kinematic closed loop and the figures of a run.

:func:`track` runs any :class:`~wmm_pin.reference.Controller` against an end-effector
:class:`~wmm_pin.reference.Trajectory`, integrating the plant exactly on the manifold
(:func:`wmm_pin.kinematics.integrate`) with the command held over each step, and returns a
:class:`TrackingRun` whose :meth:`TrackingRun.figures` are the numbers ``wmm track`` reports.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_positive
from wmm_pin.kinematics import ee_position, integrate, lateral_velocity
from wmm_pin.reference import Controller, Trajectory
from wmm_pin.robot import WMM
from wmm_pin.state import State

#: Keys of :meth:`TrackingRun.figures`, in the order ``wmm track`` writes them.
FIGURE_KEYS = (
    "steady_ee_error_m",
    "max_ee_error_m",
    "time_to_1mm_s",
    "max_joint_limit_ratio",
    "max_joint_velocity_ratio",
    "max_wheel_speed_ratio",
    "lateral_velocity_residual_max",
    "steps",
    "wall_s",
    "step_us_median",
)


@dataclass(frozen=True)
class TrackingRun:
    """The arrays of one run (k samples, k - 1 steps).

    Attributes:
        t: Times, shape (k,) [s].
        ee: End-effector positions, shape (k, 3) [m].
        ee_ref: Desired positions, shape (k, 3) [m].
        base: Base poses (x, y, phi), shape (k, 3) [m, m, rad].
        q: Arm joints, shape (k, n_arm).
        commands: (v, w, qdot_arm) held over each step, shape (k - 1, 2 + n_arm).
        lateral: Lateral velocity residual of each step (eq. 7), shape (k - 1,) [m/s].
        step_s: Wall time of each controller call, shape (k - 1,) [s].
        wall_s: Wall time of the whole run [s].
        settle_from: Time after which the error counts as steady [s].
        joint_limit_ratio: Largest |q - centre| / half-range per sample, shape (k,).
        joint_velocity_ratio: Largest |qdot| / limit per step, shape (k - 1,).
        wheel_speed_ratio: Largest |wheel speed| / limit per step, shape (k - 1,).
    """

    t: np.ndarray
    ee: np.ndarray
    ee_ref: np.ndarray
    base: np.ndarray
    q: np.ndarray
    commands: np.ndarray
    lateral: np.ndarray
    step_s: np.ndarray
    wall_s: float
    settle_from: float
    joint_limit_ratio: np.ndarray
    joint_velocity_ratio: np.ndarray
    wheel_speed_ratio: np.ndarray

    @property
    def ee_error(self) -> np.ndarray:
        """|p - p_d| per sample, shape (k,) [m]."""
        return np.linalg.norm(self.ee - self.ee_ref, axis=1)

    def time_to(self, threshold: float) -> float:
        """First time after which the error stays below ``threshold`` [m] (``inf`` if never)."""
        above = np.nonzero(self.ee_error >= threshold)[0]
        if above.size == 0:
            return float(self.t[0])
        if above[-1] + 1 >= self.t.size:
            return math.inf
        return float(self.t[above[-1] + 1])

    def figures(self) -> dict[str, float | int]:
        """The run's figures, keyed as :data:`FIGURE_KEYS`.

        ``steady_ee_error_m`` is the largest error after ``settle_from``;
        ``max_joint_limit_ratio`` the largest |q - centre| / half-range over the run (at most 1
        means within limits; joints without limits count 0).
        """
        error = self.ee_error
        steady = error[self.t >= self.settle_from]
        return {
            "steady_ee_error_m": float(steady.max()) if steady.size else float("nan"),
            "max_ee_error_m": float(error.max()),
            "time_to_1mm_s": self.time_to(1e-3),
            "max_joint_limit_ratio": float(self.joint_limit_ratio.max(initial=0.0)),
            "max_joint_velocity_ratio": float(self.joint_velocity_ratio.max(initial=0.0)),
            "max_wheel_speed_ratio": float(self.wheel_speed_ratio.max(initial=0.0)),
            "lateral_velocity_residual_max": float(np.abs(self.lateral).max(initial=0.0)),
            "steps": int(self.commands.shape[0]),
            "wall_s": float(self.wall_s),
            "step_us_median": float(np.median(self.step_s) * 1e6) if self.step_s.size else 0.0,
        }


def _limit_ratios(robot: WMM) -> tuple[np.ndarray, np.ndarray]:
    limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    lower = np.where(limited, robot.q_lower, 0.0)
    upper = np.where(limited, robot.q_upper, 0.0)
    centre = 0.5 * (lower + upper)
    half = np.where(limited & (upper > lower), 0.5 * (upper - lower), np.inf)
    return centre, half


def track(
    robot: WMM,
    controller: Controller,
    trajectory: Trajectory,
    initial_state: State,
    *,
    duration: float | None = None,
    dt: float = 0.01,
    settle_from: float = 5.0,
) -> TrackingRun:
    """Run ``controller`` from ``initial_state`` along ``trajectory``.

    Args:
        robot: The robot.
        controller: Any controller (``reset`` is called first).
        trajectory: The end-effector reference (``ee`` set at every time).
        initial_state: Where the robot starts, at rest.
        duration: Length of the run [s] (default the trajectory's duration plus 3 s).
        dt: Control and integration step [s].
        settle_from: Start of the steady part of the run for ``steady_ee_error_m`` [s].

    Returns:
        The run.
    """
    dt = require_positive(dt, "dt")
    if duration is None:
        duration = trajectory.duration + 3.0
    duration = require_positive(duration, "duration")
    if settle_from < 0:
        raise InvalidParameter("settle_from", f"must be >= 0, got {settle_from}")
    robot.check_state(initial_state)
    steps = int(round(duration / dt))
    times = np.arange(steps + 1) * dt
    references = trajectory.sample(times)
    n = robot.n_arm
    ee = np.empty((steps + 1, 3))
    ee_ref = np.empty((steps + 1, 3))
    base = np.empty((steps + 1, 3))
    q = np.empty((steps + 1, n))
    commands = np.empty((steps, 2 + n))
    lateral = np.empty(steps)
    step_s = np.empty(steps)
    state = initial_state
    centre, half = _limit_ratios(robot)
    qdot_max = robot.qdot_max
    start = time.perf_counter()
    controller.reset(state, references[0])
    for k in range(steps + 1):
        ref = references[k]
        ee[k] = ee_position(robot, state)
        ee_ref[k] = ref.ee
        base[k] = state.pose
        q[k] = state.q
        if k == steps:
            break
        tick = time.perf_counter()
        command = controller.command(float(times[k]), state, ref)
        step_s[k] = time.perf_counter() - tick
        commands[k, 0], commands[k, 1], commands[k, 2:] = command.v, command.w, command.qdot
        new = integrate(robot, state, command, dt)
        lateral[k] = lateral_velocity(state, new, dt)
        state = new
    wall = time.perf_counter() - start
    joint_limit = np.abs(q - centre) / half if n else np.zeros((steps + 1, 0))
    joint_velocity = np.abs(commands[:, 2:]) / qdot_max if n else np.zeros((steps, 0))
    wheel = np.array([robot.base.wheel_speed_ratio(v, w) for v, w in commands[:, :2]])
    return TrackingRun(
        t=times,
        ee=ee,
        ee_ref=ee_ref,
        base=base,
        q=q,
        commands=commands,
        lateral=lateral,
        step_s=step_s,
        wall_s=wall,
        settle_from=settle_from,
        joint_limit_ratio=joint_limit.max(axis=1, initial=0.0),
        joint_velocity_ratio=joint_velocity.max(axis=1, initial=0.0),
        wheel_speed_ratio=wheel,
    )
