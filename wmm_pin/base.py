"""The differential-drive base: wheel geometry and the map between wheel speeds and (v, w)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_positive

#: Smallest wheel radius [m]: below it the wheel speeds (v / r) of any motion overflow the
#: trackers' QPs.
MIN_WHEEL_RADIUS = 1e-6


@dataclass(frozen=True)
class DiffDriveBase:
    r"""Parameters of a differential-drive (unicycle) base.

    The wheel speeds follow the paper's eq. (15):

    .. math::

        \omega_{left} = (v - b\,\omega) / r, \qquad \omega_{right} = (v + b\,\omega) / r

    Wheel pairs are ordered (left, right) everywhere.

    Attributes:
        wheel_radius: Wheel radius r, at least :data:`MIN_WHEEL_RADIUS` [m].
        half_track: Half the distance between the wheels b [m].
        max_wheel_speed: Largest wheel angular speed [rad/s]; ``inf`` for none.
    """

    wheel_radius: float
    half_track: float
    max_wheel_speed: float = math.inf

    def __post_init__(self) -> None:
        """Validate: radius and half track finite and positive, speed limit positive."""
        radius = require_positive(self.wheel_radius, "wheel_radius")
        if radius < MIN_WHEEL_RADIUS:
            raise InvalidParameter(
                "wheel_radius", f"must be at least {MIN_WHEEL_RADIUS:g} m, got {radius:g}"
            )
        object.__setattr__(self, "wheel_radius", radius)
        object.__setattr__(self, "half_track", require_positive(self.half_track, "half_track"))
        limit = require_positive(self.max_wheel_speed, "max_wheel_speed", allow_inf=True)
        object.__setattr__(self, "max_wheel_speed", limit)

    def wheel_speeds(self, v: float, w: float) -> tuple[float, float]:
        """Wheel angular speeds for a base velocity (eq. 15).

        Args:
            v: Forward speed [m/s].
            w: Yaw rate [rad/s].

        Returns:
            (left, right) wheel speeds [rad/s].
        """
        r, b = self.wheel_radius, self.half_track
        return (v - b * w) / r, (v + b * w) / r

    def body_velocity(self, left: float, right: float) -> tuple[float, float]:
        """Base velocity from wheel speeds (the inverse of eq. 15).

        Args:
            left: Left wheel speed [rad/s].
            right: Right wheel speed [rad/s].

        Returns:
            (v [m/s], w [rad/s]).
        """
        r = self.wheel_radius
        return 0.5 * r * (right + left), 0.5 * r * (right - left) / self.half_track

    def wheel_speed_ratio(self, v: float, w: float) -> float:
        """Largest |wheel speed| over the limit (at most 1 means within limits)."""
        r, b = self.wheel_radius, self.half_track
        return (abs(v) + b * abs(w)) / (r * self.max_wheel_speed)

    def saturate(self, v: float, w: float) -> tuple[float, float]:
        """Scale (v, w) down uniformly so that no wheel exceeds its limit.

        The direction of the motion (the path curvature w / v) is kept.

        Returns:
            (v, w), unchanged when already within the limit.
        """
        ratio = self.wheel_speed_ratio(v, w)
        if ratio <= 1.0:
            return v, w
        return v / ratio, w / ratio
