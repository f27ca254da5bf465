r"""The paper's posture-to-posture manoeuvre: base path, comfort speed profile, joint quintics.

Given an initial and a final *posture* (end-effector position, base heading, arm joints), the base
start and goal follow from the inverse posture map. The base path is a quintic Hermite curve

.. math::

    P(u) = H_0(u) p_0 + H_1(u) k t_0 + H_4(u) k t_1 + H_5(u) p_1, \qquad u \in [0, 1]

with unit tangents :math:`t_0, t_1` along the initial and final headings and zero second
derivative at both ends, so the unicycle leaves and arrives driving forward with zero curvature;
the curvature is continuous everywhere. The tangent length k is chosen to minimise the bending
energy :math:`\int \kappa^2 ds`. Along the arc length s, a rest-to-rest profile

.. math::

    \dot s(t) = V \sigma(t / T_a), \quad \sigma(x) = 35x^4 - 84x^5 + 70x^6 - 20x^7

accelerates to the cruise speed V, cruises and decelerates symmetrically: speed, acceleration and
jerk are continuous, acceleration and jerk vanish at both ends, and V, T_a are set so that the
speed, acceleration, jerk, lateral acceleration, yaw-rate and wheel-speed limits all hold. The
reference heading is the path tangent, :math:`\omega_d = \kappa \dot s` and
:math:`\dot\omega_d = \kappa' \dot s^2 + \kappa \ddot s`. The arm joints follow quintic
rest-to-rest profiles over the same duration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InfeasibleTrajectory, InvalidParameter
from wmm_pin.geometry import require_finite, require_positive
from wmm_pin.kinematics import base_pose_for
from wmm_pin.reference import PostureReference
from wmm_pin.robot import WMM

# sigma and its derivatives (septic smooth step): sigma(0) = 0, sigma(1) = 1, the first three
# derivatives zero at both ends.
_SIGMA_PEAK_RATE = 140.0 / 64.0  # max sigma' = 140 x^3 (1 - x)^3, at x = 1/2
_SIGMA_PEAK_CURV = float(  # max |sigma''| = max |420 x^2 (1 - x)^2 (1 - 2x)|
    np.abs(
        420.0 * (g := np.linspace(0.0, 1.0, 200001)) ** 2 * (1.0 - g) ** 2 * (1.0 - 2.0 * g)
    ).max()
)
_QUINTIC_PEAK_RATE = 1.875  # max of 30 x^2 (1 - x)^2
_QUINTIC_PEAK_ACC = 5.773502691896258  # max |60 x - 180 x^2 + 120 x^3| = 10 / sqrt(3)

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(6)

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
    """

    v_max: float = 0.5
    a_max: float = 0.5
    j_max: float = 1.0
    a_lat_max: float = 0.5
    w_max: float = 1.0
    wheel_speed_fraction: float = 0.8

    def __post_init__(self) -> None:
        """Validate: every limit positive (``inf`` allowed), the fraction in (0, 1]."""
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


