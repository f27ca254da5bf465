r"""The paper's posture-to-posture manoeuvre: base path, comfort speed profile, joint quintics.

Given an initial and a final *posture* (end-effector position, base heading, arm joints), the base
start and goal follow from the inverse posture map. The base path is a quintic Hermite curve
(:class:`~wmm_pin.quintic_path.QuinticPath`), curvature continuous, of the family
``MotionLimits.path`` names (:mod:`wmm_pin.path_shapes`), and the speed along it the
comfort profile of :class:`~wmm_pin.speed_profile.SpeedProfile`, its cruise speed V and ramp
time T_a set so that the speed, acceleration, jerk, lateral acceleration, yaw-rate and
wheel-speed limits all hold. The
reference heading is the path tangent, :math:`\omega_d = \kappa \dot s` and
:math:`\dot\omega_d = \kappa' \dot s^2 + \kappa \ddot s`. The arm joints follow quintic
rest-to-rest profiles over the same duration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wmm_pin.errors import InfeasibleTrajectory, InvalidParameter
from wmm_pin.geometry import require_finite, require_positive
from wmm_pin.kinematics import base_pose_for
from wmm_pin.path_shapes import PATH_SHAPES, plan_path
from wmm_pin.reference import PostureReference, PostureSamples
from wmm_pin.robot import WMM
from wmm_pin.speed_profile import SpeedProfile

_QUINTIC_PEAK_RATE = 1.875  # max of 30 x^2 (1 - x)^2
_QUINTIC_PEAK_ACC = 5.773502691896258  # max |60 x - 180 x^2 + 120 x^3| = 10 / sqrt(3)

#: Longest manoeuvre :class:`PostureTrajectory` plans [s] (smaller limits are refused).
MAX_DURATION = 1e6


@dataclass(frozen=True)
class Posture:
    """An end-effector position with the posture that realises it.

    Attributes:
        ee_xy: End-effector position (x_E, y_E) in the world [m].
        phi: Base heading [rad].
        q: Arm joint positions [rad or m].
    """

    ee_xy: tuple[float, float]
    phi: float
    q: tuple[float, ...]


@dataclass(frozen=True)
class MotionLimits:
    """Limits the base reference must respect.

    Attributes:
        v_max: Cruise (largest) forward speed [m/s].
        a_max: Largest forward acceleration [m/s^2].
        j_max: Largest forward jerk [m/s^3].
        a_lat_max: Largest lateral (centripetal) acceleration v^2 kappa [m/s^2].
        w_max: Largest yaw rate [rad/s].
        wheel_speed_fraction: Share of the robot's wheel speed limit the reference may use
            (the rest is left to the feedback).
        path: The base path's family, ``"least_bending"`` or ``"least_time"`` (the quintic
            whose motion within these limits is shortest; see :mod:`wmm_pin.path_shapes`).
    """

    v_max: float = 0.5
    a_max: float = 0.5
    j_max: float = 1.0
    a_lat_max: float = 0.5
    w_max: float = 1.0
    wheel_speed_fraction: float = 0.8
    path: str = "least_bending"

    def __post_init__(self) -> None:
        """Validate: every limit positive (``inf`` allowed), the fraction in (0, 1], the path."""
        if not isinstance(self.path, str) or self.path not in PATH_SHAPES:
            raise InvalidParameter("path", f"{self.path!r} is not one of {', '.join(PATH_SHAPES)}")
        for name in ("v_max", "a_max", "j_max", "a_lat_max", "w_max", "wheel_speed_fraction"):
            value = require_positive(getattr(self, name), name, allow_inf=True)
            object.__setattr__(self, name, value)
        if self.wheel_speed_fraction > 1.0:
            raise InvalidParameter(
                "wheel_speed_fraction", f"must be at most 1, got {self.wheel_speed_fraction}"
            )
        for name in ("v_max", "a_max", "j_max"):
            if math.isinf(getattr(self, name)):
                raise InvalidParameter(name, "must be finite for a rest-to-rest profile")


class PostureTrajectory:
    """The paper's manoeuvre from one posture to another (see the module docstring).

    Args:
        robot: The robot (for the inverse posture map, joint limits, wheel limits).
        start: Initial posture (end-effector position, heading, joints).
        goal: Final posture.
        limits: Limits on the base motion.

    Raises:
        InfeasibleTrajectory: A posture outside the joint limits, a path with a cusp, or a
            request the limits cannot meet (for example joint rates that no duration fits).
        InvalidState: Postures with the wrong number of joints or non-finite values.
    """

    def __init__(
        self, robot: WMM, start: Posture, goal: Posture, limits: MotionLimits | None = None
    ) -> None:
        """Plan the manoeuvre."""
        self.robot = robot
        self.limits = limits = limits or MotionLimits()
        self.start_posture, self.goal_posture = start, goal
        for label, posture in (("start", start), ("goal", goal)):
            _check_joints(robot, posture.q, label)
        self.start_state = base_pose_for(robot, start.ee_xy, start.phi, start.q)
        self.goal_state = base_pose_for(robot, goal.ee_xy, goal.phi, goal.q)
        s0, s1 = self.start_state, self.goal_state
        self._q0, self._q1 = np.array(start.q, float), np.array(goal.q, float)

        chord = math.hypot(s1.x - s0.x, s1.y - s0.y)
        if chord < 1e-9:
            if abs(math.remainder(s1.phi - s0.phi, 2.0 * math.pi)) > 1e-9:
                raise InfeasibleTrajectory(
                    "the base would have to turn in place (same position, other heading); "
                    "this planner drives along a path"
                )
            self.path = None
            self.profile = SpeedProfile(0.0, limits.v_max, 0.0)
        else:
            self.path = plan_path(s0.pose, s1.pose, limits.path, self._base_duration)
            if not math.isfinite(self.path.length):
                raise InfeasibleTrajectory(f"the base path length is {self.path.length} m")
            cruise = self._cruise(max(self.path.max_curvature(), 1e-12))
            if not (math.isfinite(cruise) and cruise > 0.0):
                raise InfeasibleTrajectory(
                    f"no positive cruise speed fits the limits and the robot's wheels ({cruise})"
                )
            self.profile = SpeedProfile.fit(self.path.length, cruise, limits.a_max, limits.j_max)
        self.duration = max(self.profile.duration, self._joint_duration())
        if not self.duration <= MAX_DURATION:
            raise InfeasibleTrajectory(
                f"the manoeuvre would last {self.duration:.6g} s, more than {MAX_DURATION:g} s: "
                "the limits are too small"
            )
        if self.duration > self.profile.duration + 1e-12 and self.path is not None:
            self.profile = self._stretch(self.duration)
            self.duration = self.profile.duration
        self._heading_offset = self._unwrap_offset()

    def _cruise(self, kmax: float) -> float:
        """The fastest cruise speed on a path of peak curvature ``kmax`` [1/m] [m/s]."""
        limits, base = self.limits, self.robot.base
        return min(
            limits.v_max,
            math.sqrt(limits.a_lat_max / kmax),
            limits.w_max / kmax,
            limits.wheel_speed_fraction
            * base.max_wheel_speed
            * base.wheel_radius
            / (1.0 + base.half_track * kmax),
        )

    def _base_duration(self, length: float, kmax: float) -> float:
        """Duration of the base motion along ``length`` [m] of peak curvature ``kmax`` [s]."""
        cruise = self._cruise(kmax)
        if not cruise > 0.0:
            return math.inf
        return SpeedProfile.fit(length, cruise, self.limits.a_max, self.limits.j_max).duration

    def _joint_duration(self) -> float:
        delta = np.abs(self._q1 - self._q0)
        if not np.any(delta > 0):
            return 0.0
        needed = np.max(_QUINTIC_PEAK_RATE * delta / np.asarray(self.robot.qdot_max))
        return float(needed)

    def _stretch(self, duration: float) -> SpeedProfile:
        """The profile with the cruise lowered until it lasts ``duration``."""
        lim, length = self.limits, self.path_length
        lo, hi = 1e-6, self.profile.cruise
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if SpeedProfile.fit(length, mid, lim.a_max, lim.j_max).duration > duration:
                lo = mid
            else:
                hi = mid
        profile = SpeedProfile.fit(length, hi, lim.a_max, lim.j_max)
        if profile.duration > duration * (1 + 1e-6):
            raise InfeasibleTrajectory("cannot stretch the base profile to the joints' duration")
        return profile

    def _unwrap_offset(self) -> float:
        """The 2 pi multiple that makes the reference heading start at the start posture's phi."""
        if self.path is None:
            return 0.0
        heading0 = float(self.path.geometry(np.array([0.0]))[2][0])
        return 2.0 * math.pi * round((self.start_state.phi - heading0) / (2.0 * math.pi))

    @property
    def path_length(self) -> float:
        """Length of the base path [m]."""
        return 0.0 if self.path is None else self.path.length

    def at(self, t: float) -> PostureReference:
        """The reference at time ``t`` [s]."""
        return self.sample([t])[0]

    def sample(self, times: Sequence[float] | np.ndarray) -> PostureSamples:
        """References at many times, computed together (their arrays kept beside them)."""
        return PostureSamples(self.sample_arrays(times))

    def sample_arrays(self, times: Sequence[float] | np.ndarray) -> dict[str, np.ndarray]:
        """The base and joint references at many times, as arrays (no end-effector fields).

        Returns:
            Arrays keyed ``t, x, y, phi, v, v_dot, w, w_dot`` of shape (N,) and ``q, qdot, qddot``
            of shape (N, n_arm).
        """
        t = np.asarray(times, dtype=float).reshape(-1)
        if not np.all(np.isfinite(t)):
            raise InvalidParameter("times", "must be finite")
        s, sd, sdd = self.profile.evaluate(t)
        if self.path is None:
            n = t.shape[0]
            x = np.full(n, self.start_state.x)
            y = np.full(n, self.start_state.y)
            phi = np.full(n, self.start_state.phi)
            w = np.zeros(n)
            w_dot = np.zeros(n)
        else:
            u = self.path.parameter(s)
            x, y, heading, kappa, dkappa = self.path.geometry(u)
            phi = heading + self._heading_offset
            w = kappa * sd
            w_dot = dkappa * sd * sd + kappa * sdd
        delta = self._q1 - self._q0
        if self.duration > 0:
            tau = np.clip(t / self.duration, 0.0, 1.0)
            rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / self.duration
            acc = (60.0 * tau - 180.0 * tau**2 + 120.0 * tau**3) / self.duration**2
            inside = (t >= 0.0) & (t <= self.duration)
            rate = np.where(inside, rate, 0.0)
            acc = np.where(inside, acc, 0.0)
        else:  # start == goal: the reference rests there (no 0 / 0)
            tau, rate, acc = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        shape = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        return {
            "t": t,
            "x": x,
            "y": y,
            "phi": phi,
            "v": sd,
            "v_dot": sdd,
            "w": w,
            "w_dot": w_dot,
            "q": self._q0 + shape[:, None] * delta,
            "qdot": rate[:, None] * delta,
            "qddot": acc[:, None] * delta,
        }


def _check_joints(robot: WMM, q: Sequence[float], label: str) -> None:
    values = [require_finite(v, f"{label}.q") for v in q]
    if len(values) != robot.n_arm:
        raise InvalidParameter(
            f"{label}.q", f"has {len(values)} entries, the robot has {robot.n_arm} arm joints"
        )
    for name, value, lo, hi in zip(
        robot.arm_joints, values, robot.q_lower, robot.q_upper, strict=True
    ):
        if not lo <= value <= hi:
            raise InfeasibleTrajectory(
                f"{label} posture: joint {name} = {value:.4g} is outside its limits "
                f"[{lo:g}, {hi:g}]"
            )
