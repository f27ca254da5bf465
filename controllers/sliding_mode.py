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

import itertools
import math
from collections.abc import Callable, Iterator, Sequence

import numpy as np

from controllers.sliding_mode_gains import HEADING_TERMS, SOLVES, SlidingModeGains
from controllers.sliding_mode_law import advance, base_law, joint_rates
from controllers.sliding_mode_solve import damped_inverse, damped_solve, rows_solve
from wmm_pin.errors import InvalidParameter
from wmm_pin.reference import (
    POSTURE_FIELDS,
    PostureReference,
    PostureSamples,
    Reference,
    require_posture,
)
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


#: ``(law, rows)``, ``law(x, y, phi, q, row) -> (v, w, qdot, diagnostics)``: see
#: :meth:`SlidingModeTracker.float_law`.
FloatLaw = tuple[
    Callable[
        [float, float, float, Sequence[float], tuple],
        tuple[float, float, tuple[float, ...], tuple[float, ...]],
    ],
    Iterator[tuple],
]


def _row_tuples(rows: np.ndarray) -> Iterator[tuple[float, ...]]:
    """The rows of an (N, n) array as tuples of floats, one at a time (n = 0: empty ones)."""
    if rows.shape[1] == 0:
        return itertools.repeat((), rows.shape[0])
    return zip(*rows.T.tolist(), strict=True)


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
            InvalidParameter: The state's or the reference's arm rows are not of the arm's size.
        """
        ref = reference
        if type(ref) is not PostureReference:
            ref = require_posture(reference, "SlidingModeTracker")
        _, x_d, y_d, phi_d, v_d, vd_dot, w_d, wd_dot, q_d, qdot_d, qddot_d = ref
        q = state.q
        if self._n_arm:
            shape = self._arm_shape
            if not (q_d.shape == shape and qdot_d.shape == shape and qddot_d.shape == shape):
                raise InvalidParameter(
                    "reference.q", f"the reference's arm rows must have {shape[0]} entries each"
                )
            if q.shape != shape:
                raise InvalidParameter("state.q", f"has {q.shape[0]} entries, the arm {shape[0]}")
        row = (x_d, y_d, phi_d, v_d, vd_dot, w_d, wd_dot,
               q_d.tolist(), qdot_d.tolist(), qddot_d.tolist())  # fmt: skip
        v, w, sent, _ = self._step(state.x, state.y, state.phi, q.tolist(), row)
        return Command.trusted(v, w, self._frozen(*sent))

    def float_law(self, reference: object, samples: int) -> FloatLaw | None:
        """The law over floats, for the fused loop of :func:`wmm_pin.sim.simulate`.

        Returns ``(law, rows)``: ``rows`` yields the first ``samples`` samples of ``reference``
        as rows of floats, one at a time, and ``law(x, y, phi, q, row)`` is :meth:`command` at
        a row from the pose and the arm's joints as floats: the same arithmetic and the same
        state afterwards; it returns (v, w, joint rates as a tuple, diagnostics).

        Args:
            reference: What the run tracks; a law is offered for
                :class:`~wmm_pin.reference.PostureSamples` only.
            samples: How many of its samples the run reads.

        Returns:
            The law and its rows, or ``None`` when ``reference`` is not PostureSamples with
            ``samples`` rows of the arm's size, or a subclass has its own :meth:`command` (the
            law would skip it).
        """
        if type(self).command is not SlidingModeTracker.command:
            return None
        if not isinstance(reference, PostureSamples) or len(reference) < samples:
            return None
        arrays = reference.arrays
        arm = [arrays[name][:samples] for name in ("q", "qdot", "qddot")]
        if any(rows.shape != (samples, self._n_arm) for rows in arm):
            return None
        columns = [arrays[name][:samples].tolist() for name in POSTURE_FIELDS[1:8]]
        # a row at a time, made in C by zipping the columns: each lives for its step only (the
        # arm's rows are tuples, which the collector stops tracking, never lists)
        rows = zip(*columns, *(_row_tuples(a) for a in arm), strict=True)
        return self._step, rows

    def _step(
        self,
        x: float,
        y: float,
        phi: float,
        q: Sequence[float],
        row: tuple,
    ) -> tuple[float, float, tuple[float, ...], tuple[float, ...]]:
        """One period of the law from floats (sizes checked): (v, w, joint rates, diagnostics).

        ``row`` is the reference's fields after t (x_d ... w_d' floats, then the arm's q_d,
        qdot_d, qddot_d as sequences of floats).
        """
        x_d, y_d, phi_d, v_d, vd_dot, w_d, wd_dot, q_d, qdot_d, qddot_d = row
        h = self.period
        v, v_dot, dw, s1, s2 = base_law(
            self._law, h, x, y, phi, x_d, y_d, phi_d, v_d, vd_dot, w_d, wd_dot, self._dv, self.w
        )
        v_new, w_new, self._dv, self.w, self.saturated, self.v = advance(
            self._limits, self._wheel_speed_ratio, h, v_d, vd_dot, w_d, wd_dot, v, v_dot, dw,
            self._dv, self.w,
        )  # fmt: skip
        sliding = [s1, s2]
        sent, self._qdot, self._dq = joint_rates(
            self._joint_gains, self._joint_limits, h, (q, q_d, qdot_d, qddot_d), self._qdot,
            self._dq, sliding,
        )  # fmt: skip
        self.diagnostics = diagnostics = tuple(sliding)
        return v_new, w_new, sent, diagnostics
