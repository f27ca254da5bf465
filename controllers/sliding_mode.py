r"""The paper's sliding-mode trajectory tracker, for a unicycle base and any number of arm joints.

Errors in the desired frame (Fig. 4 of the paper):

.. math::

    x_e = \cos\phi_d (x - x_d) + \sin\phi_d (y - y_d), \quad
    y_e = -\sin\phi_d (x - x_d) + \cos\phi_d (y - y_d), \quad
    \phi_e = \phi - \phi_d, \quad \theta_{e,i} = \theta_i - \theta_{d,i}

with :math:`\dot x_e = v \cos\phi_e - v_d + \omega_d y_e` and
:math:`\dot y_e = v \sin\phi_e - \omega_d x_e`. Sliding surfaces (eq. 9):

.. math::

    s_1 = \dot x_e + \gamma_x x_e, \quad
    s_2 = \dot y_e + \gamma_y Y \tanh(y_e / Y) + \gamma_0 \sigma \phi_e, \quad
    s_{\theta,i} = \dot\theta_{e,i} + \gamma_{\theta} \theta_{e,i}

and the reaching law :math:`\dot s = -p s - q\,\mathrm{sat}(s / \Phi)` (eq. 11, with the
saturation the paper uses against chattering). For the base, with :math:`u = (\dot v, \omega -
\omega_d)`, the two reaching laws are one linear system :math:`M u = A`:

.. math::

    M = \begin{bmatrix} \cos\phi_e & -v \sin\phi_e \\
                        \sin\phi_e & v \cos\phi_e + \gamma_0 \sigma \end{bmatrix}, \quad
    \det M = v + \gamma_0 \sigma \cos\phi_e

    A_1 = -p_1 s_1 - q_1 \mathrm{sat}(s_1/\Phi) - \gamma_x \dot x_e - \dot\omega_d y_e
          - \omega_d \dot y_e + \dot v_d

    A_2 = -p_2 s_2 - q_2 \mathrm{sat}(s_2/\Phi) - \gamma_y (1 - \tanh^2(y_e/Y)) \dot y_e
          + \dot\omega_d x_e + \omega_d \dot x_e

**The heading term.** The paper takes :math:`\sigma = \mathrm{sgn}(y_e)`. On the surface
:math:`s_2 = 0` at small angles, :math:`(v + \gamma_0\sigma)\phi_e \approx -\gamma_y y_e`: with
:math:`y_e < 0` and :math:`v < \gamma_0` the commanded heading error has the wrong sign and the
base turns away from its path (Scenario 2 starts exactly there). With :math:`\sigma = 1` (this
module's default, ``heading_term="consistent"``) the relation reads
:math:`\phi_e \approx -\gamma_y y_e / (v + \gamma_0)`, which points the base towards the path for
either sign of :math:`y_e` at every forward speed, keeps :math:`\det M = v + \gamma_0\cos\phi_e
> 0` while driving forward, and is the paper's law unchanged wherever :math:`y_e > 0`.
``heading_term="paper"`` keeps :math:`\sigma = \mathrm{sat}(y_e / \epsilon)` for comparison.

**The lateral band.** Near the path, :math:`\gamma_y Y \tanh(y_e/Y) \approx \gamma_y y_e` is
the paper's term. Far from it (:math:`|y_e| \gg Y`) it is bounded by :math:`\gamma_y Y`, so the
heading the surface asks for, :math:`\phi_e \approx -\gamma_y Y\,\mathrm{sgn}(y_e) / (v +
\gamma_0)`, stays moderate however large the initial lateral error: a bounded approach angle far
from the path, exponential convergence at rate :math:`\gamma_y v / (v + \gamma_0)` near it.
``lateral_band=inf`` gives the paper's linear term.

**Reversing.** Between :math:`v = 0` and :math:`v = -\gamma_0` the heading term points the
base the wrong way for backward motion, and :math:`v = -\gamma_0` is singular; the tracker
therefore reverses at most at ``reverse_max`` :math:`< \gamma_0` (a base ahead of its reference
mostly waits for it).

**The singular set.** :math:`\det M = 0` remains possible (reversing at speed
:math:`\gamma_0`, or :math:`|\phi_e| = \pi/2` at rest). The system is solved jointly with a
selective damped least squares: with :math:`M = \sum_i \sigma_i U_i V_i^T`,

.. math::

    u = \sum_i \frac{\sigma_i}{\sigma_i^2 + \lambda_i^2} (U_i^T A) V_i, \qquad
    \lambda_i^2 = \lambda_{max}^2 \left(1 - (\sigma_i / \sigma_{min})^2\right)_+

so only a direction whose authority falls below :math:`\sigma_{min}` is damped, smoothly, and the
command stays bounded through the singularity; elsewhere the solve is exact.

**The arm.** :math:`\ddot\theta_c = \ddot\theta_d - p_\theta s_\theta - q_\theta
\mathrm{sat}(s_\theta/\Phi_\theta) - \gamma_\theta \dot\theta_e` (the paper's law prints it
without the desired acceleration; without it the joint errors do not vanish).

The tracker integrates :math:`\dot v` and :math:`\ddot\theta_c` itself over its control period to
the speeds it sends, after the acceleration limit; (v, w) are then scaled down together if a wheel
would exceed its speed limit (eq. 15), and the joint rates are clamped to their limits and so as
not to cross a position limit within the next period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_positive, wrap_angle
from wmm_pin.reference import PostureReference, Reference, require_posture
from wmm_pin.robot import WMM
from wmm_pin.state import Command, State

HEADING_TERMS = ("consistent", "paper")


@dataclass(frozen=True)
class SlidingModeGains:
    """Gains of :class:`SlidingModeTracker` (all positive).

    Attributes:
        gamma_x: Surface s1 slope on x_e [1/s].
        gamma_y: Surface s2 slope on y_e [1/s].
        gamma_0: Surface s2 weight on phi_e [m/s].
        p_x: Proportional reaching rate of s1 [1/s].
        q_x: Constant reaching rate of s1 [m/s^2].
        p_y: Proportional reaching rate of s2 [1/s].
        q_y: Constant reaching rate of s2 [m/s^2].
        boundary: Boundary layer Phi of the base surfaces [m/s].
        gamma_theta: Joint surface slope [1/s].
        p_theta: Joint proportional reaching rate [1/s].
        q_theta: Joint constant reaching rate [rad/s^2].
        boundary_theta: Boundary layer of the joint surfaces [rad/s].
        lateral_band: Y of the lateral term gamma_y Y tanh(y_e / Y) in s2 [m]: it bounds the
            heading the surface asks for when far off the path (``inf`` for the paper's
            gamma_y y_e).
        sign_width: epsilon of sat(y_e / epsilon), the paper's sgn(y_e) [m]
            (``heading_term="paper"`` only).
        heading_term: ``"consistent"`` (sigma = 1) or ``"paper"`` (sigma = sgn(y_e)); see the
            module docstring.
        authority: Singular value of M below which its direction is damped [m/s].
        damping: Largest damping lambda_max [m/s].
        accel_max: Largest |v'| the tracker commands [m/s^2].
        reverse_max: Largest reverse speed the tracker commands [m/s]; below gamma_0 (with
            ``heading_term="consistent"``) so that det M = v + gamma_0 cos(phi_e) stays positive.
    """

    gamma_x: float = 1.5
    gamma_y: float = 6.0
    gamma_0: float = 1.2
    p_x: float = 3.0
    q_x: float = 0.05
    p_y: float = 2.0
    q_y: float = 0.05
    boundary: float = 0.05
    gamma_theta: float = 4.0
    p_theta: float = 8.0
    q_theta: float = 0.2
    boundary_theta: float = 0.05
    lateral_band: float = 1.0 / 6.0
    sign_width: float = 0.01
    heading_term: str = "consistent"
    authority: float = 0.1
    damping: float = 0.1
    accel_max: float = 2.0
    reverse_max: float = 0.1

    def __post_init__(self) -> None:
        """Validate: every number finite and positive, a known heading term."""
        for f in fields(self):
            if f.name != "heading_term":
                allow_inf = f.name == "lateral_band"
                value = require_positive(getattr(self, f.name), f.name, allow_inf=allow_inf)
                object.__setattr__(self, f.name, value)
        if not isinstance(self.heading_term, str) or self.heading_term not in HEADING_TERMS:
            raise InvalidParameter(
                "heading_term", f"{self.heading_term!r} is not one of {', '.join(HEADING_TERMS)}"
            )
        if self.heading_term == "consistent" and self.reverse_max >= self.gamma_0:
            raise InvalidParameter(
                "reverse_max",
                f"{self.reverse_max} must stay below gamma_0 = {self.gamma_0}: at v = -gamma_0 "
                "the base law is singular",
            )

    def replace(self, **changes: object) -> SlidingModeGains:
        """A copy with some gains changed."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return SlidingModeGains(**values)


