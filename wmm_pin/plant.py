r"""Plants: what the robot's body does with a command, and what its sensors report.

The simulation loops (:func:`wmm_pin.sim.simulate` for one robot, :mod:`multi.team_sim` for a
team) only ever talk to a :class:`Plant`: they reset it, hand it each command with the step
length, read its true state for the log and give the controller what it measures. Any object
with these members is a plant; :class:`KinematicPlant` is the exact kinematic model, and a
physics engine's plant slots in the same way.

:class:`KinematicPlant` holds each command over the step and integrates the unicycle and the arm
exactly: the base moves along the arc of constant (v, w) (the exponential of SE(2), so its
lateral velocity is zero by construction), each arm joint by ``qdot dt`` (exact for the arm's
one-degree-of-freedom joints, the same as ``pin.integrate`` on their manifolds). On the way it
applies what :class:`~wmm_pin.sim_options.SimOptions` asks for: wheel-speed saturation through
:meth:`~wmm_pin.base.DiffDriveBase.saturate` (the plant's own limit when it differs from the
robot's), wheel slip, bounded disturbances on (v, w) and the joint rates, a joint-rate limit.
"""

from __future__ import annotations

import functools
import itertools
import math
import operator
from collections.abc import Callable, Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from wmm_pin import perturbations
from wmm_pin.base import DiffDriveBase
from wmm_pin.errors import InvalidParameter, InvalidState
from wmm_pin.geometry import arc_step, clamp_each
from wmm_pin.robot import WMM
from wmm_pin.sensing import Sensors
from wmm_pin.sim_options import SimOptions
from wmm_pin.state import Command, State, frozen_floats


class Applied(NamedTuple):
    """What the actuators did over the last step.

    Attributes:
        v: Forward speed commanded to the wheels (after saturation) [m/s].
        w: Yaw rate commanded to the wheels [rad/s].
        wheel_left: Left wheel speed (eq. 15) [rad/s].
        wheel_right: Right wheel speed [rad/s].
        saturated: Whether the plant scaled (v, w) down to its wheel limit.
    """

    v: float
    w: float
    wheel_left: float
    wheel_right: float
    saturated: bool


def unapplied(robot: WMM, command: Command) -> Applied:
    """A command as the robot's wheels would take it, unsaturated (the last sample of a run)."""
    left, right = robot.base.wheel_speeds(command.v, command.w)
    return Applied(command.v, command.w, left, right, False)


@runtime_checkable
class Plant(Protocol):
    """One robot's body, as the simulation loops see it.

    Attributes:
        robot: The robot it simulates.
        options: Its perturbation, sensing and control-period options.
        seed: The seed its random signals were drawn from at the last :meth:`reset`.
        state: The true state now.
        applied: What the actuators did over the last step.
        wheel_angles: (left, right) wheel angles since the reset [rad], positive forward.
    """

    @property
    def robot(self) -> WMM:
        """The robot."""
        ...

    @property
    def options(self) -> SimOptions:
        """Perturbation, sensing and control-period options."""
        ...

    @property
    def seed(self) -> int:
        """The seed of the last reset."""
        ...

    @property
    def state(self) -> State:
        """The true state now."""
        ...

    @property
    def applied(self) -> Applied:
        """What the actuators did over the last step."""
        ...

    @property
    def wheel_angles(self) -> tuple[float, float]:
        """(left, right) wheel angles since the reset [rad]."""
        ...

    def reset(self, state: State, rng: np.random.Generator | None = None) -> None:
        """Place the robot at ``state`` at rest; random signals from ``rng`` (or the seed)."""
        ...

    def step(self, command: Command, dt: float) -> State:
        """Hold ``command`` for ``dt`` seconds; return the true state at the end."""
        ...

    def measure(self) -> State:
        """What the sensors report now (odometric pose, joint positions)."""
        ...

    def describe(self) -> dict:
        """The plant's kind and parameters, JSON-serialisable (for the log's meta)."""
        ...


def seeded(options: SimOptions, rng: np.random.Generator | None) -> tuple[int, np.random.Generator]:
    """The seed and generator of a run: ``rng`` when given, else ``options.seed`` (or a fresh one).

    A seed drawn here is returned so that the log can record it.
    """
    if rng is not None:
        seed = int(rng.integers(0, 2**63 - 1))
    elif options.seed is not None:
        seed = options.seed
    else:
        seed = int(np.random.SeedSequence().entropy)  # type: ignore[arg-type]
    return seed, np.random.default_rng(seed)


