r"""End-effector trajectories: a geometric path timed by a rest-to-rest law.

A path is a curve p(s) parametrised by its arc length s in [0, L] [m]; a :class:`TimingLaw`
(the comfort profile of :class:`wmm_pin.speed_profile.SpeedProfile`) gives s(t), s'(t), s''(t)
over [0, T]; :class:`EETrajectory` composes them into a
:class:`~wmm_pin.reference.Reference` with only the end-effector fields set:

.. math::

    \dot p = p_s \, \dot s, \qquad \ddot p = p_{ss} \, \dot s^2 + p_s \, \ddot s

where p_s is the unit tangent and p_ss the curvature vector. Paths: :class:`LinePath`,
:class:`CirclePath`, :class:`SplinePath` (a cubic spline through waypoints, from a CSV file
with :func:`read_waypoints`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_positive
from wmm_pin.reference import EEReference
from wmm_pin.spline_path import (
    MAX_COORDINATE,
    MAX_WAYPOINT_BYTES,
    MAX_WAYPOINTS,
    MIN_PARAMETRIC_SPEED,
    SplinePath,
    read_waypoints,
)

__all__ = [
    "MAX_COORDINATE",
    "MAX_WAYPOINTS",
    "MAX_WAYPOINT_BYTES",
    "MIN_PARAMETRIC_SPEED",
    "CirclePath",
    "EETrajectory",
    "LinePath",
    "Path3",
    "SplinePath",
    "TimingLaw",
    "circle",
    "line",
    "read_waypoints",
    "spline",
]


class Path3(Protocol):
    """A curve in space parametrised by arc length (``length`` may be a property).

    Attributes:
        length: Its length L [m].
    """

    @property
    def length(self) -> float:
        """Its length [m]."""
        ...

    def point(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position p(s), unit tangent p_s(s) and curvature vector p_ss(s), each shape (3,)."""
        ...


