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

    n = robot.n_arm
    rng = np.random.default_rng(options.seed)
    rec = _Recorder(steps, n, tuple(getattr(controller, "diagnostic_names", ())))
    model = robot.model
    config = robot.configuration(initial_state)
    x, y, phi = initial_state.x, initial_state.y, initial_state.phi
    q = config[4:].copy() if robot._simple_arm else initial_state.q.copy()
    q.flags.writeable = False
    base = robot.base
    odometry = None
    if options.encoder is not None:
        odometry = Odometry(base, options.encoder, (x, y, phi))
    angle_right = angle_left = 0.0
    noise = np.asarray(options.pose_noise)
    noisy = bool(np.any(noise > 0))
    amp_v, amp_w = options.disturbance
    disturbed = amp_v > 0 or amp_w > 0
    hold = max(1, round(options.disturbance_period / dt))
    dist_v = dist_w = 0.0
    velocity = np.zeros(model.nv)
    stride = max(1, steps // 100)
    has_diag = rec.diagnostics.shape[1] > 0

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
            command = controller.command(float(times[k]), State.trusted(mx, my, mphi, q), ref)
            v, w, qdot = command.v, command.w, command.qdot
            saturated = False
            if options.saturate_wheels:
                ratio = base.wheel_speed_ratio(v, w)
                if ratio > 1.0:
                    v, w, saturated = v / ratio, w / ratio, True
            right, left = base.wheel_speeds(v, w)
            rec.record(k, x, y, phi, q, (mx, my, mphi), ref, v, w, qdot, right, left,
                       angle_left, angle_right, saturated)  # fmt: skip
            if has_diag:
                rec.diagnostics[k] = controller.diagnostics
            if progress is not None and k % stride == 0:
                progress(k, steps)
            if k == steps:
                break
            if disturbed:
                if k % hold == 0:
                    dist_v, dist_w = rng.uniform(-1.0, 1.0, 2) * (amp_v, amp_w)
                v_act, w_act = v + dist_v, w + dist_w
            else:
                v_act, w_act = v, w
            velocity[0] = v_act * dt
            velocity[2] = w_act * dt
            velocity[3:] = qdot
            velocity[3:] *= dt
            config = pin.integrate(model, config, velocity)
            x, y = arc_step(x, y, phi, velocity[0], velocity[2])
            config[0], config[1] = x, y
            phi += velocity[2]
            if robot._simple_arm:
                q = config[4:]
            else:
                q = robot.state(config).q.copy()
            q.flags.writeable = False
            angle_right += right * dt
            angle_left += left * dt
            if odometry is not None:
                odometry.update(
                    options.encoder.count(angle_right), options.encoder.count(angle_left)
                )
            if not math.isfinite(x + y + phi + float(velocity @ velocity)):
                raise InvalidState("state", f"became non-finite: pose ({x}, {y}, {phi}), {command}")
    except WmmError as exc:
        log = rec.finish(
            robot, k, dt, _meta(robot, controller, trajectory, dt, options, wall_start)
        )
        raise SimulationError(f"simulation stopped at t = {times[k]:.6g} s: {exc}", log) from exc
    meta = _meta(robot, controller, trajectory, dt, options, wall_start)
    log = rec.finish(robot, steps + 1, dt, meta)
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
    """Preallocated arrays the loop writes into."""

    def __init__(self, steps: int, n_arm: int, diagnostic_names: tuple[str, ...]) -> None:
        rows = steps + 1
        self.diagnostic_names = diagnostic_names
        n_diag = len(diagnostic_names)
        self.base = np.zeros((rows, 3))
        self.q = np.zeros((rows, n_arm))
        self.est = np.zeros((rows, 3))
        self.ref = np.full((rows, 5), np.nan)
        self.q_d = np.full((rows, n_arm), np.nan)
        self.ee_d = np.full((rows, 3), np.nan)
        self.cmd = np.zeros((rows, 4))  # v, w, right, left
        self.qdot = np.zeros((rows, n_arm))
        self.wheel_angles = np.zeros((rows, 2))
        self.saturated = np.zeros(rows, dtype=bool)
        self.diagnostics = np.zeros((rows, n_diag))

    def record(self, k, x, y, phi, q, est, ref: Reference, v, w, qdot, right, left,
               angle_left, angle_right, saturated) -> None:  # fmt: skip
        self.base[k] = (x, y, phi)
        self.q[k] = q
        self.est[k] = est
        if ref.x is not None:
            self.ref[k] = (ref.x, ref.y, ref.phi, ref.v, ref.w)
        if ref.q is not None:
            self.q_d[k] = ref.q
        if ref.ee is not None:
            self.ee_d[k] = ref.ee
        self.cmd[k] = (v, w, right, left)
        self.qdot[k] = qdot
        self.wheel_angles[k] = (angle_left, angle_right)
        self.saturated[k] = saturated

    def finish(self, robot: WMM, rows: int, dt: float, meta: dict) -> Log:
        """The log of the first ``rows`` samples, with errors and end-effector positions."""
        base = self.base[:rows]
        x, y, phi = base[:, 0].copy(), base[:, 1].copy(), base[:, 2].copy()
        ref = self.ref[:rows]
        x_d, y_d, phi_d = ref[:, 0], ref[:, 1], ref[:, 2]
        c, s = np.cos(phi_d), np.sin(phi_d)
        dx, dy = x - x_d, y - y_d
        q = self.q[:rows].copy()
        ee = np.empty((rows, 3))
        model, data, frame = robot.model, robot.data, robot.ee_frame_id
        for k, config in enumerate(robot.configurations(x, y, phi, q)):
            pin.forwardKinematics(model, data, config)
            ee[k] = pin.updateFramePlacement(model, data, frame).translation
        return Log(
            t=np.arange(rows) * dt,
            x=x,
            y=y,
            phi=phi,
            q=q,
            est=self.est[:rows].copy(),
            x_d=x_d.copy(),
            y_d=y_d.copy(),
            phi_d=phi_d.copy(),
            v_d=ref[:, 3].copy(),
            w_d=ref[:, 4].copy(),
            q_d=self.q_d[:rows].copy(),
            v=self.cmd[:rows, 0].copy(),
            w=self.cmd[:rows, 1].copy(),
            qdot=self.qdot[:rows].copy(),
            wheel_right=self.cmd[:rows, 2].copy(),
            wheel_left=self.cmd[:rows, 3].copy(),
            wheel_angles=self.wheel_angles[:rows].copy(),
            x_e=c * dx + s * dy,
            y_e=-s * dx + c * dy,
            phi_e=(phi - phi_d + np.pi) % TWO_PI - np.pi,
            theta_e=q - self.q_d[:rows],
            ee=ee,
            ee_d=self.ee_d[:rows].copy(),
            diagnostics=self.diagnostics[:rows].copy(),
            diagnostic_names=self.diagnostic_names,
            lateral_residual=lateral_velocities(x, y, phi, dt),
            saturated=self.saturated[:rows].copy(),
            meta=meta,
        )