class KinematicPlant:
    """The exact kinematic model of a WMM (see the module docstring); a :class:`Plant`.

    Args:
        robot: The robot.
        options: Perturbations and sensing (defaults: none).
    """

    def __init__(self, robot: WMM, options: SimOptions | None = None) -> None:
        """Set up; call :meth:`reset` before the first step."""
        options = options or SimOptions()
        if not isinstance(options, SimOptions):
            raise InvalidParameter("options", f"expected SimOptions, got {options!r}")
        self.robot = robot
        self.options = options
        base = robot.base
        limit = base.max_wheel_speed
        if options.wheel_speed_limit is not None:
            limit = options.wheel_speed_limit
        #: The wheel geometry and the limit the plant saturates at.
        self.base = DiffDriveBase(base.wheel_radius, base.half_track, limit)
        self.sensors = Sensors(robot, options)
        self._sensed = not self.sensors.exact
        self.seed = 0
        self.t = 0.0
        self.state = robot.neutral_state()
        self._arm_shape = (robot.n_arm,)
        self._q: Sequence[float] = self.state.q.tolist()  # the joints as floats (the hot loop's)
        self._frozen = frozen_floats(robot.n_arm)
        self.applied = Applied(0.0, 0.0, 0.0, 0.0, False)
        self.wheel_angles = (0.0, 0.0)
        self._disturbance: perturbations.Signal | None = None
        self._joint_disturbance: perturbations.Signal | None = None
        self._slip: perturbations.Signal | None = None
        self._perturbed = False  # any of the three, or a joint-rate limit (set at reset)
        #: The wheel speed beyond which the plant scales (v, w) down (inf: it does not).
        self._saturate_at = limit if options.saturate_wheels else math.inf

    def reset(self, state: State, rng: np.random.Generator | None = None) -> None:
        """Place the robot at ``state`` at rest, wheels at 0; draw every random signal anew.

        Each perturbation and the sensors draw from their own child of the run's generator, so
        enabling one does not change the draws of the others.
        """
        self.robot.check_state(state)
        options = self.options
        self.seed, generator = seeded(options, rng)
        streams = generator.spawn(4)
        self._disturbance = self._joint_disturbance = self._slip = None
        kind, period = options.disturbance_kind, options.disturbance_period
        frequency = options.disturbance_frequency
        if any(a > 0 for a in options.disturbance):
            self._disturbance = perturbations.disturbance(
                kind, options.disturbance, period, frequency, streams[0]
            )
        if options.joint_disturbance > 0 and self.robot.n_arm > 0:
            amplitudes = [options.joint_disturbance] * self.robot.n_arm
            self._joint_disturbance = perturbations.disturbance(
                kind, amplitudes, period, frequency, streams[1]
            )
        if options.slip > 0 or options.slip_spread > 0:
            self._slip = perturbations.slip_factors(
                options.slip, options.slip_spread, period, streams[2]
            )
        self._perturbed = (
            self._disturbance is not None
            or self._joint_disturbance is not None
            or self._slip is not None
            or options.joint_rate_limit is not None
        )
        self.t = 0.0
        self.state = state
        self._q = state.q.tolist()
        self.applied = Applied(0.0, 0.0, 0.0, 0.0, False)
        self.wheel_angles = (0.0, 0.0)
        self.sensors.reset(state, streams[3])

    def step(self, command: Command, dt: float) -> State:
        """Hold ``command`` for ``dt`` [s] and return the true state at the end.

        Raises:
            InvalidState: A non-finite command, a command of the wrong size, or a state that
                became non-finite.
        """
        qdot = command.qdot
        if qdot.shape != self._arm_shape:
            raise InvalidState(
                "command.qdot",
                f"has {qdot.shape[0]} entries, the robot has {self._arm_shape[0]} joints",
            )
        state = self.state
        x, y, phi, q_next, self.wheel_angles, applied = kinematic_step(
            self.base, self._saturate_at, self._perturb if self._perturbed else None,
            state.x, state.y, state.phi, self._q, self.wheel_angles, command.v, command.w,
            qdot.tolist(), dt, command,
        )  # fmt: skip
        self.applied = tuple.__new__(Applied, applied)
        self.t += dt
        self._q = q_next
        self.state = State.trusted(x, y, phi, self._frozen(*q_next))
        if self._sensed:
            self.sensors.sense(self.t, self.state, self.wheel_angles)
        return self.state

    def float_step(self) -> FloatStep | None:
        """The step over floats, for the fused loop of :func:`wmm_pin.sim.simulate`.

        ``step(x, y, phi, q, wheel_angles, v, w, qdot, dt)`` is :meth:`step` from the state
        and the command as floats (``q`` and ``qdot`` of the arm's size): it returns
        ``(x, y, phi, q, wheel_angles, applied)`` at the end and changes nothing; the loop
        hands the last of them to :meth:`float_settle`.

        Returns:
            The step, or ``None`` when the plant perturbs the motion or its sensors are not
            exact (the fused loop gives the controller the true state), or a subclass has its
            own :meth:`step` or :meth:`measure` (the fused loop would skip them).
        """
        own = type(self)
        if own.step is not KinematicPlant.step or own.measure is not KinematicPlant.measure:
            return None
        if self._perturbed or self._sensed:
            return None
        return functools.partial(kinematic_step, self.base, self._saturate_at, None)

    def float_settle(
        self,
        state: tuple[float, float, float, Sequence[float]],
        wheel_angles: tuple[float, float],
        applied: AppliedFields,
        steps: int,
        dt: float,
    ) -> None:
        """Take the state ``steps`` calls of :meth:`float_step`'s step of ``dt`` reached."""
        x, y, phi, q = state
        # as many additions as :meth:`step` makes, in order (the same float)
        self.t = functools.reduce(operator.add, itertools.repeat(dt, steps), self.t)
        self._q = q
        self.state = State.trusted(x, y, phi, self._frozen(*q))
        self.wheel_angles = wheel_angles
        self.applied = tuple.__new__(Applied, applied)

    def _perturb(
        self, v: float, w: float, left: float, right: float, rates: list[float], dt: float
    ) -> tuple[float, float, list[float]]:
        """Slip, disturbances and the joint-rate limit over one step: (ds, dphi, joint rates)."""
        base, t = self.base, self.t
        if self._slip is not None:
            keep_left, keep_right = self._slip.sample(t, dt)
            ds, dphi = base.body_velocity(left * keep_left, right * keep_right)
            ds, dphi = ds * dt, dphi * dt
        else:
            ds, dphi = v * dt, w * dt
        if self._disturbance is not None:
            dist_v, dist_w = self._disturbance.sample(t, dt)
            ds += dist_v * dt
            dphi += dist_w * dt
        limit = self.options.joint_rate_limit
        if limit is not None:
            rates = clamp_each(rates, limit)
        if self._joint_disturbance is not None:
            extra = self._joint_disturbance.sample(t, dt)
            rates = [r + e for r, e in zip(rates, extra, strict=True)]
        return ds, dphi, rates

    def measure(self) -> State:
        """The sensors' reading (see :class:`~wmm_pin.sensing.Sensors`); the truth without any."""
        return self.sensors.measured() if self._sensed else self.state

    def describe(self) -> dict:
        """``{"plant": "kinematic", "options": ...}``."""
        return {"plant": "kinematic", "options": self.options.describe()}