def _sat(z: float) -> float:
    return 1.0 if z > 1.0 else (-1.0 if z < -1.0 else z)


class SlidingModeTracker:
    """Sliding-mode tracking of a base + joint reference (see the module docstring).

    Args:
        robot: The robot (wheel limits, joint limits).
        gains: The gains; defaults meet the paper's scenarios.
        period: Control period [s]: the tracker integrates its accelerations over it.

    Attributes:
        diagnostic_names: ("s1", "s2", "s_theta_1", ...).
        diagnostics: The sliding variables of the last command, (2 + n_arm) floats.
        v: The forward speed it commands (its integrator state) [m/s].
        qdot: The joint rates it commands, shape (n_arm,).
    """

    def __init__(self, robot: WMM, gains: SlidingModeGains | None = None, period: float = 1e-3):
        """Set up for ``robot``; call :meth:`reset` before the first command."""
        if not (isinstance(period, int | float) and math.isfinite(period) and period > 0):
            raise InvalidParameter(
                "period", f"must be a positive number of seconds, got {period!r}"
            )
        self.robot = robot
        self.gains = gains or SlidingModeGains()
        self.period = float(period)
        n = robot.n_arm
        self.diagnostic_names = ("s1", "s2", *(f"s_theta_{i + 1}" for i in range(n)))
        self.diagnostics: tuple[float, ...] = (0.0,) * (2 + n)
        self._n_arm = n
        self._no_joints = np.zeros(0)
        self._no_joints.flags.writeable = False
        self._qdot_max = [float(v) for v in robot.qdot_max]
        self._q_lower = [float(v) for v in robot.q_lower]
        self._q_upper = [float(v) for v in robot.q_upper]
        self.v = 0.0
        self._qdot = [0.0] * n  # joint rates at the start of the next period
        self._dv = 0.0
        self._dq = [0.0] * n  # integrated feedback part of the joint rates
        self.saturated = False

    def reset(self, state: State, reference: Reference, v: float = 0.0) -> None:
        """Start from ``state`` moving at forward speed ``v`` with the arm at rest.

        Raises:
            WrongReference: ``reference`` is not a :class:`~wmm_pin.reference.PostureReference`.
        """
        ref = require_posture(reference, "SlidingModeTracker")
        self.robot.check_state(state)
        self.v = float(v)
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

    def base_errors(self, state: State, ref: PostureReference) -> tuple[float, float, float]:
        """(x_e, y_e, phi_e) of ``state`` against ``ref``, phi_e wrapped to [-pi, pi)."""
        c, s = math.cos(ref.phi), math.sin(ref.phi)
        dx, dy = state.x - ref.x, state.y - ref.y
        phi_e = wrap_angle(state.phi - ref.phi)
        return c * dx + s * dy, -s * dx + c * dy, phi_e

    def command(self, t: float, state: State, reference: Reference) -> Command:
        """The (v, w, qdot) to hold over the next period.

        Raises:
            WrongReference: ``reference`` is not a :class:`~wmm_pin.reference.PostureReference`.
        """
        g = self.gains
        ref = reference
        if type(ref) is not PostureReference:
            ref = require_posture(reference, "SlidingModeTracker")
        x_e, y_e, phi_e = self.base_errors(state, ref)
        v = self.v
        v_d, w_d, vd_dot, wd_dot = ref.v, ref.w, ref.v_dot, ref.w_dot
        c, s = math.cos(phi_e), math.sin(phi_e)
        xe_dot = v * c - v_d + w_d * y_e
        ye_dot = v * s - w_d * x_e
        sigma = 1.0 if g.heading_term == "consistent" else _sat(y_e / g.sign_width)
        k0 = g.gamma_0 * sigma
        band = g.lateral_band
        if band == math.inf:
            lateral, gy_dot = y_e, g.gamma_y
        else:
            # gamma_y Y tanh(y_e / Y): gamma_y y_e near the path, bounded far from it; its time
            # derivative is gy_dot * ye_dot, continuous
            th = math.tanh(y_e / band)
            lateral, gy_dot = band * th, g.gamma_y * (1.0 - th * th)
        s1 = xe_dot + g.gamma_x * x_e
        s2 = ye_dot + g.gamma_y * lateral + k0 * phi_e
        a1 = (
            -g.p_x * s1
            - g.q_x * _sat(s1 / g.boundary)
            - g.gamma_x * xe_dot
            - wd_dot * y_e
            - w_d * ye_dot
            + vd_dot
        )
        a2 = (
            -g.p_y * s2
            - g.q_y * _sat(s2 / g.boundary)
            - gy_dot * ye_dot
            + wd_dot * x_e
            + w_d * xe_dot
        )
        v_dot, dw = self._solve(c, -v * s, s, v * c + k0, a1, a2)

        h = self.period
        v_dot = max(-g.accel_max, min(g.accel_max, v_dot))
        # The integrator keeps the speed as v_d + delta and integrates only the feedback part
        # delta' = v' - v_d', so the feed-forward is exact. Held over [t, t + h], the mean of
        # the continuous command is its value at t + h / 2 (to second order): that is what is
        # sent, for v and for w.
        feedback = v_dot - vd_dot
        v_new = max(v_d + 0.5 * h * vd_dot + self._dv + 0.5 * h * feedback, -g.reverse_max)
        w_new = w_d + 0.5 * wd_dot * h + dw
        self._dv += feedback * h
        base = self.robot.base
        ratio = base.wheel_speed_ratio(v_new, w_new)
        self.saturated = ratio > 1.0
        if self.saturated:
            v_new, w_new = v_new / ratio, w_new / ratio
        v_next = v_d + h * vd_dot + self._dv  # the speed at t + h
        if self.saturated or v_next < -g.reverse_max:
            # anti-windup: the speed reached is the one sent
            self._dv = v_new - (v_d + h * vd_dot)
            v_next = v_new
        self.v = v_next

        if self._n_arm:
            qdot, sliding = self._joint_rates(state.q, ref)
            self.diagnostics = (s1, s2, *sliding)
        else:
            qdot = self._no_joints
            self.diagnostics = (s1, s2)
        return Command.trusted(v_new, w_new, qdot)

    def _joint_rates(self, q: np.ndarray, ref: PostureReference) -> tuple[np.ndarray, list[float]]:
        # Plain floats: for a handful of joints this is several times faster than numpy.
        g = self.gains
        h = self.period
        gt, pt, qt, width = g.gamma_theta, g.p_theta, g.q_theta, g.boundary_theta
        sent, speeds, integrals, sliding = [], [], [], []
        for i, (qi, qref, qdi, qddi) in enumerate(
            zip(q.tolist(), ref.q.tolist(), ref.qdot.tolist(), ref.qddot.tolist(), strict=True)
        ):
            e = qi - qref
            e_dot = self._qdot[i] - qdi
            s = e_dot + gt * e
            sliding.append(s)
            # feedback part of the joint acceleration (the feed-forward is qdd_d)
            feedback = -pt * s - qt * _sat(s / width) - gt * e_dot
            dq = self._dq[i]
            rate = qdi + 0.5 * h * (qddi + feedback) + dq  # the midpoint, as for v
            dq += feedback * h
            # velocity limit, then do not cross a position limit within the next period
            vmax = self._qdot_max[i]
            rate = max(-vmax, min(vmax, rate))
            rate = max((self._q_lower[i] - qi) / h, min((self._q_upper[i] - qi) / h, rate))
            speed = qdi + h * qddi + dq  # the rate at t + h
            if speed > vmax or speed < -vmax:  # anti-windup
                clipped = max(-vmax, min(vmax, speed))
                dq += clipped - speed
                speed = clipped
            sent.append(rate)
            speeds.append(speed)
            integrals.append(dq)
        self._qdot, self._dq = speeds, integrals
        rates = np.array(sent)
        rates.flags.writeable = False
        return rates, sliding

    def _solve(
        self, m11: float, m12: float, m21: float, m22: float, a1: float, a2: float
    ) -> tuple[float, float]:
        """Selective damped least-squares solution of the 2 x 2 system M u = A."""
        # eigen-decomposition of M^T M (symmetric 2 x 2) gives sigma_i^2 and V_i
        p = m11 * m11 + m21 * m21
        r = m12 * m12 + m22 * m22
        off = m11 * m12 + m21 * m22
        half_tr = 0.5 * (p + r)
        disc = math.sqrt(max(0.25 * (p - r) ** 2 + off * off, 0.0))
        big, small = half_tr + disc, max(half_tr - disc, 0.0)
        threshold2 = self.gains.authority**2
        if small >= threshold2:
            det = m11 * m22 - m12 * m21
            return (m22 * a1 - m12 * a2) / det, (m11 * a2 - m21 * a1) / det
        # eigenvector of the small eigenvalue, and its orthogonal
        if abs(off) > 1e-300:
            vx, vy = off, small - p
        elif p <= r:
            vx, vy = 1.0, 0.0
        else:
            vx, vy = 0.0, 1.0
        norm = math.hypot(vx, vy)
        vx, vy = vx / norm, vy / norm
        result = [0.0, 0.0]
        lam_max2 = self.gains.damping**2
        for sigma2, (ex, ey) in ((small, (vx, vy)), (big, (-vy, vx))):
            lam2 = lam_max2 * (1.0 - sigma2 / threshold2) if sigma2 < threshold2 else 0.0
            if sigma2 + lam2 <= 0.0:
                continue
            # (M V_i) . A / (sigma_i^2 + lambda_i^2)
            coeff = ((m11 * ex + m12 * ey) * a1 + (m21 * ex + m22 * ey) * a2) / (sigma2 + lam2)
            result[0] += coeff * ex
            result[1] += coeff * ey
        return result[0], result[1]
