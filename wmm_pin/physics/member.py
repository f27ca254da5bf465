"""One robot of a physics world as the loops see it: commands in, state and readings out.

:class:`WorldRobot` turns a :class:`~wmm_pin.state.Command` into servo setpoints and reads the
robot's state back, for :class:`~wmm_pin.physics.MujocoPlant` (a world of one) and a team's
MuJoCo plant (a world of several robots and their object). Per command:

- **Wheels.** (v, w) become wheel speeds (eq. 15), scaled down to the wheel speed limit as the
  kinematic plant does (``SimOptions.saturate_wheels``, ``wheel_speed_limit``), and are the
  setpoints of the wheel velocity servos; the floor decides how far the base goes.
- **Arm.** The joint rates (clipped to ``SimOptions.joint_rate_limit``) are integrated into a
  position setpoint, kept within the servo's saturation band of the measured position (anti
  wind-up) and the joint limits; the servo tracks it with the rates as velocity setpoint, plus
  the arm's gravity torques from the robot's Pinocchio model when gravity compensation is on.

Per step, the true state is read off the free base (position and yaw of the base link) and the
arm joints; the wheel angles from the wheel joints feed the same
:class:`~wmm_pin.sensing.Sensors` as the kinematic plant (odometry, noise, delay), so the
odometry sees what the wheels did, slip included. A base leaning more than :data:`TIPPED_DEG`
(after settling, or at any step) has tipped over: a ``PhysicsModelError``, not a run on its side.
The kinematic plant's invented perturbations
(``slip``, ``slip_spread``, ``disturbance``, ``joint_disturbance``) have no place here: the
floor's friction is :attr:`~wmm_pin.physics.PhysicsOptions.friction`, and asking for them is
an error.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from wmm_pin.base import DiffDriveBase
from wmm_pin.errors import InvalidState, PhysicsModelError
from wmm_pin.geometry import clamp_each
from wmm_pin.physics.options import check_options
from wmm_pin.plant import Applied
from wmm_pin.robot import WMM
from wmm_pin.sensing import Sensors
from wmm_pin.sim_options import SimOptions
from wmm_pin.state import Command, State

if TYPE_CHECKING:
    from wmm_pin.physics.world import World

#: Deepest a robot may start inside an obstacle, after settling, before it is refused [m].
START_OVERLAP = 0.005
#: A base leaning more than this from the vertical has tipped over (the floor is flat) [deg].
TIPPED_DEG = 30.0
COS_TIPPED = math.cos(math.radians(TIPPED_DEG))


def _weighs(member: WorldRobot, robot: WMM) -> bool:
    """Whether gravity loads the arm's joints at all (not when they all turn about the vertical).

    Checked at the ready posture and a few random ones (seeded: the same answer every time).
    """
    rng = np.random.default_rng(0)
    lower = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    upper = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    postures = [robot.ready_state().q] + [rng.uniform(lower, upper) for _ in range(3)]
    member._gravity = True
    return any(float(np.abs(member._gravity_torques(q)).max(initial=0.0)) > 1e-9 for q in postures)


class WorldRobot:
    """Robot ``index`` of ``world`` (see the module docstring).

    Args:
        world: The compiled world.
        index: The robot's index in it.
        robot: The robot.
        options: Its sensing options and wheel and joint-rate limits.
    """

    def __init__(self, world: World, index: int, robot: WMM, options: SimOptions) -> None:
        """Set up; :meth:`place` and :meth:`start` before the first step."""
        check_options(options)
        self.world, self.index = world, index
        self.robot, self.options = robot, options
        parts = world.parts[index]
        self.parts = parts
        base = robot.base
        limit = options.wheel_speed_limit or base.max_wheel_speed
        #: The wheel geometry and the speed limit the plant saturates at.
        self.base = DiffDriveBase(base.wheel_radius, base.half_track, limit)
        self.sensors = Sensors(robot, options)
        self._sensed = not self.sensors.exact
        sign = {w.joint: float(w.sign) for w in robot.wheels}
        self._signs = [sign[joint] for joint in parts.wheel_joints]  # the driven pair's
        self._pin_data = robot.model.createData()
        self._config = robot.configuration(robot.neutral_state())
        self._simple_arm = all(n == 1 for n in robot.arm_nq)
        self._no_torques = np.zeros(robot.n_arm)
        model = robot.model
        self._arm_v = np.array(
            [model.idx_vs[model.getJointId(n)] for n in robot.arm_joints], dtype=int
        )
        self._gravity = parts.gravity_compensation and _weighs(self, robot)
        # every servo (two wheels, then the arm joints) as one vector of joint coordinates
        kp = np.array([parts.wheel_kp, parts.wheel_kp, *parts.arm_kp])
        effort = np.array([*parts.wheel_effort, *parts.arm_effort])
        with np.errstate(divide="ignore", invalid="ignore"):
            band = np.where(kp > 0, effort / kp, np.inf)  # each servo's saturation band
        lower = [-math.inf, -math.inf, *robot.q_lower.tolist()]
        upper = [math.inf, math.inf, *robot.q_upper.tolist()]
        #: (band, lower, upper) of each servo
        self._servo_limits = tuple(zip(band.tolist(), lower, upper, strict=True))
        count = 2 + robot.n_arm
        self._joint_values = [0.0] * count  # measured wheel (joint) angles and arm joints
        self._targets = [0.0] * count  # the servos' integrated targets
        # the servos' setpoints are views of MuJoCo's ctrl: written in place, never copied
        controls = world.controls(index)
        self._controls = controls
        self._setpoints = controls[:, 0]  # position setpoints
        self._rates = controls[:, 1]  # velocity setpoints: the commanded rates
        self._feed = controls[2:, 2]  # the arm's feed-forward (gravity) torques
        self._wheel_controls = controls[:2, :2]  # the wheels' (position, velocity) setpoints
        self._wheel_joints = (0.0, 0.0)  # the wheel joints' angles now [rad]
        ids = world.robots[index]
        self._qpos, self._qvel = world.data.qpos, world.data.qvel
        self._read_at = ids.positions
        #: The root body's origin in the base frame, (x, y) [m] (the free joint moves the root).
        self._root_offset = parts.root_offset[:2]
        self._wheel_v = (int(ids.wheel_v[0]), int(ids.wheel_v[1]))
        self._arm_shape = (robot.n_arm,)
        self._wheel_zero = [0.0, 0.0]
        self._substep = world.timestep
        self._spans(self._substep)
        self.seed = 0
        self.t = 0.0
        self.state = robot.neutral_state()
        self.applied = Applied(0.0, 0.0, 0.0, 0.0, False)
        self.wheel_angles = (0.0, 0.0)
        #: Largest |wheel servo torque| seen at the end of a step since the start [N m].
        self.peak_wheel_torque = 0.0

    def place(self, state: State) -> None:
        """Put the robot at ``state``, at rest, its servos holding it (before the world settles)."""
        self.robot.check_state(state)
        self.state = state
        q = np.array(state.q, dtype=float)
        self.world.place_robot(self.index, state.pose, q)
        self._joint_values = [0.0, 0.0, *q.tolist()]
        self._wheel_joints = (0.0, 0.0)
        self._targets = list(self._joint_values)
        controls = self._controls
        controls[:, 0] = self._targets
        controls[:, 1] = 0.0
        controls[:2, 2] = 0.0
        controls[2:, 2] = self._gravity_torques(q)

    def start(self, seed: int, rng: np.random.Generator) -> None:
        """Take the settled robot as the state at t = 0, wheels at 0; sensors from ``rng``."""
        self.seed = seed
        self.t = 0.0
        self._wheel_zero = [float(a) for a in self.world.wheel_angles(self.index)]
        self.applied = Applied(0.0, 0.0, 0.0, 0.0, False)
        self.peak_wheel_torque = 0.0
        self.state = self._read()
        self._targets = list(self._joint_values)
        self.sensors.reset(self.state, rng)
        self.check_clear("after settling")

    def check_clear(self, when: str = "as placed") -> None:
        """Refuse a robot inside an obstacle or another robot by more than :data:`START_OVERLAP`.

        Its contacts now. The plants check once as placed (an arm placed in an obstacle would
        be pushed out while it settles) and once settled (a base that sank into one).

        Raises:
            PhysicsModelError: The robot is inside an obstacle or a robot, named with the depth.
        """
        inside = self.world.contact_with(self.index, START_OVERLAP)
        if inside is not None:
            robot = inside[0].startswith("robot ")  # (an obstacle's name is quoted)
            clear = "the other robots" if robot else "the scene's obstacles"
            raise PhysicsModelError(
                f"{self._called()} starts inside {inside[0]} (by {inside[1] * 1e3:.0f} mm "
                f"{when}): place it clear of {clear}"
            )

    def command(self, command: Command, dt: float) -> None:
        """Set the servos for holding ``command`` over the coming ``dt`` [s].

        Raises:
            InvalidState: A command of the wrong size.
        """
        qdot = command.qdot
        if qdot.shape != self._arm_shape:
            raise InvalidState(
                "command.qdot",
                f"has {qdot.shape[0]} entries, the robot has {self._arm_shape[0]} joints",
            )
        v, w, base = command.v, command.w, self.base
        left, right = base.wheel_speeds(v, w)
        saturated = False
        if self.options.saturate_wheels and max(abs(left), abs(right)) > base.max_wheel_speed:
            v, w = base.saturate(v, w)
            left, right = base.wheel_speeds(v, w)
            saturated = True
        self.applied = tuple.__new__(Applied, (v, w, left, right, saturated))
        # each servo tracks a ramp, target + rate t, integrated from the commanded rate: its
        # position setpoint is the ramp's mean at the ends of the physics steps (the discrete
        # integrator takes a servo's position and velocity terms at the end of each step), and
        # the ramp's end stays within the servo's saturation band of the measured position
        # (anti wind-up) and within the joint limits. Floats: a handful of servos costs less
        # so than in numpy; the setpoints are then written into MuJoCo's ctrl in one go each.
        if dt != self._dt:
            self._spans(dt)
        mean = self._mean
        arm = qdot.tolist()
        limit = self.options.joint_rate_limit
        if limit is not None:
            arm = clamp_each(arm, limit)
        rates = [self._signs[0] * left, self._signs[1] * right, *arm]
        setpoints, targets = [], []
        for rate, target, joint, (band, low, high) in zip(
            rates, self._targets, self._joint_values, self._servo_limits, strict=True
        ):
            setpoints.append(target + rate * mean)
            lag = target - joint  # the lag, at most the band
            if lag < -band:
                lag = -band
            if lag > band:
                lag = band
            target = joint + lag + rate * dt
            if target < low:
                target = low
            if target > high:
                target = high
            targets.append(target)
        self._targets = targets
        self._setpoints[:] = setpoints
        self._rates[:] = rates
        if self._gravity:
            self._feed[...] = self._gravity_torques(self.state.q)

    def _spans(self, dt: float) -> None:
        """The control step ``dt`` [s] and the ramp's mean offset over it."""
        self._dt = dt
        self._mean = 0.5 * (dt + self._substep)

    def update(self, dt: float) -> State:
        """Read the state after the world took its steps over ``dt`` [s]; feed the sensors.

        Raises:
            PhysicsModelError: The simulation blew up (a non-finite state).
        """
        self.t += dt
        self.state = self._read()
        torque = self.wheel_torque()
        if torque > self.peak_wheel_torque:
            self.peak_wheel_torque = torque
        if self._sensed:
            self.sensors.sense(self.t, self.state, self.wheel_angles)
        return self.state

    def wheel_torque(self) -> float:
        """Largest |torque| the wheel servos applied over the last physics step [N m].

        The discrete integrator takes a servo's terms at the end of the step, so this is
        kp (setpoint - angle) + kv (rate setpoint - rate) with the angles and rates at the end,
        clamped to the torque limit (MuJoCo's ``actuator_force`` holds the terms at its start).
        """
        parts, qvel = self.parts, self._qvel
        kp, kv, (left_limit, right_limit) = parts.wheel_kp, parts.wheel_kv, parts.wheel_effort
        left_angle, right_angle = self._wheel_joints
        (left_setpoint, left_rate), (right_setpoint, right_rate) = self._wheel_controls.tolist()
        left_v, right_v = self._wheel_v
        left = kp * (left_setpoint - left_angle) + kv * (left_rate - qvel.item(left_v))
        right = kp * (right_setpoint - right_angle) + kv * (right_rate - qvel.item(right_v))
        return max(min(abs(left), left_limit), min(abs(right), right_limit))

    def measure(self) -> State:
        """The sensors' reading (see :class:`~wmm_pin.sensing.Sensors`); the truth without any."""
        return self.sensors.measured() if self._sensed else self.state

    def step(self, command: Command, dt: float) -> State:
        """Not for a robot of a shared world: its world steps every robot at once.

        Raises:
            PhysicsModelError: Always; step the team's plant instead.
        """
        raise PhysicsModelError("a robot of a shared physics world steps with its world")

    def reset(self, state: State, rng: np.random.Generator | None = None) -> None:
        """Not for a robot of a shared world: its world resets every robot at once.

        Raises:
            PhysicsModelError: Always; reset the team's plant instead.
        """
        raise PhysicsModelError("a robot of a shared physics world resets with its world")

    def describe(self) -> dict:
        """The robot's options, gains and limits, JSON-serialisable."""
        return {"options": self.options.describe(), **self.parts.describe()}

    def _read(self) -> State:
        """The state and the wheel angles from the world's positions (one gather of qpos)."""
        values = self._qpos[self._read_at]  # a fresh array: x, y, quaternion, wheels, arm
        x, y, qw, qx, qy, qz, left, right, *arm = floats = values.tolist()
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        previous = self.state.phi
        phi = previous + math.remainder(yaw - previous, 2.0 * math.pi)  # unwrapped
        ox, oy = self._root_offset
        if ox or oy:  # the root body's origin is off the base frame's
            c, s = math.cos(yaw), math.sin(yaw)
            x, y = x - (c * ox - s * oy), y - (s * ox + c * oy)
        if not math.isfinite(x + y + phi + left + right + sum(arm)):
            raise PhysicsModelError("the physics simulation became non-finite")
        upright = 1.0 - 2.0 * (qx * qx + qy * qy)  # the base z axis's vertical part
        if upright < COS_TIPPED:
            self._tipped(upright)
        values.setflags(write=False)  # the state's q is a view of it
        self._joint_values = floats[6:]
        self._wheel_joints = (left, right)
        zero, signs = self._wheel_zero, self._signs
        self.wheel_angles = ((left - zero[0]) * signs[0], (right - zero[1]) * signs[1])
        return State.trusted(x, y, phi, values[8:])

    def _tipped(self, upright: float) -> None:
        tilt = math.degrees(math.acos(max(-1.0, upright)))
        touching = self.world.contact_with(self.index)
        cause = (
            f"it touches {touching[0]}: keep it clear (collision avoidance)"
            if touching is not None
            else "support it better ([physics] casters) or load it less"
        )
        raise PhysicsModelError(
            f"{self._called()} tipped over: its base leans {tilt:.0f} deg from the vertical "
            f"(more than {TIPPED_DEG:.0f}); the controllers need it upright; {cause}"
        )

    def _called(self) -> str:
        """The robot in a message: its name, and its index in a world of several."""
        name = repr(self.robot.name)
        return f"robot {self.index} ({name})" if len(self.world.parts) > 1 else name

    def _gravity_torques(self, q: np.ndarray) -> np.ndarray:
        """The arm joints' gravity torques at ``q`` (zero when compensation is off)."""
        if not self._gravity:
            return self._no_torques
        config = self._config
        if self._simple_arm:
            config[4:] = q
        else:
            config = self.robot.configuration(State.trusted(0.0, 0.0, 0.0, q))
        torques = pin.computeGeneralizedGravity(self.robot.model, self._pin_data, config)
        return torques[self._arm_v]
