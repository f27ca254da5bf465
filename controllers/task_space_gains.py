"""Gains and weights of the task-space tracker (:mod:`controllers.task_space`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from wmm_pin.errors import InvalidParameter


@dataclass(frozen=True)
class TaskSpaceGains:
    """Gains and weights of :class:`TaskSpaceTracker`.

    Attributes:
        surface: G, slope of the sliding surface [1/s].
        proportional: P, proportional reaching rate [1/s].
        switching: Q, gain of the saturated reaching term [m/s^2].
        boundary: Phi, boundary layer of the saturation [m/s].
        rotation_weight: Weight of the orientation rows (0: position only).
        posture_weight: w_p, weight of the posture term.
        posture_gain: k_p, rate at which the posture term pulls the joints back [1/s].
        centring_weight: w_c, weight of the pull towards the middle of limited joints.
        damping: w_d, weight of the small-velocity term.
        limit_gain: k_l, gain of the joint-limit velocity damper [1/s].
        limit_margin: m, distance kept from each joint limit [rad or m].
    """

    surface: float = 3.0
    proportional: float = 3.0
    switching: float = 0.02
    boundary: float = 0.01
    rotation_weight: float = 0.0
    posture_weight: float = 0.02
    posture_gain: float = 1.0
    centring_weight: float = 0.0
    damping: float = 1e-4
    limit_gain: float = 5.0
    limit_margin: float = 0.02

    def __post_init__(self) -> None:
        """Validate: every gain finite, positive where a zero makes no sense."""
        for name in ("surface", "proportional", "boundary", "limit_gain", "damping"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidParameter(name, f"must be a positive number, got {value!r}")
        for name in (
            "switching",
            "rotation_weight",
            "posture_weight",
            "posture_gain",
            "centring_weight",
            "limit_margin",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise InvalidParameter(name, f"must be a non-negative number, got {value!r}")
