"""The gains and command limits of :class:`~controllers.sliding_mode.SlidingModeTracker`.

The defaults meet the acceptance figures of the paper's scenarios; ``docs/equations.md`` derives
each choice and ``examples/heading_term_ablation.py`` shows what the paper's own choices do.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass, fields

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_finite, require_positive

#: sigma of the heading term gamma_0 sigma phi_e in s2.
HEADING_TERMS = ("consistent", "paper")
#: How the two base reaching laws are solved for (v', w).
SOLVES = ("joint", "rows")
#: The paper's base law with the gains of issue 13's independent implementation (gamma_x =
#: gamma_y = 2, p = 1, q = 0.2, Phi = 0.002, the linear lateral term, no command limits but
#: |v'| <= 2 m/s^2, reversing at most 0.05 m/s); the heading term, gamma_0 and the damping are
#: left to the caller (the ablation's grid).
PAPER_LAW = {
    "lateral_band": math.inf,
    "gamma_x": 2.0,
    "gamma_y": 2.0,
    "p_x": 1.0,
    "p_y": 1.0,
    "q_x": 0.2,
    "q_y": 0.2,
    "boundary": 0.002,
    "accel_max": 2.0,
    "yaw_accel_max": math.inf,
    "wheel_accel_max": math.inf,
    "speed_max": math.inf,
    "reverse_max": 0.05,
}
#: How far above the reference's own peaks the command limits reach, at least.
HEADROOM = 1.5
_CHOICES = {"heading_term": HEADING_TERMS, "solve": SOLVES}
_ZERO_ALLOWED = ("reverse_max",)
_INF_ALLOWED = ("lateral_band", "accel_max", "yaw_accel_max", "wheel_accel_max", "speed_max")


@dataclass(frozen=True)
class SlidingModeGains:
    """Gains of :class:`~controllers.sliding_mode.SlidingModeTracker` and its command limits.

    Attributes:
        gamma_x: Surface s1 slope on x_e [1/s].
        gamma_y: Surface s2 slope on y_e [1/s].
        gamma_0: Surface s2 weight on phi_e, the lateral authority at rest [m/s].
        p_x: Proportional reaching rate of s1 [1/s].
        q_x: Constant reaching rate of s1 [m/s^2].
        p_y: Proportional reaching rate of s2 [1/s].
        q_y: Constant reaching rate of s2 [m/s^2].
        boundary: Boundary layer Phi of the base surfaces [m/s].
        gamma_theta: Joint surface slope [1/s].
        p_theta: Joint proportional reaching rate [1/s].
        q_theta: Joint constant reaching rate [rad/s^2].
        boundary_theta: Boundary layer of the joint surfaces [rad/s].
        lateral_band: Y of the lateral term gamma_y Y tanh(y_e / Y) in s2; at rest the surface
            asks for a heading error of at most gamma_y Y / gamma_0 (``inf`` for the paper's
            gamma_y y_e) [m].
        sign_width: epsilon of sat(y_e / epsilon), the paper's sgn(y_e), used with
            ``heading_term="paper"`` only [m].
        heading_term: ``"consistent"`` (sigma = 1) or ``"paper"`` (sigma = sgn(y_e)).
        solve: ``"joint"`` (the two reaching laws as one 2 x 2 system) or ``"rows"`` (the
            paper's eq. 14 row by row: v' with the last yaw rate, then w with that v').
        authority: Damping threshold: a singular value of M (or, row by row, a divisor) below
            it is damped [m/s].
        damping: Largest damping lambda_max [m/s].
        accel_max: Largest |v'| the tracker commands [m/s^2].
        yaw_accel_max: Largest |w'| the tracker commands [rad/s^2].
        wheel_accel_max: Largest wheel angular acceleration (v' +- b w') / r [rad/s^2].
        speed_max: Largest forward speed the tracker commands [m/s].
        reverse_max: Largest reverse speed the tracker commands; below gamma_0 with
            ``heading_term="consistent"``, 0 to never reverse [m/s].
    """

    gamma_x: float = 2.5
    gamma_y: float = 8.0
    gamma_0: float = 0.8
    p_x: float = 3.0
    q_x: float = 0.05
    p_y: float = 1.5
    q_y: float = 0.05
    boundary: float = 0.05
    gamma_theta: float = 4.0
    p_theta: float = 8.0
    q_theta: float = 0.2
    boundary_theta: float = 0.05
    lateral_band: float = 1.0 / 12.0
    sign_width: float = 0.01
    heading_term: str = "consistent"
    solve: str = "joint"
    authority: float = 0.1
    damping: float = 0.1
    accel_max: float = 1.0
    yaw_accel_max: float = 4.0
    wheel_accel_max: float = 25.0
    speed_max: float = 0.75
    reverse_max: float = 0.1

    def __post_init__(self) -> None:
        """Validate: numbers finite and positive (where said, inf or 0), known choices."""
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _CHOICES:
                choices = _CHOICES[f.name]
                if not isinstance(value, str) or value not in choices:
                    raise InvalidParameter(f.name, f"{value!r} is not one of {', '.join(choices)}")
                continue
            if f.name in _ZERO_ALLOWED:
                number = require_finite(value, f.name)
                if number < 0.0:
                    raise InvalidParameter(f.name, f"must be zero or positive, got {number}")
            else:
                number = require_positive(value, f.name, allow_inf=f.name in _INF_ALLOWED)
            object.__setattr__(self, f.name, number)
        if self.heading_term == "consistent" and self.reverse_max >= self.gamma_0:
            raise InvalidParameter(
                "reverse_max",
                f"{self.reverse_max} must stay below gamma_0 = {self.gamma_0}: at v = -gamma_0 "
                "the base law is singular",
            )

    def with_headroom(
        self,
        peak_v: float,
        peak_v_dot: float,
        peak_w_dot: float,
        half_track: float,
        wheel_radius: float,
        keep: Collection[str] = (),
    ) -> SlidingModeGains:
        """The gains with each command limit raised, where needed, to 1.5 x the reference's peak.

        The default limits are sized for the paper's planner limits (1.5 x Scenario 2's cruise);
        a faster reference (the planner's limits raised) would otherwise be out of reach of the
        tracker's own limits, and the run would lag its reference for good. Limits are only raised,
        never lowered, and those named in ``keep`` (given by the user) are left alone.

        Args:
            peak_v: Largest |v_d| of the reference [m/s].
            peak_v_dot: Largest |v_d'| [m/s^2].
            peak_w_dot: Largest |w_d'| [rad/s^2].
            half_track: The base's half track b [m].
            wheel_radius: Its wheel radius r [m].
            keep: Names of limits not to change.
        """
        needed = {
            "speed_max": HEADROOM * peak_v,
            "accel_max": HEADROOM * peak_v_dot,
            "yaw_accel_max": HEADROOM * peak_w_dot,
            "wheel_accel_max": HEADROOM * (peak_v_dot + half_track * peak_w_dot) / wheel_radius,
        }
        raised = {
            name: value
            for name, value in needed.items()
            if name not in keep and value > getattr(self, name)
        }
        return self.replace(**raised) if raised else self

    def replace(self, **changes: object) -> SlidingModeGains:
        """A copy with some gains changed."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return SlidingModeGains(**values)