def _vector3(values: npt.ArrayLike, field: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameter(field, f"expected 3 numbers, got {values!r}") from None
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise InvalidParameter(field, f"expected 3 finite numbers, got {values!r}")
    return array


@dataclass(frozen=True)
class LinePath:
    """The straight segment from ``start`` to ``end`` [m]."""

    start: np.ndarray
    end: np.ndarray

    def __post_init__(self) -> None:
        """Validate: two distinct finite points."""
        object.__setattr__(self, "start", _vector3(self.start, "start"))
        object.__setattr__(self, "end", _vector3(self.end, "end"))
        if np.linalg.norm(self.end - self.start) < 1e-9:
            raise InvalidParameter("end", "the segment has zero length")

    @property
    def length(self) -> float:
        """Length [m]."""
        return float(np.linalg.norm(self.end - self.start))

    def point(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :class:`Path3`."""
        tangent = (self.end - self.start) / self.length
        return self.start + s * tangent, tangent, np.zeros(3)


@dataclass(frozen=True)
class CirclePath:
    """One lap of the circle of centre ``centre`` and radius ``radius`` through ``start``.

    The circle lies in the plane through ``centre`` normal to ``normal`` (default z: a horizontal
    circle), and is run counter-clockwise about ``normal``; ``start`` is projected on it.
    """

    centre: np.ndarray
    start: np.ndarray
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    laps: float = 1.0

    def __post_init__(self) -> None:
        """Validate: a start away from the centre, a non-zero normal, laps > 0."""
        object.__setattr__(self, "centre", _vector3(self.centre, "centre"))
        object.__setattr__(self, "start", _vector3(self.start, "start"))
        normal = _vector3(self.normal, "normal")
        if np.linalg.norm(normal) < 1e-9:
            raise InvalidParameter("normal", "must not be zero")
        normal = normal / np.linalg.norm(normal)
        object.__setattr__(self, "normal", normal)
        require_positive(self.laps, "laps")
        radial = self.start - self.centre
        radial = radial - radial.dot(normal) * normal
        if np.linalg.norm(radial) < 1e-9:
            raise InvalidParameter("start", "lies on the circle's axis")
        object.__setattr__(self, "_u", radial / np.linalg.norm(radial))
        object.__setattr__(self, "_radius", float(np.linalg.norm(radial)))

    @classmethod
    def through(
        cls, start: npt.ArrayLike, radius: float, heading: float, **kwargs: Any
    ) -> CirclePath:
        """The horizontal circle of ``radius`` [m] that leaves ``start`` along ``heading`` [rad].

        The centre is on the left of the initial direction, so the lap is counter-clockwise.
        """
        radius = require_positive(radius, "radius")
        start = _vector3(start, "start")
        left = np.array([-math.sin(heading), math.cos(heading), 0.0])
        return cls(centre=start + radius * left, start=start, **kwargs)

    @property
    def radius(self) -> float:
        """Radius [m]."""
        return self._radius  # type: ignore[attr-defined]

    @property
    def length(self) -> float:
        """Length of the laps [m]."""
        return 2.0 * math.pi * self.radius * self.laps

    def point(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :class:`Path3`."""
        u = self._u  # type: ignore[attr-defined]
        v = np.cross(self.normal, u)
        angle = s / self.radius
        c, sn = math.cos(angle), math.sin(angle)
        radial = c * u + sn * v
        return (
            self.centre + self.radius * radial,
            -sn * u + c * v,
            -radial / self.radius,
        )


@dataclass(frozen=True)
class TimingLaw:
    r"""Rest-to-rest timing along a length L: the project's comfort speed profile.

    The speed rises from 0 to the cruise speed V with the septic smooth step of
    :class:`wmm_pin.speed_profile.SpeedProfile` (speed, acceleration and jerk continuous,
    acceleration and jerk zero at both ends), cruises and falls symmetrically; V and the ramp
    time are the fastest that keep the acceleration and jerk limits (a lower V on short paths).

    Attributes:
        length: L [m].
        speed: Largest (cruise) speed [m/s].
        accel: Largest acceleration [m/s^2].
        jerk: Largest jerk [m/s^3].
    """

    length: float
    speed: float
    accel: float = 0.2
    jerk: float = 1.0

    def __post_init__(self) -> None:
        """Validate: positive length, speed, acceleration and jerk; fit the profile."""
        from wmm_pin.speed_profile import SpeedProfile

        for name in ("length", "speed", "accel", "jerk"):
            object.__setattr__(self, name, require_positive(getattr(self, name), name))
        profile = SpeedProfile.fit(self.length, self.speed, self.accel, self.jerk)
        object.__setattr__(self, "_profile", profile)

    @property
    def duration(self) -> float:
        """Total time T [s]."""
        return self._profile.duration  # type: ignore[attr-defined]

    def at(self, t: float) -> tuple[float, float, float]:
        """(s [m], s' [m/s], s'' [m/s^2]) at time ``t`` [s], clamped to [0, T]."""
        return self._profile.at(t)  # type: ignore[attr-defined]

    def evaluate(self, times: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, s', s'' at many times, each shape (k,)."""
        return self._profile.evaluate(times)  # type: ignore[attr-defined]


def _rotation(value: npt.ArrayLike, field: str) -> np.ndarray:
    """``value`` as a rotation matrix (3 x 3, orthonormal, determinant +1), read-only."""
    try:
        matrix = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(field, "expected a 3 x 3 rotation matrix") from None
    if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
        raise InvalidParameter(field, "expected a 3 x 3 rotation matrix of finite numbers")
    if np.abs(matrix.T @ matrix - np.eye(3)).max() > 1e-6 or np.linalg.det(matrix) < 0.0:
        raise InvalidParameter(field, "is not a rotation (orthonormal, determinant +1)")
    matrix.flags.writeable = False
    return matrix


class EETrajectory:
    """An end-effector trajectory: a path timed by a rest-to-rest law (a ``Trajectory``).

    Attributes:
        path: The geometric path.
        timing: Its timing law.
        duration: Length of the motion [s].
        ee_rot: Constant desired orientation ``ee_to_world``, shape (3, 3), or ``None``.
    """

    def __init__(
        self,
        path: Path3,
        speed: float = 0.2,
        accel: float = 0.2,
        *,
        jerk: float = 1.0,
        ee_rot: npt.ArrayLike | None = None,
    ) -> None:
        """Time ``path`` at cruise ``speed`` [m/s], peak ``accel`` [m/s^2] and ``jerk`` [m/s^3].

        Raises:
            InvalidParameter: A speed, acceleration or jerk that is not positive, or an
                ``ee_rot`` that is not a rotation matrix (field ``ee_rot``).
        """
        self.path = path
        self.timing = TimingLaw(path.length, speed, accel, jerk)
        self.duration = self.timing.duration
        self.ee_rot = None if ee_rot is None else _rotation(ee_rot, "ee_rot")

    def at(self, t: float) -> EEReference:
        """The reference at ``t`` [s]."""
        return self.sample([t])[0]

    def sample(self, times: Sequence[float] | np.ndarray) -> list[EEReference]:
        """References at many times (the timing law evaluated once for all of them)."""
        times = np.asarray(times, dtype=float).reshape(-1)
        arc, rate, rate_dot = self.timing.evaluate(times)
        omega = None if self.ee_rot is None else np.zeros(3)
        references = []
        for t, s, sd, sdd in zip(times.tolist(), arc.tolist(), rate.tolist(), rate_dot.tolist(),
                                 strict=True):  # fmt: skip
            p, tangent, curvature = self.path.point(s)
            velocity = tangent * sd
            acceleration = curvature * (sd * sd) + tangent * sdd
            for array in (p, velocity, acceleration):
                array.flags.writeable = False
            references.append(EEReference(t, p, velocity, acceleration, self.ee_rot, omega))
        return references

    def points(self, count: int = 200) -> np.ndarray:
        """Positions along the whole path, shape (count, 3) [m]."""
        return np.array([self.path.point(s)[0] for s in np.linspace(0, self.path.length, count)])


def line(start: npt.ArrayLike, end: npt.ArrayLike, speed: float = 0.2, **kw: Any) -> EETrajectory:
    """Rest-to-rest motion along the segment from ``start`` to ``end`` [m]."""
    return EETrajectory(LinePath(np.asarray(start), np.asarray(end)), speed, **kw)


def circle(
    start: npt.ArrayLike, radius: float, heading: float = 0.0, speed: float = 0.2, **kw: Any
) -> EETrajectory:
    """One rest-to-rest lap of the horizontal circle leaving ``start`` along ``heading``."""
    return EETrajectory(CirclePath.through(start, radius, heading), speed, **kw)


def spline(waypoints: npt.ArrayLike | str | Path, speed: float = 0.2, **kw: Any) -> EETrajectory:
    """Rest-to-rest motion along a spline through ``waypoints`` (an array or a CSV file)."""
    if isinstance(waypoints, str | Path):
        waypoints = read_waypoints(waypoints)
    return EETrajectory(SplinePath(waypoints), speed, **kw)
