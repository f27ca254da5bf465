"""The closed loop: a controller, a plant integrated exactly on the manifold, and a :class:`Log`.

The plant holds each command over one control period (zero-order hold, as a digital controller
does; the period is the step dt unless ``SimOptions.control_period`` is longer) and integrates the
unicycle and the arm exactly with ``pin.integrate``: the base moves along the arc of constant
(v, w), so its lateral velocity is zero by construction. Options (:class:`SimOptions`) feed the
controller the odometric estimate from wheel encoders (quantised, optionally noisy) instead of the
true pose, delay what it senses, add Gaussian noise on the measured pose, make the wheels slip,
add bounded disturbances on v, w and the joint rates (:mod:`wmm_pin.perturbations`) and saturate
the actuators. Every random signal comes from one generator seeded by ``SimOptions.seed`` (a fresh
seed is drawn and recorded when none is given): each perturbation draws from its own child of it,
so enabling one does not change the others' draws.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from wmm_pin import perturbations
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

#: Largest number of steps :func:`simulate` accepts by default (a guard against a dt or
#: duration that would exhaust the memory).
MAX_STEPS = 2_000_000


class SimulationError(WmmError):
    """The run could not go on (a non-finite command or state); ``log`` holds it up to there."""

    def __init__(self, message: str, log: Log) -> None:
        """Keep the partial log."""
        super().__init__(message)
        self.log = log


def _real(value: object, name: str, *, minimum: float = 0.0, strict: bool = False) -> float:
    """``value`` as a finite float >= ``minimum`` (> with ``strict``), else raise naming it."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidParameter(name, f"expected a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise InvalidParameter(name, f"must be finite, got {number}")
    if number < minimum or (strict and number == minimum):
        relation = ">" if strict else ">="
        raise InvalidParameter(name, f"must be {relation} {minimum:g}, got {number}")
    return number


