"""Small planar-geometry helpers shared by the whole library."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InvalidParameter

TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """Wrap an angle to [-pi, pi).

    Args:
        angle: Angle [rad].

    Returns:
        The same direction as an angle in [-pi, pi) [rad].
    """
    return (angle + math.pi) % TWO_PI - math.pi


def wrap_angles(angles: npt.ArrayLike) -> np.ndarray:
    """Vectorised :func:`wrap_angle`."""
    return (np.asarray(angles, dtype=float) + np.pi) % TWO_PI - np.pi


def rotation_z(phi: float) -> np.ndarray:
    """The 3 x 3 rotation about z by ``phi`` [rad]."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def arc_step(x: float, y: float, phi: float, ds: float, dphi: float) -> tuple[float, float]:
    """Position after moving ``ds`` along an arc that turns by ``dphi``, from (x, y, phi).

    The exact exponential of SE(2) for the body twist (ds, 0, dphi), with series expansions
    of sin(dphi)/dphi and (1 - cos(dphi))/dphi for small turns (exact to round-off).
    Pinocchio 4.1's planar ``integrate`` drops the (1 - cos)/dphi term for turns below about
    1e-8 rad, which moves the base ds * dphi / 2 sideways; the plants use this instead for
    the base translation.
    """
    if abs(dphi) < 1e-4:
        d2 = dphi * dphi
        sinc = 1.0 - d2 / 6.0 * (1.0 - d2 / 20.0)
        cosc = dphi * (0.5 - d2 / 24.0 * (1.0 - d2 / 30.0))
    else:
        sinc = math.sin(dphi) / dphi
        cosc = (1.0 - math.cos(dphi)) / dphi
    bx, by = ds * sinc, ds * cosc
    c, s = math.cos(phi), math.sin(phi)
    return x + c * bx - s * by, y + s * bx + c * by


def clamp_each(values: list[float], bound: float) -> list[float]:
    """Each of ``values`` clamped to [-bound, bound] (floats, for the plants' hot steps)."""
    return [bound if v > bound else (-bound if v < -bound else v) for v in values]


def lateral_velocities(x: np.ndarray, y: np.ndarray, phi: np.ndarray, dt: float) -> np.ndarray:
    """Body-frame lateral velocity [m/s] of the constant twist between consecutive samples.

    The residual of the nonholonomic constraint (eq. 7) over each step of a sampled base
    trajectory, shape (N - 1,); zero when the base moved along arcs of constant (v, w).
    """
    dx, dy, dphi = np.diff(x), np.diff(y), np.diff(phi)
    c, s = np.cos(phi[:-1]), np.sin(phi[:-1])
    bx, by = c * dx + s * dy, -s * dx + c * dy
    # log map of SE(2): v_y = -(dphi / 2) bx + (dphi / 2) cot(dphi / 2) by
    half = 0.5 * dphi
    small = np.abs(half) < 1e-4
    safe = np.where(small, 1.0, half)
    h2 = half * half
    half_cot = np.where(small, 1.0 - h2 / 3.0 * (1.0 + h2 / 15.0), safe / np.tan(safe))
    return (-half * bx + half_cot * by) / dt


def require_finite(
    value: object, field: str, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """``value`` as a float, or ``error`` (an :class:`InvalidParameter`) naming ``field``.

    Numbers of any numeric type are converted; booleans and strings are refused.
    """
    if isinstance(value, bool | str | bytes):
        raise error(field, f"expected a number, got {value!r}")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise error(field, f"expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise error(field, f"must be finite, got {number}")
    return number


def require_number(
    value: object, field: str, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """``value`` as a float if it is a finite int or float (not a bool, not a string).

    For values read from files (TOML) and options, where a string or a boolean is a mistake to
    report rather than a value to convert.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise error(field, f"expected a finite number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise error(field, f"expected a finite number, got {number}")
    return number


def require_non_negative(
    value: object, field: str, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """:func:`require_number`, and at least 0."""
    number = require_number(value, field, error)
    if number < 0.0:
        raise error(field, f"must be >= 0, got {number}")
    return number


def require_positive(
    value: object,
    field: str,
    allow_inf: bool = False,
    error: type[InvalidParameter] = InvalidParameter,
) -> float:
    """``value`` as a float if > 0 (finite unless ``allow_inf``), else raise naming ``field``."""
    if allow_inf and isinstance(value, int | float) and value == math.inf:
        return math.inf
    number = require_finite(value, field, error)
    if number <= 0.0:
        raise error(field, f"must be positive, got {number}")
    return number
