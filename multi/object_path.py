r"""Object trajectories: a planar path, a heading profile along it, and a rest-to-rest timing law.

The object's position follows a horizontal path o(s) at a constant height, parametrised by arc
length s in [0, L]; its heading turns with s, psi(s) = psi_0 + Delta h(s / L) with the quintic
smoothstep h (so psi' and psi'' vanish at both ends); s(tau) is the rest-to-rest
:class:`~wmm_pin.ee_paths.TimingLaw` in the virtual time tau.

**Time scaling.** The coordinator runs the object along its law no faster than its slowest robot
can follow: tau advances at a time scale lambda(t) in (0, 1] (tau' = lambda), so with
s_tau = ds/dtau and s_tautau,

.. math::

    \dot s = s_\tau \lambda, \qquad \ddot s = s_{\tau\tau} \lambda^2 + s_\tau \dot\lambda ,

    \dot o = o_s \dot s, \quad \ddot o = o_{ss} \dot s^2 + o_s \ddot s, \qquad
    \dot\psi = \psi_s \dot s, \quad \ddot\psi = \psi_{ss} \dot s^2 + \psi_s \ddot s .

**The S-curve.** :class:`SCurvePath` is the lane-change curve whose tangent direction is
theta(s) = theta_0 + Theta sin^2(pi s / L): it leaves and arrives along theta_0, with the
curvature Theta (pi / L) sin(2 pi s / L) smooth along it and zero at both ends. Its points are
integrated once on a fine grid (Simpson) and interpolated by cubic Hermite pieces with the exact
tangents (error of order (L / grid)^4).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from wmm_pin.ee_paths import TimingLaw
from wmm_pin.errors import InvalidParameter, InvalidTeam
from wmm_pin.geometry import require_finite as _finite
from wmm_pin.geometry import require_positive as _positive


def require_finite(value: float, field: str) -> float:
    """``value`` as a float, or :class:`InvalidTeam` naming ``field``."""
    try:
        return _finite(value, field)
    except InvalidParameter as exc:
        raise InvalidTeam(field, str(exc).split(": ", 1)[1]) from None


def require_positive(value: float, field: str) -> float:
    """``value`` as a positive float, or :class:`InvalidTeam` naming ``field``."""
    try:
        return _positive(value, field)
    except InvalidParameter as exc:
        raise InvalidTeam(field, str(exc).split(": ", 1)[1]) from None


class ObjectReference(NamedTuple):
    """The object's desired motion at one instant (heading about the world z axis).

    Attributes:
        t: Time [s].
        tau: Virtual time of the timing law [s].
        x, y, z: Position [m].
        psi: Heading [rad].
        vx, vy: Velocity [m/s] (the height is constant).
        psi_dot: Yaw rate [rad/s].
        ax, ay: Acceleration [m/s^2].
        psi_ddot: Yaw acceleration [rad/s^2].
    """

    t: float
    tau: float
    x: float
    y: float
    z: float
    psi: float
    vx: float
    vy: float
    psi_dot: float
    ax: float
    ay: float
    psi_ddot: float

    @property
    def pose(self) -> tuple[float, float, float, float]:
        """(x, y, z, psi)."""
        return (self.x, self.y, self.z, self.psi)


class SCurvePath:
    """A horizontal S-curve (lane change) of length L starting at ``start`` along ``direction``.

    Attributes:
        length: L [m].
        bend: Theta, the largest angle between the tangent and ``direction`` [rad].
    """

    def __init__(
        self,
        length: float = 5.0,
        bend: float = 0.6,
        start: npt.ArrayLike = (0.0, 0.0),
        direction: float = 0.0,
        grid: int = 2000,
    ) -> None:
        """Tabulate the curve.

        Args:
            length: L [m].
            bend: Theta [rad] (positive: the curve moves to the left of ``direction``), |Theta|
                below pi / 2.
            start: (x, y) where it starts [m].
            direction: theta_0, the direction it leaves and arrives along [rad].
            grid: Number of grid intervals of the table.

        Raises:
            InvalidTeam: A non-positive length, |bend| >= pi / 2 (field ``path.*``).
        """
        self.length = require_positive(length, "path.length")
        self.bend = require_finite(bend, "path.bend")
        if abs(self.bend) >= 0.5 * math.pi:
            raise InvalidTeam("path.bend", f"must be below pi/2 in size, got {self.bend}")
        point = np.asarray(start, dtype=float).reshape(-1)
        if point.shape != (2,) or not np.all(np.isfinite(point)):
            raise InvalidTeam("path.start", f"expected (x, y), got {start!r}")
        self.start = point
        self.direction = require_finite(direction, "path.direction")
        self._n = int(grid)
        self._ds = self.length / self._n
        s = np.linspace(0.0, self.length, 2 * self._n + 1)  # with midpoints for Simpson
        theta = self._theta(s)
        cx, cy = np.cos(theta), np.sin(theta)
        h = self._ds / 6.0
        dx = h * (cx[0:-1:2] + 4.0 * cx[1::2] + cx[2::2])
        dy = h * (cy[0:-1:2] + 4.0 * cy[1::2] + cy[2::2])
        self._x = (point[0] + np.concatenate([[0.0], np.cumsum(dx)])).tolist()
        self._y = (point[1] + np.concatenate([[0.0], np.cumsum(dy)])).tolist()
        self._tx = cx[::2].tolist()
        self._ty = cy[::2].tolist()

    def _theta(self, s: np.ndarray | float) -> np.ndarray:
        return self.direction + self.bend * np.sin(math.pi * np.asarray(s) / self.length) ** 2

    def point(self, s: float) -> tuple[float, float, float, float, float, float]:
        """(x, y, t_x, t_y, k_x, k_y) at arc length s: position [m], tangent, curvature [1/m]."""
        s = min(max(s, 0.0), self.length)
        phase = math.pi * s / self.length
        sin_phase = math.sin(phase)
        theta = self.direction + self.bend * sin_phase * sin_phase
        kappa = self.bend * math.pi / self.length * math.sin(2.0 * phase)
        tx, ty = math.cos(theta), math.sin(theta)
        k = min(int(s / self._ds), self._n - 1)
        u = s / self._ds - k
        u2, u3 = u * u, u * u * u
        h00, h10, h01, h11 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2
        ds = self._ds
        x = (
            h00 * self._x[k]
            + h10 * ds * self._tx[k]
            + h01 * self._x[k + 1]
            + h11 * ds * self._tx[k + 1]
        )
        y = (
            h00 * self._y[k]
            + h10 * ds * self._ty[k]
            + h01 * self._y[k + 1]
            + h11 * ds * self._ty[k + 1]
        )
        return x, y, tx, ty, -kappa * ty, kappa * tx


class LinePath2:
    """A horizontal straight path of length L from ``start`` along ``direction`` [rad]."""

    def __init__(self, length: float, start: npt.ArrayLike = (0.0, 0.0), direction: float = 0.0):
        """Set up the segment (field names ``path.*`` in errors)."""
        self.length = require_positive(length, "path.length")
        point = np.asarray(start, dtype=float).reshape(-1)
        if point.shape != (2,) or not np.all(np.isfinite(point)):
            raise InvalidTeam("path.start", f"expected (x, y), got {start!r}")
        self.start = point
        self.direction = require_finite(direction, "path.direction")
        self._t = (math.cos(self.direction), math.sin(self.direction))

    def point(self, s: float) -> tuple[float, float, float, float, float, float]:
        """See :meth:`SCurvePath.point`."""
        s = min(max(s, 0.0), self.length)
        tx, ty = self._t
        return self.start[0] + s * tx, self.start[1] + s * ty, tx, ty, 0.0, 0.0


def _smoothstep(x: float) -> tuple[float, float, float]:
    """h(x) = 10x^3 - 15x^4 + 6x^5 and its first two derivatives, x clamped to [0, 1]."""
    x = min(max(x, 0.0), 1.0)
    x2 = x * x
    return (
        x2 * x * (10.0 - 15.0 * x + 6.0 * x2),
        30.0 * x2 * (1.0 - x) ** 2,
        60.0 * x * (1.0 - 3.0 * x + 2.0 * x2),
    )


class ObjectTrajectory:
    """The object's desired motion: path, heading profile and timing law.

    Attributes:
        path: The planar path (:class:`SCurvePath` or :class:`LinePath2`).
        height: z of the object's origin [m].
        heading: psi_0 [rad].
        turn: Delta, the heading change over the path [rad].
        timing: The timing law over the path length.
        duration: Length of the motion at time scale 1 [s].
    """

    def __init__(
        self,
        path: SCurvePath | LinePath2,
        height: float,
        *,
        heading: float = 0.0,
        turn: float = 0.5 * math.pi,
        speed: float = 0.25,
        accel: float = 0.25,
    ) -> None:
        """Time ``path`` at cruise ``speed`` [m/s] with peak acceleration ``accel`` [m/s^2]."""
        self.path = path
        self.height = require_finite(height, "payload.height")
        self.heading = require_finite(heading, "path.heading")
        self.turn = require_finite(turn, "path.turn")
        self.timing = TimingLaw(path.length, speed, accel)
        self.duration = self.timing.duration
        self._inv_length = 1.0 / path.length

    def at(
        self, t: float, tau: float, scale: float = 1.0, scale_rate: float = 0.0
    ) -> ObjectReference:
        """The reference at time ``t`` for virtual time ``tau`` and time scale ``scale``.

        Args:
            t: Time [s] (recorded).
            tau: Virtual time [s] (clamped to [0, duration]).
            scale: lambda, the time scale (1: the nominal timing).
            scale_rate: lambda' [1/s].

        Returns:
            An :class:`ObjectReference`.
        """
        s, s_tau, s_tautau = self.timing.at(tau)
        sd = s_tau * scale
        sdd = s_tautau * scale * scale + s_tau * scale_rate
        x, y, tx, ty, kx, ky = self.path.point(s)
        inv = self._inv_length
        h, dh, ddh = _smoothstep(s * inv)
        psi_s, psi_ss = self.turn * dh * inv, self.turn * ddh * inv * inv
        return ObjectReference(
            float(t),
            float(tau),
            x,
            y,
            self.height,
            self.heading + self.turn * h,
            tx * sd,
            ty * sd,
            psi_s * sd,
            kx * sd * sd + tx * sdd,
            ky * sd * sd + ty * sdd,
            psi_ss * sd * sd + psi_s * sdd,
        )

    def start_pose(self) -> tuple[float, float, float, float]:
        """The object's pose at the start (x, y, z, psi)."""
        return self.at(0.0, 0.0).pose

    def end_pose(self) -> tuple[float, float, float, float]:
        """The object's pose at the end (x, y, z, psi)."""
        return self.at(self.duration, self.duration).pose

    def points(self, count: int = 200) -> np.ndarray:
        """Positions along the path, shape (count, 2) [m]."""
        return np.array([self.path.point(s)[:2] for s in np.linspace(0.0, self.path.length, count)])

    def poses(self, spacing: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
        """The object's poses (x, y, z, psi) at the nominal timing, ``spacing`` [m] apart or less.

        Returns:
            The times [s], shape (n,), from 0 to :attr:`duration`, and the poses, shape (n, 4).
        """
        timing, length = self.timing, self.path.length
        count = max(2, math.ceil(self.duration * timing.speed / spacing) + 1)
        times = np.linspace(0.0, self.duration, count)
        poses = np.empty((count, 4))
        for k, s in enumerate(timing.evaluate(times)[0].tolist()):
            x, y, *_ = self.path.point(s)
            poses[k] = (x, y, self.height, self.heading + self.turn * _smoothstep(s / length)[0])
        return times, poses
