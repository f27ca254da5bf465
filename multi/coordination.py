r"""Coordination of a team: the protocol, and the object loop both coordinators share.

A coordinator is given the team's measured states each control period and returns every
robot's command (:class:`Coordinator`). It measures what it needs through the robots'
kinematics (:func:`wmm_pin.kinematics.ee_frame_state`, one Pinocchio pass per robot, shared
with the trackers it drives), never through the simulator.

**Object estimate.** The object's pose is estimated as the least-squares rigid fit of the
measured end-effector positions (:meth:`multi.springs.GraspSprings.equilibrium`), its heading
unwrapped from step to step.

**Grasp references.** For the object pose (o, psi) and its derivatives, robot i's end effector
should be at g_i = o + a_i with a_i = R_z(psi) r_i, moving with

.. math::

    \dot g_i = \dot o + \dot\psi \, \hat z \times a_i, \qquad
    \ddot g_i = \ddot o + \ddot\psi \, \hat z \times a_i - \dot\psi^2 a_i .

**Slowing.** Each step every robot's use of its limits is measured from its command and state:
wheel speed and joint rates over their limits (rate limits, which scale with the time scale
lambda), joint positions (|q - centre| / half-range) and reach (distance from the mount to the
end effector over the arm's outer reach) and, with collision avoidance, clearance
((d_i - d) / (d_i - d_s) of the robot's closest pair) (position limits). The allowed time scale is
lambda u* / u for a rate use u above 0 (u* = :attr:`SlowingLaw.target`) and falls linearly from
1 to the floor as a position use goes from :attr:`SlowingLaw.position_start` to 1; the smallest
over all robots and limits is the team's, and lambda follows it with a first-order lag and rate
limits. So the team moves no faster than its most constrained member.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from operator import mul, sub
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from controllers.distance_limit import CollisionAvoidance
from multi.object_path import ObjectReference
from multi.team import Team
from wmm_pin.errors import InvalidTeam
from wmm_pin.geometry import require_positive
from wmm_pin.kinematics import FrameState, arm_reach, ee_frame_state
from wmm_pin.proximity import Obstacles, box_distances
from wmm_pin.robot import WMM
from wmm_pin.state import Command, State

Pose = tuple[float, float, float, float]


def team_avoidance(
    team: Team, avoidance: Sequence[CollisionAvoidance] | None, every: bool
) -> list[CollisionAvoidance] | None:
    """A coordinator's distance dampers, one per robot; ``None`` when they are off.

    On when every limit is enabled (``every``: one QP over all robots) or any is; then the
    object's path is checked against each enabled robot's scene (:func:`check_object_path`).

    Raises:
        InvalidTeam: Not one per robot (field ``avoidance``), or the object's path runs
            through an obstacle (field ``path``).
    """
    if avoidance is None:
        return None
    if len(avoidance) != team.size:
        raise InvalidTeam("avoidance", f"{len(avoidance)} given for {team.size} robots")
    enabled = [limit.enabled for limit in avoidance]
    if not (all(enabled) if every else any(enabled)):
        return None
    scenes = {id(limit.obstacles): limit.obstacles for limit in avoidance if limit.enabled}
    for obstacles in scenes.values():
        check_object_path(team, obstacles)
    return list(avoidance)


def check_object_path(team: Team, obstacles: Obstacles | None) -> None:
    """Refuse an object whose path (at the nominal timing, every centimetre) meets an obstacle.

    The dampers hold the robots off the obstacles, not the object: its path is given, so
    nothing in a run could keep it clear of one that stands on the path.

    Raises:
        InvalidTeam: The object's box overlaps an obstacle somewhere on the path (field
            ``path``), named with the first time and the deepest overlap.
    """
    if obstacles is None or not len(obstacles):
        return
    times, poses = team.trajectory.poses()
    distances, closest = box_distances(team.payload.size, poses, obstacles)
    inside = np.flatnonzero(distances < 0.0)
    if inside.size:
        first, deepest = int(inside[0]), int(inside[np.argmin(distances[inside])])
        label = obstacles.scene.obstacles[int(closest[first])].label
        raise InvalidTeam(
            "path",
            f"the object's path runs through {label!r} from t = {times[first]:.2f} s (by up to "
            f"{-distances[deepest] * 1e3:.0f} mm at the nominal timing): the dampers keep the "
            "robots off the obstacles, not the object; move the path or the obstacle",
        )


class CoordinatorSignals(NamedTuple):
    """What a coordinator did at its last step, for the log.

    Attributes:
        tau: Virtual time of the object's timing law [s].
        time_scale: lambda.
        pose_d: The object's desired pose (x, y, z, psi) at tau.
        desired_points: Each robot's desired grasp point, n rows of (x, y, z) [m].
        uses: Each robot's (rate use, position use).
    """

    tau: float
    time_scale: float
    pose_d: Pose
    desired_points: list[list[float]]
    uses: list[tuple[float, float]]


@runtime_checkable
class Coordinator(Protocol):
    """Turns the team's measured states into every robot's command.

    Attributes:
        team: The team it coordinates.
        period: Its control period [s].
        diagnostic_names: Names of each robot's entry in :attr:`diagnostics`.
        diagnostics: Per robot, floats of the last step (logged in that robot's log).
        finished: Whether the object's timing law has ended.
        signals: What the last step did (:class:`CoordinatorSignals`).
    """

    team: Team
    period: float
    diagnostic_names: tuple[str, ...]
    diagnostics: list[tuple[float, ...]]

    @property
    def finished(self) -> bool:
        """Whether the object's timing law has ended."""
        ...

    @property
    def signals(self) -> CoordinatorSignals:
        """What the last step did."""
        ...

    def reset(self, states: Sequence[State]) -> None:
        """Restart the object's timing law from the robots at ``states``."""
        ...

    def step(self, t: float, states: Sequence[State]) -> list[Command]:
        """Every robot's command for the control period from ``t`` [s]."""
        ...


@dataclass(frozen=True)
class SlowingLaw:
    """How the coordinator slows the object's timing law (see the module docstring).

    Attributes:
        enabled: Slow at all (``False``: lambda stays 1).
        target: u*, the largest rate use (wheel speed, joint rate over limit) aimed at.
        position_start: Position use (joint position, reach) at which slowing starts.
        floor: Smallest time scale.
        lag: Time constant of lambda [s].
        rate_down: Fastest decrease of lambda [1/s].
        rate_up: Fastest increase of lambda [1/s].
    """

    enabled: bool = True
    target: float = 0.8
    position_start: float = 0.92
    floor: float = 0.05
    lag: float = 0.1
    rate_down: float = 2.0
    rate_up: float = 0.3

    def __post_init__(self) -> None:
        """Validate: fractions in (0, 1), positive lag and rates."""
        if not isinstance(self.enabled, bool):
            raise InvalidTeam("slowing.enabled", f"expected true or false, got {self.enabled!r}")
        for name in ("target", "position_start", "floor"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 < value < 1.0):
                raise InvalidTeam(f"slowing.{name}", f"must be in (0, 1), got {value!r}")
        for name in ("lag", "rate_down", "rate_up"):
            require_positive(getattr(self, name), f"slowing.{name}", error=InvalidTeam)

    def allowed(self, scale: float, uses: Sequence[tuple[float, float]]) -> float:
        """The largest time scale the robots' limit uses allow, in [floor, 1].

        Args:
            scale: The time scale the uses were measured at.
            uses: (rate use, position use) of each robot.
        """
        allowed = 1.0
        for rate, position in uses:
            if rate > 1e-12:
                allowed = min(allowed, scale * self.target / rate)
            if position > self.position_start:
                fall = (position - self.position_start) / (1.0 - self.position_start)
                allowed = min(allowed, 1.0 - (1.0 - self.floor) * fall)
        return min(1.0, max(self.floor, allowed))

    def follow(self, scale: float, allowed: float, dt: float) -> float:
        """The time scale after ``dt`` [s] of first-order lag towards ``allowed``, rate-limited."""
        if not self.enabled:
            return scale
        rate = min(self.rate_up, max(-self.rate_down, (allowed - scale) / self.lag))
        return min(1.0, max(self.floor, scale + rate * dt))


def grasp_motion(
    offset: Sequence[float], ref: ObjectReference, pose: Pose | None = None
) -> tuple[list[float], list[float], list[float]]:
    r"""Position, velocity and acceleration of a grasp point carried by the object.

    .. math::

        g = o + a, \quad \dot g = \dot o + \dot\psi\, \hat z \times a, \quad
        \ddot g = \ddot o + \ddot\psi\, \hat z \times a - \dot\psi^2 a_{xy},
        \qquad a = R_z(\psi) r

    Args:
        offset: r, ``grasp_in_object`` (3 floats) [m].
        ref: The object's motion (velocity, acceleration, yaw rate and acceleration).
        pose: The object pose (x, y, z, psi) to place the grasp at; ``ref``'s own by default.

    Returns:
        (g, g', g''), three lists of 3 floats [m, m/s, m/s^2].
    """
    x, y, z, psi = ref.pose if pose is None else pose
    c, s = math.cos(psi), math.sin(psi)
    r = offset
    ax, ay = c * r[0] - s * r[1], s * r[0] + c * r[1]
    rate, acc = ref.psi_dot, ref.psi_ddot
    return (
        [x + ax, y + ay, z + r[2]],
        [ref.vx - rate * ay, ref.vy + rate * ax, 0.0],
        [ref.ax - acc * ay - rate * rate * ax, ref.ay + acc * ax - rate * rate * ay, 0.0],
    )


class LimitUse:
    """How close one robot is to its limits: (rate use, position use) of a command and state.

    Args:
        robot: The robot (wheel, joint-rate, joint-position limits and reach).
    """

    def __init__(self, robot: WMM) -> None:
        """Keep the robot's limits as floats."""
        base = robot.base
        self.inv_wheel = 1.0 / (base.wheel_radius * base.max_wheel_speed)
        self.track = base.half_track
        self.inv_rate = (1.0 / np.asarray(robot.qdot_max)).tolist()
        self.mid = robot.q_mid.tolist()
        limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
        span = np.where(limited, robot.q_upper - robot.q_lower, 0.0)
        usable = limited & (span > 0)
        self.inv_half = np.where(usable, 2.0 / np.where(usable, span, 1.0), 0.0).tolist()
        self.inv_reach = 1.0 / max(arm_reach(robot)[1], 1e-9)
        self.mount_in_base = tuple(robot.mount_in_base.tolist())

    def uses(self, command: Command, state: State, frame: FrameState) -> tuple[float, float]:
        """(rate use, position use) of ``command`` at ``state`` (``frame`` its kinematics)."""
        rate = (abs(command.v) + self.track * abs(command.w)) * self.inv_wheel
        # the joints' largest shares, iterated in C (map): max |qdot_i| / qdot_max_i and
        # max |q_i - mid_i| / half span_i (0 for a joint without limits)
        rate = max(rate, *map(mul, map(abs, command.qdot.tolist()), self.inv_rate))
        position = max(
            0.0, *map(mul, map(abs, map(sub, state.q.tolist(), self.mid)), self.inv_half)
        )
        mx, my, mz = self.mount_in_base
        c, s = math.cos(state.phi), math.sin(state.phi)
        mount = (state.x + c * mx - s * my, state.y + s * mx + c * my, mz)
        reach = math.dist(frame.position.tolist(), mount)
        return rate, max(position, reach * self.inv_reach)


class ObjectLoop:
    """The object loop both coordinators share: estimate, time scale, grasp references, uses.

    Attributes:
        team: The team.
        slowing: The slowing law.
        period: Control period [s].
        tau: Virtual time [s].
        time_scale: lambda.
        object_reference: The object's desired motion at the last step.
        pose_hat: The object's estimated pose at the last step.
        diagnostics: Per robot, the floats of the last step.
    """

    diagnostic_names: tuple[str, ...] = ()

    def __init__(self, team: Team, slowing: SlowingLaw | None, period: float) -> None:
        """Set up for ``team``; call :meth:`reset` before the first step."""
        self.team = team
        self.slowing = slowing or SlowingLaw()
        self.period = require_positive(period, "dt", error=InvalidTeam)
        self._limits = [LimitUse(r) for r in team.robots]
        self._offsets = team.offsets.tolist()
        self.tau = 0.0
        self.time_scale = 1.0
        self.time_scale_rate = 0.0
        self._uses: list[tuple[float, float]] = [(0.0, 0.0)] * team.size
        #: Each robot's distance dampers (set by a coordinator with collision avoidance).
        self.avoidance: list[CollisionAvoidance] | None = None
        self.object_reference = team.trajectory.at(0.0, 0.0)
        self.pose_hat: Pose = self.object_reference.pose
        self.diagnostics: list[tuple[float, ...]] = [()] * team.size

    @property
    def finished(self) -> bool:
        """Whether the virtual time has reached the end of the timing law."""
        return self.tau >= self.team.trajectory.duration

    @property
    def signals(self) -> CoordinatorSignals:
        """What the last step did (see :class:`CoordinatorSignals`)."""
        ref = self.object_reference
        pose = ref.pose
        points = [grasp_motion(offset, ref, pose)[0] for offset in self._offsets]
        return CoordinatorSignals(self.tau, self.time_scale, pose, points, self._uses)

    def reset(self, states: Sequence[State]) -> None:
        """Back to the start of the timing law, at time scale 1, estimating the object anew."""
        if len(states) != self.team.size:
            raise InvalidTeam("states", f"expected {self.team.size} states, got {len(states)}")
        self.tau = 0.0
        self.time_scale = 1.0
        self.time_scale_rate = 0.0
        self._uses = [(0.0, 0.0)] * self.team.size
        self.object_reference = self.team.trajectory.at(0.0, 0.0)
        self.pose_hat = self.object_reference.pose
        self.pose_hat = self.estimate(self.frames(states))

    def frames(self, states: Sequence[State]) -> list[FrameState]:
        """Each robot's end-effector kinematics at its state (one Pinocchio pass each)."""
        return [ee_frame_state(r, s) for r, s in zip(self.team.robots, states, strict=True)]

    def estimate(self, frames: Sequence[FrameState]) -> Pose:
        """The object's pose from the end effectors (rigid fit), heading unwrapped."""
        x, y, z, psi = self.team.springs.equilibrium([f.position.tolist() for f in frames])
        previous = self.pose_hat[3]
        return (x, y, z, previous + math.remainder(psi - previous, 2.0 * math.pi))

    def begin(self, t: float, states: Sequence[State]) -> list[FrameState]:
        """Start a step: the object's reference at the virtual time, the estimate, the frames.

        With collision avoidance every robot is placed first (each robot's one kinematics pass
        of the step, which also gives its frame).
        """
        if self.avoidance is not None:
            for limit, state in zip(self.avoidance, states, strict=True):
                limit.model.update(state)
        frames = self.frames(states)
        self.object_reference = self.team.trajectory.at(
            t, self.tau, self.time_scale, self.time_scale_rate
        )
        self.pose_hat = self.estimate(frames)
        return frames

    def grasp(self, i: int, pose: Pose) -> tuple[list[float], list[float], list[float]]:
        """Robot ``i``'s grasp motion for the object at ``pose`` moving as the reference."""
        return grasp_motion(self._offsets[i], self.object_reference, pose)

    def advance(
        self, commands: Sequence[Command], states: Sequence[State], frames: Sequence[FrameState]
    ) -> None:
        """End a step: the limit uses, lambda, and the virtual time advanced by lambda dt."""
        law, lam, dt = self.slowing, self.time_scale, self.period
        self._uses = [
            limits.uses(command, state, frame)
            for limits, command, state, frame in zip(
                self._limits, commands, states, frames, strict=True
            )
        ]
        if self.avoidance is not None:  # a robot held off its grasp by a damper slows the team
            self._uses = [
                (rate, max(position, limit.clearance_use()))
                for (rate, position), limit in zip(self._uses, self.avoidance, strict=True)
            ]
        self.tau = min(self.tau + lam * dt, self.team.trajectory.duration)
        self.time_scale = law.follow(lam, law.allowed(lam, self._uses), dt)
        self.time_scale_rate = (self.time_scale - lam) / dt
