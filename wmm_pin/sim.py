"""The closed loop: a controller, a plant integrated exactly on the manifold, and a :class:`Log`.

The plant holds each command over one step of length dt (zero-order hold, as a digital
controller does) and integrates the unicycle and the arm exactly with ``pin.integrate``: the base
moves along the arc of constant (v, w), so its lateral velocity is zero by construction. Options
feed the controller the odometric estimate from wheel encoders instead of the true pose, add a
bounded random disturbance to v and w (motion the wheels do not measure, like slip) and Gaussian
noise on the measured pose; every random draw comes from one seeded generator.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from wmm_pin.errors import InvalidParameter, InvalidState, WmmError
from wmm_pin.geometry import TWO_PI
from wmm_pin.kinematics import arc_step, lateral_velocities
from wmm_pin.log import Log
from wmm_pin.metrics import metrics
from wmm_pin.odometry import Odometry, WheelEncoder
from wmm_pin.reference import Controller, Reference, Trajectory
from wmm_pin.robot import WMM
from wmm_pin.state import State

logger = logging.getLogger(__name__)

__all__ = ["Log", "SimOptions", "SimulationError", "metrics", "simulate"]


class SimulationError(WmmError):
    """The run could not go on (a non-finite command or state); ``log`` holds it up to there."""

    def __init__(self, message: str, log: Log) -> None:
        """Keep the partial log."""
        super().__init__(message)
        self.log = log


@dataclass(frozen=True)
class SimOptions:
    """Sensing and disturbance options of :func:`simulate`.

    Attributes:
        encoder: When given, the controller sees the odometric estimate from wheel encoders of
            this resolution instead of the true pose.
        disturbance: Amplitudes (a_v [m/s], a_w [rad/s]) of a random disturbance added to the
            base velocity: uniform in [-a, a], drawn anew every ``disturbance_period``.
        disturbance_period: How long each disturbance draw lasts [s].
        pose_noise: Standard deviations of Gaussian noise on the measured (x, y, phi)
            [m, m, rad].
        seed: Seed of the random generator (``None``: fresh entropy; recorded in the log).
        saturate_wheels: Scale (v, w) down at the plant when a wheel would exceed its limit.
    """

    encoder: WheelEncoder | None = None
    disturbance: tuple[float, float] = (0.0, 0.0)
    disturbance_period: float = 0.1
    pose_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int | None = None
    saturate_wheels: bool = True

    def __post_init__(self) -> None:
        """Validate: amplitudes and deviations finite and non-negative, a positive period."""
        for name, size in (("disturbance", 2), ("pose_noise", 3)):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != size or not all(math.isfinite(v) and v >= 0 for v in values):
                raise InvalidParameter(name, f"expected {size} finite values >= 0, got {values}")
            object.__setattr__(self, name, values)
        period = float(self.disturbance_period)
        if not math.isfinite(period) or period <= 0:
            raise InvalidParameter("disturbance_period", f"must be positive, got {period}")
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int)
        ):
            raise InvalidParameter("seed", f"expected an integer, got {self.seed!r}")

    def describe(self) -> dict:
        """The options as JSON-serialisable data."""
        data = asdict(self)
        data["encoder"] = None if self.encoder is None else self.encoder.ticks_per_rev
        return data


def simulate(
    robot: WMM,
    controller: Controller,
    trajectory: Trajectory,
    *,
    duration: float | None = None,
    dt: float = 1e-3,
    initial_state: State | None = None,
    options: SimOptions | None = None,
    settle: float = 2.0,
    progress: Callable[[int, int], None] | None = None,
) -> Log:
    """Run ``controller`` on ``robot`` tracking ``trajectory``.

    Args:
        robot: The robot.
        controller: Any :class:`~wmm_pin.reference.Controller`; if it has a ``period``
            attribute, it must equal ``dt``.
        trajectory: The reference.
        duration: Simulated time [s]; the trajectory's duration plus ``settle`` by default.
        dt: Step length [s].
        initial_state: Where the robot starts; on the reference at t = 0 by default.
        options: Sensing and disturbance options.
        settle: Time simulated after the trajectory ends when ``duration`` is not given [s].
        progress: Called as ``progress(k, N)`` about a hundred times during the run.

    Returns:
        The log, with ``meta`` holding the parameters and the wall time.

    Raises:
        InvalidParameter: A non-positive or non-finite ``dt`` or ``duration``, a controller whose
            period differs from ``dt``, or no initial state for a reference without base fields.
        SimulationError: A non-finite command or state; its ``log`` holds the run until then.
    """
    options = options or SimOptions()
    if not (math.isfinite(dt) and dt > 0):
        raise InvalidParameter("dt", f"must be a positive number of seconds, got {dt}")
    period = getattr(controller, "period", dt)
    if abs(period - dt) > 1e-12 * max(1.0, dt):
        raise InvalidParameter("dt", f"is {dt} s but the controller's period is {period} s")
    if duration is None:
        duration = trajectory.duration + settle
    if not (math.isfinite(duration) and duration > 0):
        raise InvalidParameter("duration", f"must be a positive number of seconds, got {duration}")
    wall_start = time.perf_counter()
    steps = max(1, round(duration / dt))
    times = np.arange(steps + 1) * dt
    refs = trajectory.sample(times)
    if initial_state is None:
        first = refs[0]
        if first.x is None or first.q is None:
            raise InvalidParameter("initial_state", "the reference has no base pose to start on")
        initial_state = State(first.x, first.y, first.phi, first.q)
    robot.check_state(initial_state)

    rng = np.random.default_rng(options.seed)
    rec = _Recorder(tuple(getattr(controller, "diagnostic_names", ())))
    model = robot.model
    simple_arm = robot._simple_arm
    config = robot.configuration(initial_state)
    x, y, phi = initial_state.x, initial_state.y, initial_state.phi
    q = config[4:].copy() if simple_arm else initial_state.q.copy()
    q.flags.writeable = False
    base = robot.base
    radius, track, max_wheel = base.wheel_radius, base.half_track, base.max_wheel_speed
    saturate = options.saturate_wheels
    odometry = encoder = None
    if options.encoder is not None:
        encoder = options.encoder
        odometry = Odometry(base, encoder, (x, y, phi))
    angle_right = angle_left = 0.0
    noise = np.asarray(options.pose_noise)
    noisy = bool(np.any(noise > 0))
    amp_v, amp_w = options.disturbance
    disturbed = amp_v > 0 or amp_w > 0
    hold = max(1, round(options.disturbance_period / dt))
    dist_v = dist_w = 0.0
    velocity = np.zeros(model.nv)
    stride = max(1, steps // 100)
    has_diag = bool(rec.diagnostic_names)
    t_list = times.tolist()
    rows, qs, rates, diags = rec.rows, rec.q, rec.qdot, rec.diagnostics
    integrate = pin.integrate

    controller.reset(initial_state, refs[0])
    k = 0
    try:
        for k in range(steps + 1):
            ref = refs[k]
            if odometry is not None:
                mx, my, mphi = odometry.pose
            else:
                mx, my, mphi = x, y, phi
            if noisy:
                nx, ny, nphi = rng.normal(0.0, 1.0, 3) * noise
                mx, my, mphi = mx + nx, my + ny, mphi + nphi
            command = controller.command(t_list[k], State.trusted(mx, my, mphi, q), ref)
            v, w, qdot = command.v, command.w, command.qdot
            right, left = (v + track * w) / radius, (v - track * w) / radius
            saturated = False
            if saturate:
                ratio = max(abs(right), abs(left)) / max_wheel
                if ratio > 1.0:
                    v, w, right, left = v / ratio, w / ratio, right / ratio, left / ratio
                    saturated = True
            rows.append(
                (x, y, phi, mx, my, mphi, v, w, right, left, angle_left, angle_right, saturated)
            )
            qs.append(q)
            rates.append(qdot)
            if has_diag:
                diags.append(controller.diagnostics)
            if progress is not None and (k % stride == 0 or k == steps):
                progress(k, steps)
            if k == steps:
                break
            if disturbed:
                if k % hold == 0:
                    dist_v, dist_w = rng.uniform(-1.0, 1.0, 2) * (amp_v, amp_w)
                ds, dphi = (v + dist_v) * dt, (w + dist_w) * dt
            else:
                ds, dphi = v * dt, w * dt
            velocity[0] = ds
            velocity[2] = dphi
            velocity[3:] = qdot
            velocity[3:] *= dt
            config = integrate(model, config, velocity)
            # the base translation from the exact arc (see kinematics.arc_step)
            x, y = arc_step(x, y, phi, ds, dphi)
            config[0] = x
            config[1] = y
            phi += dphi
            q = config[4:] if simple_arm else robot.state(config).q.copy()
            q.flags.writeable = False
            angle_right += right * dt
            angle_left += left * dt
            if odometry is not None:
                odometry.update(encoder.count(angle_right), encoder.count(angle_left))
            if not math.isfinite(x + y + phi + float(velocity @ velocity)):
                raise InvalidState("state", f"became non-finite: pose ({x}, {y}, {phi}), {command}")
    except WmmError as exc:
        meta = _meta(robot, controller, trajectory, dt, options, wall_start)
        log = rec.finish(robot, refs, dt, meta)
        raise SimulationError(f"simulation stopped at t = {times[k]:.6g} s: {exc}", log) from exc
    log = rec.finish(robot, refs, dt, _meta(robot, controller, trajectory, dt, options, wall_start))
    log.meta["wall_s"] = time.perf_counter() - wall_start
    return log


def _meta(robot, controller, trajectory, dt, options, wall_start) -> dict:
    gains = getattr(controller, "gains", None)
    return {
        "robot": robot.name,
        "urdf": robot.source,
        "controller": type(controller).__name__,
        "gains": asdict(gains)
        if gains is not None and hasattr(gains, "__dataclass_fields__")
        else None,
        "trajectory": type(trajectory).__name__,
        "trajectory_duration_s": float(trajectory.duration),
        "dt": dt,
        "options": options.describe(),
        "wall_s": time.perf_counter() - wall_start,
    }


class _Recorder:
    """Lists the loop appends to (cheaper than writing numpy rows), turned into a Log at the end."""

    def __init__(self, diagnostic_names: tuple[str, ...]) -> None:
        self.diagnostic_names = diagnostic_names
        self.rows: list[tuple] = []
        self.q: list[np.ndarray] = []
        self.qdot: list[np.ndarray] = []
        self.diagnostics: list[list[float]] = []

    def finish(self, robot: WMM, refs: list[Reference], dt: float, meta: dict) -> Log:
        """The log of the samples recorded, with errors and end-effector positions."""
        n = len(self.rows)
        rows = np.array(self.rows, dtype=float).reshape(n, 13)
        x, y, phi = rows[:, 0].copy(), rows[:, 1].copy(), rows[:, 2].copy()
        nan = float("nan")
        refs = refs[:n]
        ref = np.array(
            [(r.x, r.y, r.phi, r.v, r.w) if r.x is not None else (nan,) * 5 for r in refs]
        ).reshape(n, 5)
        arm = robot.n_arm
        q = np.array(self.q, dtype=float).reshape(n, arm)
        q_d = np.array(
            [r.q if r.q is not None else np.full(arm, nan) for r in refs], dtype=float
        ).reshape(n, arm)
        ee_d = np.array(
            [r.ee if r.ee is not None else np.full(3, nan) for r in refs], dtype=float
        ).reshape(n, 3)
        x_d, y_d, phi_d = ref[:, 0], ref[:, 1], ref[:, 2]
        c, s = np.cos(phi_d), np.sin(phi_d)
        dx, dy = x - x_d, y - y_d
        ee = np.empty((n, 3))
        model, data, frame = robot.model, robot.data, robot.ee_frame_id
        for k, config in enumerate(robot.configurations(x, y, phi, q)):
            pin.forwardKinematics(model, data, config)
            ee[k] = pin.updateFramePlacement(model, data, frame).translation
        return Log(
            t=np.arange(n) * dt,
            x=x,
            y=y,
            phi=phi,
            q=q,
            est=rows[:, 3:6].copy(),
            x_d=x_d.copy(),
            y_d=y_d.copy(),
            phi_d=phi_d.copy(),
            v_d=ref[:, 3].copy(),
            w_d=ref[:, 4].copy(),
            q_d=q_d,
            v=rows[:, 6].copy(),
            w=rows[:, 7].copy(),
            qdot=np.array(self.qdot, dtype=float).reshape(n, arm),
            wheel_right=rows[:, 8].copy(),
            wheel_left=rows[:, 9].copy(),
            wheel_angles=rows[:, 10:12].copy(),
            x_e=c * dx + s * dy,
            y_e=-s * dx + c * dy,
            phi_e=(phi - phi_d + np.pi) % TWO_PI - np.pi,
            theta_e=q - q_d,
            ee=ee,
            ee_d=ee_d,
            diagnostics=np.array(self.diagnostics, dtype=float).reshape(
                n, len(self.diagnostic_names)
            ),
            diagnostic_names=self.diagnostic_names,
            lateral_residual=lateral_velocities(x, y, phi, dt),
            saturated=rows[:, 12].astype(bool),
            meta=meta,
        )