@dataclass(frozen=True)
class SimOptions:
    """Sensing, actuation and disturbance options of :func:`simulate`.

    Attributes:
        encoder: When given, the controller sees the odometric estimate from wheel encoders of
            this resolution instead of the true pose.
        disturbance: Amplitudes (a_v [m/s], a_w [rad/s]) of a bounded disturbance added to the
            base velocity at the plant (motion the wheels do not measure).
        disturbance_period: Hold time of a ``"uniform"`` draw, time scale of a
            ``"random_walk"``, and hold time of a random slip draw [s].
        pose_noise: Standard deviations of Gaussian noise on the measured (x, y, phi)
            [m, m, rad].
        seed: Seed of the random generator (``None``: a fresh one, recorded in the log).
        saturate_wheels: Scale (v, w) down at the plant when a wheel would exceed its limit.
        disturbance_kind: Shape of the disturbances, one of
            :data:`~wmm_pin.perturbations.DISTURBANCE_KINDS`.
        disturbance_frequency: Frequency of a ``"sine"`` disturbance [Hz].
        joint_disturbance: Amplitude of the disturbance added to each joint rate [rad/s].
        slip: Share of the commanded wheel speed each wheel loses on the ground, in [0, 1):
            the encoders see the wheel turn, the base moves less.
        slip_spread: Extra random slip per wheel, uniform in [0, slip_spread], drawn every
            ``disturbance_period``.
        encoder_noise: Standard deviation of Gaussian noise on each encoder's angle reading,
            before quantisation [rad] (needs ``encoder``).
        wheel_speed_limit: The plant's wheel speed limit, when it differs from the robot's
            (``None``: the robot's ``max_wheel_speed``) [rad/s].
        joint_rate_limit: Largest |joint rate| the plant's joint actuators deliver (``None``:
            no limit beyond the controller's own) [rad/s].
        control_period: The controller is called every ``control_period`` and its command held
            in between (``None``: every step); a whole multiple of the step [s].
        sensing_delay: Age of the measurement the controller is given; a whole multiple of the
            step [s].
    """

    encoder: WheelEncoder | None = None
    disturbance: tuple[float, float] = (0.0, 0.0)
    disturbance_period: float = 0.1
    pose_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int | None = None
    saturate_wheels: bool = True
    disturbance_kind: str = "uniform"
    disturbance_frequency: float = 0.5
    joint_disturbance: float = 0.0
    slip: float = 0.0
    slip_spread: float = 0.0
    encoder_noise: float = 0.0
    wheel_speed_limit: float | None = None
    joint_rate_limit: float | None = None
    control_period: float | None = None
    sensing_delay: float = 0.0

    def __post_init__(self) -> None:
        """Validate every field; the error names the field at fault."""
        if self.encoder is not None and not isinstance(self.encoder, WheelEncoder):
            raise InvalidParameter("encoder", f"expected a WheelEncoder, got {self.encoder!r}")
        for name, size in (("disturbance", 2), ("pose_noise", 3)):
            raw = getattr(self, name)
            if isinstance(raw, str) or not hasattr(raw, "__len__") or len(raw) != size:
                raise InvalidParameter(name, f"expected {size} numbers, got {raw!r}")
            values = tuple(_real(v, f"{name}[{i}]") for i, v in enumerate(raw))
            object.__setattr__(self, name, values)
        positive = ("disturbance_period", "disturbance_frequency")
        for name in positive:
            object.__setattr__(self, name, _real(getattr(self, name), name, strict=True))
        for name in ("joint_disturbance", "slip", "slip_spread", "encoder_noise", "sensing_delay"):
            object.__setattr__(self, name, _real(getattr(self, name), name))
        for name in ("wheel_speed_limit", "joint_rate_limit", "control_period"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _real(getattr(self, name), name, strict=True))
        if self.slip + self.slip_spread >= 1.0:
            raise InvalidParameter(
                "slip", f"slip + slip_spread must stay below 1, got {self.slip + self.slip_spread}"
            )
        if self.encoder_noise > 0 and self.encoder is None:
            raise InvalidParameter("encoder_noise", "needs an encoder (the odometry it feeds)")
        kind = self.disturbance_kind
        if not isinstance(kind, str) or kind not in perturbations.DISTURBANCE_KINDS:
            raise InvalidParameter(
                "disturbance_kind",
                f"{self.disturbance_kind!r} is not one of "
                f"{', '.join(perturbations.DISTURBANCE_KINDS)}",
            )
        if not isinstance(self.saturate_wheels, bool):
            raise InvalidParameter(
                "saturate_wheels", f"expected true or false, got {self.saturate_wheels!r}"
            )
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0
        ):
            raise InvalidParameter("seed", f"expected an integer >= 0, got {self.seed!r}")

    def describe(self) -> dict:
        """The options as JSON-serialisable data."""
        data = asdict(self)
        data["encoder"] = None if self.encoder is None else self.encoder.ticks_per_rev
        return data