class QuinticPath:
    """A planar quintic Hermite curve between two oriented points (see the module docstring).

    Args:
        start: (x, y, heading) at u = 0.
        goal: (x, y, heading) at u = 1.
        tangent: Tangent length k [m]; chosen by least bending energy when ``None``.
    """

    def __init__(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        tangent: float | None = None,
        table_size: int = 2000,
    ) -> None:
        """Build the curve and its arc-length table."""
        self.start, self.goal = start, goal
        chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
        if chord < 1e-9:
            raise InfeasibleTrajectory("base start and goal coincide: no path to plan")
        if tangent is None:
            candidates = chord * np.linspace(0.3, 2.5, 45)
            energies = [self._bending_energy(k) for k in candidates]
            tangent = float(candidates[int(np.argmin(energies))])
        self.tangent = tangent
        self._coef = self._coefficients(tangent)
        self._d1 = np.array([np.polyder(c) for c in self._coef])
        self._d2 = np.array([np.polyder(c, 2) for c in self._coef])
        self._d3 = np.array([np.polyder(c, 3) for c in self._coef])
        self._u = np.linspace(0.0, 1.0, table_size + 1)
        speed = np.hypot(*self.d1(self._u))
        if speed.min() < 1e-6 * chord:
            raise InfeasibleTrajectory(
                "the base path has a cusp (its tangent vanishes): the headings at start and goal "
                "cannot be joined by a forward-driving curve of this family"
            )
        pieces = [self._arc(a, b) for a, b in zip(self._u[:-1], self._u[1:], strict=True)]
        self._s = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self._s[-1])
        x1, y1 = self.d1(self._u)
        self._heading_table = np.unwrap(np.arctan2(y1, x1))

    # polynomial coefficients, highest power first, one row per coordinate
    def _coefficients(self, k: float) -> np.ndarray:
        (x0, y0, h0), (x1, y1, h1) = self.start, self.goal
        basis = {
            "h0": [-6, 15, -10, 0, 0, 1],
            "h1": [-3, 8, -6, 0, 1, 0],
            "h4": [-3, 7, -4, 0, 0, 0],
            "h5": [6, -15, 10, 0, 0, 0],
        }
        rows = []
        for p0, m0, m1, p1 in (
            (x0, math.cos(h0), math.cos(h1), x1),
            (y0, math.sin(h0), math.sin(h1), y1),
        ):
            rows.append(
                p0 * np.array(basis["h0"], float)
                + k * m0 * np.array(basis["h1"], float)
                + k * m1 * np.array(basis["h4"], float)
                + p1 * np.array(basis["h5"], float)
            )
        return np.array(rows)

    def _bending_energy(self, k: float) -> float:
        coef = self._coefficients(k)
        u = np.linspace(0.0, 1.0, 401)
        d1 = np.array([np.polyval(np.polyder(c), u) for c in coef])
        d2 = np.array([np.polyval(np.polyder(c, 2), u) for c in coef])
        speed = np.hypot(*d1)
        if speed.min() < 1e-9:
            return math.inf
        kappa = (d1[0] * d2[1] - d1[1] * d2[0]) / speed**3
        return float(np.trapezoid(kappa**2 * speed, u))

    def point(self, u: npt.ArrayLike) -> np.ndarray:
        """P(u), shape (2, ...)."""
        return np.array([np.polyval(c, u) for c in self._coef])

    def d1(self, u: npt.ArrayLike) -> np.ndarray:
        """dP/du, shape (2, ...)."""
        return np.array([np.polyval(c, u) for c in self._d1])

    def _arc(self, a: float | np.ndarray, b: float | np.ndarray) -> float | np.ndarray:
        half, mid = 0.5 * (b - a), 0.5 * (b + a)
        nodes = (
            mid[..., None] + half[..., None] * _GL_NODES if np.ndim(a) else mid + half * _GL_NODES
        )
        speed = np.hypot(*self.d1(nodes))
        return half * (speed @ _GL_WEIGHTS)

    def parameter(self, s: npt.ArrayLike) -> np.ndarray:
        """The curve parameter u at arc length ``s`` [m] (Newton on the exact arc length)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self._s, s, side="right") - 1, 0, len(self._u) - 2)
        u0, s0 = self._u[i], self._s[i]
        h = self._u[i + 1] - u0
        u = u0 + h * (s - s0) / np.maximum(self._s[i + 1] - s0, 1e-300)
        for _ in range(4):
            u = u - (s0 + self._arc(u0, u) - s) / np.hypot(*self.d1(u))
        return u

    def geometry(self, u: npt.ArrayLike) -> tuple[np.ndarray, ...]:
        """Position, heading, curvature and d(curvature)/ds at parameter u.

        Returns:
            (x, y, heading, kappa [1/m], dkappa_ds [1/m^2]), each shaped like ``u``.
        """
        u = np.asarray(u, dtype=float)
        x, y = self.point(u)
        (x1, y1), (x2, y2) = self.d1(u), np.array([np.polyval(c, u) for c in self._d2])
        x3, y3 = np.array([np.polyval(c, u) for c in self._d3])
        speed2 = x1 * x1 + y1 * y1
        speed = np.sqrt(speed2)
        cross = x1 * y2 - y1 * x2
        kappa = cross / speed**3
        dcross = x1 * y3 - y1 * x3
        dspeed2 = 2.0 * (x1 * x2 + y1 * y2)
        dkappa_du = dcross / speed**3 - 1.5 * cross * dspeed2 / speed**5
        raw = np.arctan2(y1, x1)
        # continuous heading: the raw angle moved by the 2 pi multiple the table says
        table = np.interp(u, self._u, self._heading_table)
        heading = raw + 2.0 * np.pi * np.round((table - raw) / (2.0 * np.pi))
        return x, y, heading, kappa, dkappa_du / speed

    def max_curvature(self) -> float:
        """Largest |kappa| over the path, from the arc-length table [1/m]."""
        return float(np.abs(self.geometry(self._u)[3]).max())


@dataclass(frozen=True)
class SpeedProfile:
    """Rest-to-rest speed along a path: accelerate over T_a, cruise at V, decelerate over T_a.

    Attributes:
        length: Path length S [m].
        cruise: Cruise speed V [m/s].
        ramp: Acceleration (and deceleration) time T_a [s].
    """

    length: float
    cruise: float
    ramp: float

    @property
    def duration(self) -> float:
        """Total time [s]."""
        if self.length == 0.0:
            return 0.0
        return 2.0 * self.ramp + (self.length - self.cruise * self.ramp) / self.cruise

    @staticmethod
    def ramp_time(cruise: float, a_max: float, j_max: float) -> float:
        """Shortest T_a that reaches ``cruise`` within the acceleration and jerk limits."""
        return max(_SIGMA_PEAK_RATE * cruise / a_max, math.sqrt(_SIGMA_PEAK_CURV * cruise / j_max))

    @classmethod
    def fit(cls, length: float, v_max: float, a_max: float, j_max: float) -> SpeedProfile:
        """The fastest profile over ``length`` within the limits (slower cruise on short paths)."""
        if length <= 0.0:
            return cls(0.0, v_max, 0.0)
        cruise = v_max
        if cruise * cls.ramp_time(cruise, a_max, j_max) > length:
            lo, hi = 0.0, v_max  # distance of the two ramps, v * T_a(v), grows with v
            for _ in range(100):
                mid = 0.5 * (lo + hi)
                if mid * cls.ramp_time(mid, a_max, j_max) > length:
                    hi = mid
                else:
                    lo = mid
            cruise = lo
        if not cruise > 0.0:
            raise InfeasibleTrajectory(
                f"no positive speed covers {length} m within a_max = {a_max}, j_max = {j_max}"
            )
        return cls(length, cruise, cls.ramp_time(cruise, a_max, j_max))

    def evaluate(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s, speed and acceleration at times ``t`` (clamped to [0, duration])."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        if self.length == 0.0:
            zero = np.zeros_like(t)
            return zero, zero.copy(), zero.copy()
        V, Ta, T = self.cruise, self.ramp, self.duration
        s = np.empty_like(t)
        v = np.empty_like(t)
        a = np.empty_like(t)
        up = t < Ta
        down = t > T - Ta
        mid = ~(up | down)
        x = t[up] / Ta
        s[up] = V * Ta * _sigma_integral(x)
        v[up] = V * _sigma(x)
        a[up] = V * _sigma_rate(x) / Ta
        s[mid] = V * Ta / 2.0 + V * (t[mid] - Ta)
        v[mid] = V
        a[mid] = 0.0
        x = (T - t[down]) / Ta
        s[down] = self.length - V * Ta * _sigma_integral(x)
        v[down] = V * _sigma(x)
        a[down] = -V * _sigma_rate(x) / Ta
        return s, v, a


def _sigma(x: np.ndarray) -> np.ndarray:
    return x**4 * (35.0 - 84.0 * x + 70.0 * x**2 - 20.0 * x**3)


def _sigma_rate(x: np.ndarray) -> np.ndarray:
    return 140.0 * x**3 * (1.0 - x) ** 3


def _sigma_integral(x: np.ndarray) -> np.ndarray:
    return x**5 * (7.0 - 14.0 * x + 10.0 * x**2 - 2.5 * x**3)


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
            self.path = QuinticPath(s0.pose, s1.pose)
            if not math.isfinite(self.path.length):
                raise InfeasibleTrajectory(f"the base path length is {self.path.length} m")
            kmax = max(self.path.max_curvature(), 1e-12)
            base = robot.base
            cruise = min(
                limits.v_max,
                math.sqrt(limits.a_lat_max / kmax),
                limits.w_max / kmax,
                limits.wheel_speed_fraction
                * base.max_wheel_speed
                * base.wheel_radius
                / (1.0 + base.half_track * kmax),
            )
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

    def _joint_duration(self) -> float:
        delta = np.abs(self._q1 - self._q0)
        if not np.any(delta > 0):
            return 0.0
        needed = np.max(_QUINTIC_PEAK_RATE * delta / np.asarray(self.robot.qdot_max))
        return float(needed)

    def _stretch(self, duration: float) -> SpeedProfile:
        """The profile with the cruise lowered until it lasts ``duration``."""
        lim, length = self.limits, self.path.length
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

    def sample(self, times: Sequence[float] | np.ndarray) -> list[PostureReference]:
        """References at many times, computed together."""
        a = self.sample_arrays(times)
        for name in ("q", "qdot", "qddot"):
            a[name].flags.writeable = False
        columns = [a[k].tolist() for k in ("t", "x", "y", "phi", "v", "v_dot", "w", "w_dot")]
        return [
            PostureReference(t, x, y, phi, v, v_dot, w, w_dot, q, qdot, qddot)
            for (t, x, y, phi, v, v_dot, w, w_dot), q, qdot, qddot in zip(
                zip(*columns, strict=True), a["q"], a["qdot"], a["qddot"], strict=True
            )
        ]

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
        tau = np.clip(t / self.duration, 0.0, 1.0) if self.duration > 0 else np.ones_like(t)
        delta = self._q1 - self._q0
        shape = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        rate = 30.0 * tau**2 * (1.0 - tau) ** 2 / max(self.duration, 1e-300)
        acc = (60.0 * tau - 180.0 * tau**2 + 120.0 * tau**3) / max(self.duration, 1e-300) ** 2
        inside = (t >= 0.0) & (t <= self.duration)
        rate = np.where(inside, rate, 0.0)
        acc = np.where(inside, acc, 0.0)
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
