r"""The paper's sliding-mode trajectory tracker, for a unicycle base and any number of arm joints.

Errors in the desired frame (Fig. 4 of the paper):

.. math::

    x_e = \cos\phi_d (x - x_d) + \sin\phi_d (y - y_d), \quad
    y_e = -\sin\phi_d (x - x_d) + \cos\phi_d (y - y_d), \quad
    \phi_e = \phi - \phi_d, \quad \theta_{e,i} = \theta_i - \theta_{d,i}

with :math:`\dot x_e = v \cos\phi_e - v_d + \omega_d y_e` and
:math:`\dot y_e = v \sin\phi_e - \omega_d x_e`. Sliding surfaces (eq. 9), with
:math:`\Lambda(y_e) = Y \tanh(y_e / Y)`:

.. math::

    s_1 = \dot x_e + \gamma_x x_e, \quad
    s_2 = \dot y_e + \gamma_y \Lambda(y_e) + \gamma_0 \sigma \phi_e, \quad
    s_{\theta,i} = \dot\theta_{e,i} + \gamma_{\theta} \theta_{e,i}

and the reaching law :math:`\dot s = -p s - q\,\mathrm{sat}(s / \Phi)` (eq. 11). For the base,
with :math:`u = (\dot v, \omega - \omega_d)`, the two reaching laws are one linear system
:math:`M u = A`:

.. math::

    M = \begin{bmatrix} \cos\phi_e & -v \sin\phi_e \\
                        \sin\phi_e & v \cos\phi_e + \gamma_0 \sigma \end{bmatrix}, \quad
    \det M = v + \gamma_0 \sigma \cos\phi_e

    A_1 = -p_1 s_1 - q_1 \mathrm{sat}(s_1/\Phi) - \gamma_x \dot x_e - \dot\omega_d y_e
          - \omega_d \dot y_e + \dot v_d

    A_2 = -p_2 s_2 - q_2 \mathrm{sat}(s_2/\Phi) - \gamma_y \Lambda'(y_e) \dot y_e
          + \dot\omega_d x_e + \omega_d \dot x_e

``solve="joint"`` solves it as one system, with a selective damped least squares (only a
direction whose singular value falls below ``authority`` is damped); ``solve="rows"`` is the
paper's print of eq. (14), row 1 for :math:`\dot v` with the last yaw rate, then row 2 for
:math:`\omega`, each division damped alike. ``heading_term`` chooses :math:`\sigma = 1`
(``"consistent"``, the default) or the paper's :math:`\mathrm{sgn}(y_e)`; ``docs/equations.md``
shows where each fails and why.

**Commands within the base's limits, from the first step.** The tracker commands
accelerations; the speeds it sends are their integrals. :math:`\dot v` is kept within
``accel_max`` and so that v stays in [-``reverse_max``, ``speed_max``] over the next period;
when that clamps it, the lateral row is solved again with the :math:`\dot v` that will be
applied (so s2 still follows its reaching law). The yaw rate is a state too: it moves towards
the law's :math:`\omega` within ``yaw_accel_max``, and :math:`|\dot v| + b |\dot\omega|` is
kept within r ``wheel_accel_max`` (both scaled down together). (v, w) are scaled down together
if a wheel would exceed its speed limit (eq. 15).

**The arm.** :math:`\ddot\theta_c = \ddot\theta_d - p_\theta s_\theta - q_\theta
\mathrm{sat}(s_\theta/\Phi_\theta) - \gamma_\theta \dot\theta_e` (the paper's law prints it
without the desired acceleration). The joint rates are clamped to their limits and so as not to
cross a position limit within the next period.

**Discretisation.** Each speed is held over one period, so the tracker sends its value at the
middle of the period (the mean of the continuous command to second order); the forward speed is
kept as :math:`v_d + \delta` with only the feedback part :math:`\dot\delta = \dot v - \dot v_d`
integrated, so the feed-forward is exact.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.sliding_mode_gains import HEADING_TERMS, SOLVES, SlidingModeGains
from controllers.sliding_mode_solve import damped_inverse, damped_solve, rows_solve
from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import wrap_angle
from wmm_pin.reference import PostureReference, Reference, require_posture
from wmm_pin.robot import WMM
from wmm_pin.state import Command, State, frozen_floats

__all__ = [
    "HEADING_TERMS",
    "SOLVES",
    "SlidingModeGains",
    "SlidingModeTracker",
    "damped_inverse",
    "damped_solve",
    "rows_solve",
]


def _clamp(z: float, low: float, high: float) -> float:
    return low if z < low else (high if z > high else z)


class SlidingModeTracker:
    """Sliding-mode tracking of a base + joint reference (see the module docstring).

    Args:
        robot: The robot (wheel geometry and limits, joint limits).
        gains: The gains and command limits; the defaults meet the paper's scenarios.
        period: Control period [s]: the tracker integrates its accelerations over it.

    Attributes:
        diagnostic_names: ("s1", "s2", "s_theta_1", ...).
        diagnostics: The sliding variables of the last command, (2 + n_arm) floats.
        v: The forward speed at the start of the next period (an integrator state) [m/s].
        w: The yaw rate at the start of the next period (an integrator state) [rad/s].
        saturated: Whether the last command was scaled down to the wheel speed limit.
    """

    def __init__(self, robot: WMM, gains: SlidingModeGains | None = None, period: float = 1e-3):
        """Set up for ``robot``; call :meth:`reset` before the first command."""
        if not (isinstance(period, int | float) and math.isfinite(period) and period > 0):
            raise InvalidParameter(
                "period", f"must be a positive number of seconds, got {period!r}"
            )
        self.robot = robot
        self.period = float(period)
        self.gains = gains = gains or SlidingModeGains()
        n = robot.n_arm
        self.diagnostic_names = ("s1", "s2", *(f"s_theta_{i + 1}" for i in range(n)))
        self.diagnostics: tuple[float, ...] = (0.0,) * (2 + n)
        self._n_arm = n
        self._arm_shape = (n,)
        self._frozen = frozen_floats(n)
        limits = robot.qdot_max.tolist(), robot.q_lower.tolist(), robot.q_upper.tolist()
        self._joint_limits = limits  # (rates, lowers, uppers), a list of floats each
        self.v = 0.0
        self.w = 0.0
        self._dv = 0.0  # integrated feedback part of v: v = v_d + _dv
        self._qdot = [0.0] * n  # joint rates at the start of the next period
        self._dq = [0.0] * n  # integrated feedback part of the joint rates
        self.saturated = False

    @property
    def gains(self) -> SlidingModeGains:
        """The gains and command limits."""
        return self._gains

    @gains.setter
    def gains(self, gains: SlidingModeGains) -> None:
        if not isinstance(gains, SlidingModeGains):
            raise InvalidParameter("gains", f"expected SlidingModeGains, got {gains!r}")
        self._gains = g = gains
        # the gains as one tuple of floats, unpacked in one go by the hot loop
        self._law = (
            g.gamma_x, g.gamma_y, g.gamma_0, g.sign_width, g.lateral_band, g.p_x, g.q_x,
            g.boundary, g.p_y, g.q_y, g.authority, g.damping, g.accel_max, g.reverse_max,
            g.speed_max, g.heading_term == "paper", g.solve == "rows",
        )  # fmt: skip
        base = self.robot.base
        self._limits = (
            g.yaw_accel_max, base.half_track, base.wheel_radius * g.wheel_accel_max,
            g.reverse_max, g.speed_max,
        )  # fmt: skip
        self._wheel_speed_ratio = base.wheel_speed_ratio  # (bound once: the hot loop's)
        self._joint_gains = (g.gamma_theta, g.p_theta, g.q_theta, g.boundary_theta)

    def reset(self, state: State, reference: Reference, v: float = 0.0, w: float = 0.0) -> None:
        """Start from ``state`` moving at forward speed ``v`` and yaw rate ``w``, arm at rest.

        Raises:
            WrongReference: ``reference`` is not a :class:`~wmm_pin.reference.PostureReference`.
        """
        ref = require_posture(reference, "SlidingModeTracker")
        self.robot.check_state(state)
        self.v, self.w = float(v), float(w)
        self._dv = self.v - ref.v
        n = self.robot.n_arm
        self._qdot = [0.0] * n
        self._dq = [-rate for rate in ref.qdot.tolist()]
        self.diagnostics = (0.0,) * (2 + n)
        self.saturated = False

    @property
    def qdot(self) -> np.ndarray:
        """The joint rates at the start of the next period (the integrator state), (n_arm,)."""
        return np.array(self._qdot)

    def command(self, t: float, state: State, reference: Reference) -> Command:
        """The (v, w, qdot) to hold over the next period.

        Raises:
            WrongReference: ``reference`` is not a :class:`~wmm_pin.reference.PostureReference`.
        """
        ref = reference
        if type(ref) is not PostureReference:
            ref = require_posture(reference, "SlidingModeTracker")
        (gamma_x, gamma_y, gamma_0, sign_width, band, p_x, q_x, boundary, p_y, q_y, authority,
         damping, accel_max, reverse_max, speed_max, paper_sigma, rows) = self._law  # fmt: skip
        _, x_d, y_d, phi_d, v_d, vd_dot, w_d, wd_dot, q_d, qdot_d, qddot_d = ref
        # the errors in the desired frame (x_e, y_e, phi_e), phi_e wrapped to [-pi, pi)
        cd, sd = math.cos(phi_d), math.sin(phi_d)
        dx, dy = state.x - x_d, state.y - y_d
        x_e, y_e = cd * dx + sd * dy, -sd * dx + cd * dy
        phi_e = wrap_angle(state.phi - phi_d)
        v = v_d + self._dv  # the speed now
        c, s = math.cos(phi_e), math.sin(phi_e)
        xe_dot = v * c - v_d + w_d * y_e
        ye_dot = v * s - w_d * x_e
        if paper_sigma:
            z = y_e / sign_width
            k0 = gamma_0 * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z))
        else:
            k0 = gamma_0
        if band == math.inf:
            lateral, gy_dot = y_e, gamma_y
        else:
            # gamma_y Y tanh(y_e / Y): gamma_y y_e near the path, bounded far from it; its time
            # derivative is gy_dot * ye_dot, continuous
            th = math.tanh(y_e / band)
            lateral, gy_dot = band * th, gamma_y * (1.0 - th * th)
        s1 = xe_dot + gamma_x * x_e
        s2 = ye_dot + gamma_y * lateral + k0 * phi_e
        z1, z2 = s1 / boundary, s2 / boundary
        a1 = (
            -p_x * s1
            - q_x * (1.0 if z1 > 1.0 else (-1.0 if z1 < -1.0 else z1))
            - gamma_x * xe_dot
            - wd_dot * y_e
            - w_d * ye_dot
            + vd_dot
        )
        a2 = (
            -p_y * s2
            - q_y * (1.0 if z2 > 1.0 else (-1.0 if z2 < -1.0 else z2))
            - gy_dot * ye_dot
            + wd_dot * x_e
            + w_d * xe_dot
        )
        m22 = v * c + k0
        if rows:
            v_dot, dw = rows_solve(c, -v * s, s, m22, a1, a2, self.w - w_d, authority, damping)
        else:
            v_dot, dw = damped_solve(c, -v * s, s, m22, a1, a2, authority, damping)
        h = self.period
        low = (-reverse_max - v) / h
        if low < -accel_max:
            low = -accel_max
        high = (speed_max - v) / h
        if high > accel_max:
            high = accel_max
        if not low <= v_dot <= high:
            # saturation-aware: the lateral row with the v' that will be applied
            v_dot = _clamp(v_dot, low, high)
            dw = (a2 - s * v_dot) * damped_inverse(m22, authority, damping)
        v_new, w_new = self._advance(v_d, vd_dot, w_d, wd_dot, v, v_dot, dw)
        if self._n_arm:
            qdot, self.diagnostics = self._joint_rates(state.q, q_d, qdot_d, qddot_d, s1, s2)
        else:
            qdot = self._frozen()
            self.diagnostics = (s1, s2)
        return Command.trusted(v_new, w_new, qdot)

    def _advance(
        self,
        v_d: float,
        vd_dot: float,
        w_d: float,
        wd_dot: float,
        v: float,
        v_dot: float,
        dw: float,
    ) -> tuple[float, float]:
        """Integrate (v', w') over the period within the limits; the midpoint speeds to send."""
        yaw_accel_max, half_track, rim_accel, reverse_max, speed_max = self._limits
        h = self.period
        # the yaw rate moves towards the law's w_d + dw (reached at the end of the period)
        w_dot = (w_d + h * wd_dot + dw - self.w) / h
        w_dot = _clamp(w_dot, -yaw_accel_max, yaw_accel_max)
        need = abs(v_dot) + half_track * abs(w_dot)
        if need > rim_accel:  # a wheel would accelerate too fast: scale both down
            scale = rim_accel / need
            v_dot *= scale
            w_dot *= scale
        feedback = v_dot - vd_dot
        # held over [t, t + h], the mean of the continuous command is its value at t + h / 2
        v_new = _clamp(v + 0.5 * h * v_dot, -reverse_max, speed_max)
        w_new = self.w + 0.5 * h * w_dot
        self._dv += feedback * h
        self.w += h * w_dot
        ratio = self._wheel_speed_ratio(v_new, w_new)
        self.saturated = ratio > 1.0
        if self.saturated:
            # anti-windup: the speeds reached are the ones sent
            v_new, w_new = v_new / ratio, w_new / ratio
            self._dv = v_new - (v_d + h * vd_dot)
            self.w = w_new
        self.v = v_d + h * vd_dot + self._dv
        return v_new, w_new

    def _joint_rates(
        self,
        q: np.ndarray,
        ref_q: np.ndarray,
        ref_qdot: np.ndarray,
        ref_qddot: np.ndarray,
        s1: float,
        s2: float,
    ) -> tuple[np.ndarray, tuple[float, ...]]:
        """The joint rates to send and the diagnostics (s1, s2, s_theta...)."""
        # Plain floats: for a handful of joints this is several times faster than numpy.
        shape = self._arm_shape
        if not (ref_q.shape == shape and ref_qdot.shape == shape and ref_qddot.shape == shape):
            raise InvalidParameter(
                "reference.q", f"the reference's arm rows must have {shape[0]} entries each"
            )
        if q.shape != shape:
            raise InvalidParameter("state.q", f"has {q.shape[0]} entries, the arm {shape[0]}")
        h = self.period
        gt, pt, qt, width = self._joint_gains
        half_h = 0.5 * h
        sent: list[float] = []
        speeds: list[float] = []
        integrals: list[float] = []
        sliding = [s1, s2]
        rates_max, lowers, uppers = self._joint_limits
        # every size checked: a plain zip, cheaper than a strict one
        for qi, qref, qdi, qddi, now, dq, vmax, lower, upper in zip(
            q.tolist(),
            ref_q.tolist(),
            ref_qdot.tolist(),
            ref_qddot.tolist(),
            self._qdot,
            self._dq,
            rates_max,
            lowers,
            uppers,
            strict=False,
        ):
            e = qi - qref
            e_dot = now - qdi
            s = e_dot + gt * e
            sliding.append(s)
            # feedback part of the joint acceleration (the feed-forward is qdd_d)
            z = s / width
            feedback = -pt * s - qt * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z)) - gt * e_dot
            rate = qdi + half_h * (qddi + feedback) + dq  # the midpoint, as for v
            dq += feedback * h
            # velocity limit, then do not cross a position limit within the next period
            if rate > vmax:
                rate = vmax
            elif rate < -vmax:
                rate = -vmax
            bound = (upper - qi) / h
            if rate > bound:
                rate = bound
            bound = (lower - qi) / h
            if rate < bound:
                rate = bound
            speed = qdi + h * qddi + dq  # the rate at t + h
            if speed > vmax:  # anti-windup
                dq -= speed - vmax
                speed = vmax
            elif speed < -vmax:
                dq -= speed + vmax
                speed = -vmax
            sent.append(rate)
            speeds.append(speed)
            integrals.append(dq)
        self._qdot, self._dq = speeds, integrals
        return self._frozen(*sent), tuple(sliding)