#: The fields of :class:`Applied` as a plain tuple (v, w, left, right, saturated).
AppliedFields = tuple[float, float, float, float, bool]
#: What :func:`kinematic_step` returns: (x, y, phi, q, wheel_angles, applied).
Moved = tuple[float, float, float, tuple[float, ...], tuple[float, float], AppliedFields]
#: ``step(x, y, phi, q, wheel_angles, v, w, qdot, dt)``: see :meth:`KinematicPlant.float_step`.
FloatStep = Callable[..., Moved]


def kinematic_step(
    base: DiffDriveBase,
    saturate_at: float,
    perturb: Callable[..., tuple[float, float, list[float]]] | None,
    x: float,
    y: float,
    phi: float,
    q: Sequence[float],
    wheel_angles: tuple[float, float],
    v: float,
    w: float,
    rates: Sequence[float],
    dt: float,
    command: Command | None = None,
) -> Moved:
    """One step of :class:`KinematicPlant` over floats; the plant's state is not touched.

    Args:
        base: The wheels and the limit the plant saturates at.
        saturate_at: The wheel speed beyond which (v, w) is scaled down (inf: never).
        perturb: ``(v, w, left, right, rates, dt) -> (ds, dphi, rates)`` (slip, disturbances,
            joint-rate limit), or ``None`` for none.
        x: Base x [m].
        y: Base y [m].
        phi: Base heading [rad].
        q: Arm joints, as floats (the size of ``rates``).
        wheel_angles: (left, right) wheel angles [rad].
        v: Commanded forward speed [m/s].
        w: Commanded yaw rate [rad/s].
        rates: Commanded joint rates.
        dt: Step length [s].
        command: The command, for the error's message (else one made of v, w and rates).

    Returns:
        (x, y, phi, q, wheel_angles, applied) at the end of the step, ``applied`` the fields
        of :class:`Applied` as a plain tuple.

    Raises:
        InvalidState: A non-finite command, or a state that became non-finite.
    """
    left, right = base.wheel_speeds(v, w)
    saturated = False
    top = saturate_at
    applied_v, applied_w = v, w
    if not (-top <= left <= top and -top <= right <= top):  # (inf when not saturating)
        applied_v, applied_w = base.saturate(v, w)
        left, right = base.wheel_speeds(applied_v, applied_w)
        saturated = True
    moved = rates
    if perturb is not None:
        ds, dphi, moved = perturb(applied_v, applied_w, left, right, rates, dt)
    else:
        ds, dphi = applied_v * dt, applied_w * dt
    # q + rate * dt joint by joint, in C (sizes checked by the caller; a comprehension over a
    # zip costs twice as much)
    q_next = tuple(map(operator.add, q, map(operator.mul, moved, itertools.repeat(dt))))
    finite = math.isfinite(ds + dphi)
    if finite:
        x, y = arc_step(x, y, phi, ds, dphi)
        phi = phi + dphi
        finite = math.isfinite(x + y + phi + sum(q_next))
    if not finite:
        if command is None:
            command = Command.trusted(v, w, np.array(rates, dtype=float))
        raise InvalidState("command", f"is non-finite or drove the state so: {command}")
    angle_left, angle_right = wheel_angles
    return (
        x, y, phi, q_next, (angle_left + left * dt, angle_right + right * dt),
        (applied_v, applied_w, left, right, saturated),
    )  # fmt: skip