def whole_steps(value: float, dt: float, name: str) -> int:
    """``value`` [s] as a whole number of steps of ``dt`` [s], else raise naming ``name``."""
    ratio = value / dt
    if not math.isfinite(ratio) or ratio > MAX_STEPS:
        raise InvalidParameter(name, f"{value} s is more than {MAX_STEPS} steps of dt = {dt} s")
    count = round(ratio)
    if abs(count * dt - value) > 1e-9 * max(1.0, value):
        raise InvalidParameter(name, f"{value} s is not a whole number of steps of dt = {dt} s")
    return count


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
    max_steps: int = MAX_STEPS,
) -> Log:
    """Run ``controller`` on ``robot`` tracking ``trajectory``.

    Args:
        robot: The robot.
        controller: Any :class:`~wmm_pin.reference.Controller`; if it has a ``period``
            attribute, it must equal the control period (``options.control_period``, or ``dt``).
        trajectory: The reference.
        duration: Simulated time [s]; the trajectory's duration plus ``settle`` by default.
        dt: Step length [s].
        initial_state: Where the robot starts; on the reference at t = 0 by default.
        options: Sensing, actuation and disturbance options.
        settle: Time simulated after the trajectory ends when ``duration`` is not given [s].
        progress: Called as ``progress(k, N)`` about a hundred times during the run.
        max_steps: Largest number of steps to run; a longer run is refused.

    Returns:
        The log, with ``meta`` holding the parameters, the seed used and the wall time.

    Raises:
        InvalidParameter: A non-positive or non-finite ``dt`` or ``duration``, more steps than
            ``max_steps``, a controller whose period differs from the control period, a control
            period or delay that is not a whole number of steps, or no initial state for a
            reference without base fields.
        SimulationError: A non-finite command or state; its ``log`` holds the run until then.
    """
    options = options or SimOptions()
    if not isinstance(options, SimOptions):
        raise InvalidParameter("options", f"expected SimOptions, got {options!r}")
    dt = _real(dt, "dt", strict=True)
    control_period = dt if options.control_period is None else options.control_period
    every = whole_steps(control_period, dt, "control_period")
    if every < 1:
        raise InvalidParameter("control_period", f"{control_period} s is shorter than dt = {dt} s")
    delay = whole_steps(options.sensing_delay, dt, "sensing_delay")
    period = getattr(controller, "period", control_period)
    if abs(period - control_period) > 1e-12 * max(1.0, control_period):
        field = "dt" if options.control_period is None else "control_period"
        raise InvalidParameter(
            field,
            f"the control period is {control_period} s but the controller's period is {period} s",
        )
    if duration is None:
        duration = trajectory.duration + settle
    duration = _real(duration, "duration", strict=True)
    ratio = duration / dt
    steps = max(1, round(ratio)) if ratio <= max_steps else math.inf
    if steps > max_steps:
        raise InvalidParameter(
            "duration",
            f"{duration} s at dt = {dt} s is {ratio:.6g} steps, more than max_steps = {max_steps}",
        )
    wall_start = time.perf_counter()
    times = np.arange(steps + 1) * dt
    refs = trajectory.sample(times)
    if initial_state is None:
        first = refs[0]
        if first.x is None or first.q is None:
            raise InvalidParameter("initial_state", "the reference has no base pose to start on")
        initial_state = State(first.x, first.y, first.phi, first.q)
    if not isinstance(initial_state, State):
        raise InvalidParameter("initial_state", f"expected a State, got {initial_state!r}")
    robot.check_state(initial_state)

    seed = options.seed if options.seed is not None else int(np.random.SeedSequence().entropy)
    streams = np.random.default_rng(seed).spawn(5)
    rec = _Recorder(tuple(getattr(controller, "diagnostic_names", ())))
    model = robot.model
    simple_arm = robot._simple_arm
    config = robot.configuration(initial_state)
    x, y, phi = initial_state.x, initial_state.y, initial_state.phi
    q = config[4:].copy() if simple_arm else initial_state.q.copy()
    q.flags.writeable = False
    base = robot.base
    radius, track = base.wheel_radius, base.half_track
    max_wheel = base.max_wheel_speed
    if options.wheel_speed_limit is not None:
        max_wheel = options.wheel_speed_limit
    saturate = options.saturate_wheels
    odometry = encoder = None
    if options.encoder is not None:
        encoder = options.encoder
        odometry = Odometry(base, encoder, (x, y, phi))
    angle_right = angle_left = 0.0
    noise = np.asarray(options.pose_noise)
    noisy = bool(np.any(noise > 0))
    if noisy:
        noise_rows = (streams[0].normal(0.0, 1.0, (steps + 1, 3)) * noise).tolist()
    kind, hold_s = options.disturbance_kind, options.disturbance_period
    freq = options.disturbance_frequency
    disturbed = any(a > 0 for a in options.disturbance)
    if disturbed:
        base_dist = perturbations.disturbance(
            kind, options.disturbance, steps, dt, hold_s, freq, streams[1]
        ).tolist()
    joint_disturbed = options.joint_disturbance > 0 and robot.n_arm > 0
    if joint_disturbed:
        joint_dist = perturbations.disturbance(
            kind, [options.joint_disturbance] * robot.n_arm, steps, dt, hold_s, freq, streams[2]
        )
    slipping = options.slip > 0 or options.slip_spread > 0
    if slipping:
        slip_rows = perturbations.slip_factors(
            options.slip, options.slip_spread, steps, dt, hold_s, streams[3]
        ).tolist()
    encoder_noisy = options.encoder_noise > 0
    if encoder_noisy:
        reading_noise = (streams[4].normal(0.0, options.encoder_noise, (steps, 2))).tolist()
    rate_limit = options.joint_rate_limit
    plant_perturbed = disturbed or slipping
    velocity = np.zeros(model.nv)
    arm_velocity = velocity[3:]  # a view: the arm's part of the step
    stride = max(1, steps // 100)
    has_diag = bool(rec.diagnostic_names)
    t_list = times.tolist()
    rows, qs, rates, diags = rec.rows, rec.q, rec.qdot, rec.diagnostics
    history: list[tuple] = []
    integrate = pin.integrate
    diagnostics = ()
    command = None

    controller.reset(initial_state, refs[0])
    k = 0
    try:
        for k in range(steps + 1):
            if delay:
                if odometry is not None:
                    sx, sy, sphi = odometry.pose
                else:
                    sx, sy, sphi = x, y, phi
                if noisy:
                    nx, ny, nphi = noise_rows[k]
                    sx, sy, sphi = sx + nx, sy + ny, sphi + nphi
                history.append((sx, sy, sphi, q))
            if every == 1 or k % every == 0:
                if delay:
                    mx, my, mphi, mq = history[k - delay if k >= delay else 0]
                else:
                    if odometry is not None:
                        mx, my, mphi = odometry.pose
                    else:
                        mx, my, mphi = x, y, phi
                    if noisy:
                        nx, ny, nphi = noise_rows[k]
                        mx, my, mphi = mx + nx, my + ny, mphi + nphi
                    mq = q
                command = controller.command(t_list[k], State.trusted(mx, my, mphi, mq), refs[k])
                v, w, qdot = command.v, command.w, command.qdot
                right, left = (v + track * w) / radius, (v - track * w) / radius
                saturated = False
                if saturate:
                    ratio = max(abs(right), abs(left)) / max_wheel
                    if ratio > 1.0:
                        v, w, right, left = v / ratio, w / ratio, right / ratio, left / ratio
                        saturated = True
                if has_diag:
                    diagnostics = controller.diagnostics
            rows.append(
                (x, y, phi, mx, my, mphi, v, w, right, left, angle_left, angle_right, saturated)
            )
            qs.append(q)
            rates.append(qdot)
            if has_diag:
                diags.append(diagnostics)
            if progress is not None and (k % stride == 0 or k == steps):
                progress(k, steps)
            if k == steps:
                break
            # before the wheel angles, the encoders and the arm see it
            if not math.isfinite(v + w + sum(qdot.tolist())):
                raise InvalidState("command", f"is non-finite: {command}")
            if plant_perturbed:
                if slipping:
                    keep_right, keep_left = slip_rows[k]
                    ground_right, ground_left = right * keep_right, left * keep_left
                    ds = 0.5 * radius * (ground_right + ground_left) * dt
                    dphi = 0.5 * radius * (ground_right - ground_left) / track * dt
                else:
                    ds, dphi = v * dt, w * dt
                if disturbed:
                    dist_v, dist_w = base_dist[k]
                    ds += dist_v * dt
                    dphi += dist_w * dt
            else:
                ds, dphi = v * dt, w * dt
            velocity[0] = ds
            velocity[2] = dphi
            if rate_limit is None and not joint_disturbed:
                np.multiply(qdot, dt, out=arm_velocity)
            else:
                arm_velocity[:] = qdot
                if rate_limit is not None:
                    np.clip(arm_velocity, -rate_limit, rate_limit, out=arm_velocity)
                if joint_disturbed:
                    arm_velocity += joint_dist[k]
                arm_velocity *= dt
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
                if encoder_noisy:
                    noise_right, noise_left = reading_noise[k]
                    odometry.update(
                        encoder.count(angle_right + noise_right),
                        encoder.count(angle_left + noise_left),
                    )
                else:
                    odometry.update(encoder.count(angle_right), encoder.count(angle_left))
            if not math.isfinite(x + y + phi):
                raise InvalidState("state", f"became non-finite: pose ({x}, {y}, {phi}), {command}")
    except WmmError as exc:
        meta = _meta(robot, controller, trajectory, dt, options, seed, wall_start)
        log = rec.finish(robot, refs, dt, meta)
        raise SimulationError(f"simulation stopped at t = {times[k]:.6g} s: {exc}", log) from exc
    meta = _meta(robot, controller, trajectory, dt, options, seed, wall_start)
    log = rec.finish(robot, refs, dt, meta)
    log.meta["wall_s"] = time.perf_counter() - wall_start
    return log


def _meta(robot, controller, trajectory, dt, options, seed, wall_start) -> dict:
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
        "control_period": dt if options.control_period is None else options.control_period,
        "options": options.describe(),
        "seed": seed,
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
