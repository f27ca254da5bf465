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


def require_finite(
    value: float, field: str, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """``value`` as a float, or ``error`` (an :class:`InvalidParameter`) naming ``field``."""
    if isinstance(value, bool):
        raise error(field, f"expected a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise error(field, f"expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise error(field, f"must be finite, got {number}")
    return number


def require_number(
    value: object, field: str, error: type[InvalidParameter] = InvalidParameter
) -> float:
    """``value`` as a float if it is a finite int or float (not a bool, not a string).

    For values read from files (TOML), where a string or a boolean is a mistake to report.
    """
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise error(field, f"expected a finite number, got {value!r}")
    return float(value)


def require_positive(value: float, field: str, allow_inf: bool = False) -> float:
    """``value`` as a float if > 0 (finite unless ``allow_inf``), else raise naming ``field``."""
    if allow_inf and isinstance(value, int | float) and value == math.inf:
        return math.inf
    number = require_finite(value, field)
    if number <= 0.0:
        raise InvalidParameter(field, f"must be positive, got {number}")
    return number
