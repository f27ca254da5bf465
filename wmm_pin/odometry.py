r"""Wheel encoders and the odometric pose estimator of the paper's robot.

The paper's base sends wheel speed commands to its motors and reads back encoder counts
N_R, N_L, from which a pose estimator integrates the base pose. Between two readings, the
wheels turned by :math:`\Delta\theta_{R,L} = 2\pi \Delta N_{R,L} / N`, so the base moved by

.. math::

    \Delta s = r (\Delta\theta_R + \Delta\theta_L) / 2, \qquad
    \Delta\phi = r (\Delta\theta_R - \Delta\theta_L) / (2 b)

along an arc, which the estimator integrates exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wmm_pin.base import DiffDriveBase
from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import TWO_PI, arc_step, require_finite


@dataclass(frozen=True)
class WheelEncoder:
    """An incremental encoder on a wheel.

    Attributes:
        ticks_per_rev: Counts per wheel revolution (after any gearing).
    """

    ticks_per_rev: int

    def __post_init__(self) -> None:
        """Validate: a positive whole number of ticks."""
        if isinstance(self.ticks_per_rev, bool) or not isinstance(self.ticks_per_rev, int):
            raise InvalidParameter(
                "ticks_per_rev", f"expected an integer, got {self.ticks_per_rev!r}"
            )
        if self.ticks_per_rev <= 0:
            raise InvalidParameter("ticks_per_rev", f"must be positive, got {self.ticks_per_rev}")

    @property
    def resolution(self) -> float:
        """Angle of one tick [rad]."""
        return TWO_PI / self.ticks_per_rev

    def count(self, angle: float) -> int:
        """Counter value for a wheel that has turned ``angle`` [rad] since the count was 0."""
        return math.floor(angle / self.resolution)


class Odometry:
    """Pose estimator from wheel encoder counts.

    Args:
        base: Wheel radius and half track.
        encoder: Resolution of both encoders.
        pose: Initial pose (x [m], y [m], phi [rad]).
    """

    def __init__(
        self,
        base: DiffDriveBase,
        encoder: WheelEncoder,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Start at ``pose`` with both counters at 0."""
        self.base = base
        self.encoder = encoder
        self.reset(pose)

    def reset(self, pose: tuple[float, float, float], counts: tuple[int, int] = (0, 0)) -> None:
        """Restart the estimate at ``pose`` with the counters reading ``counts`` (left, right)."""
        self.x, self.y, self.phi = (
            require_finite(pose[0], "pose.x"),
            require_finite(pose[1], "pose.y"),
            require_finite(pose[2], "pose.phi"),
        )
        self._last = (int(counts[0]), int(counts[1]))

    @property
    def pose(self) -> tuple[float, float, float]:
        """The current estimate (x, y, phi)."""
        return (self.x, self.y, self.phi)

    def update(self, count_left: int, count_right: int) -> tuple[float, float, float]:
        """Take a new pair of counter readings (left, right) and return the updated estimate."""
        res = self.encoder.resolution
        d_left = (count_left - self._last[0]) * res
        d_right = (count_right - self._last[1]) * res
        self._last = (count_left, count_right)
        r, b = self.base.wheel_radius, self.base.half_track
        ds = 0.5 * r * (d_right + d_left)
        dphi = 0.5 * r * (d_right - d_left) / b
        self.x, self.y = arc_step(self.x, self.y, self.phi, ds, dphi)
        self.phi += dphi
        return self.pose

    def heading_bound(self) -> float:
        """Largest heading error [rad] from quantisation: r times two ticks over 2 b."""
        return self.base.wheel_radius * self.encoder.resolution / self.base.half_track

    def distance_bound(self) -> float:
        """Largest error on the distance travelled [m] from quantisation: r times one tick."""
        return self.base.wheel_radius * self.encoder.resolution
