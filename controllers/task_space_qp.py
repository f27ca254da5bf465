"""The task-space tracker's QP of one step, its settings, and the arm's bound rows."""

from __future__ import annotations

import math
import operator
from typing import NamedTuple

import numpy as np

from controllers.qp import OSQP_INFINITY
from controllers.task_space_gains import TaskSpaceGains
from wmm_pin.robot import WMM

#: osqp settings of the tracker (``osqp_settings=`` overrides them).
OSQP_SETTINGS = {
    "verbose": False,
    "polishing": False,
    "warm_starting": True,
    "eps_abs": 1e-5,
    "eps_rel": 1e-5,
    "max_iter": 4000,
    "adaptive_rho": True,
    # small and well scaled already: equilibration costs more than it saves here
    "scaling": 0,
    "check_termination": 5,
}


class TaskSpaceQP(NamedTuple):
    """One step's QP: minimise 1/2 u^T P u + q^T u subject to l <= A u <= u_bounds.

    The arrays are the tracker's buffers: copy them to keep them past the next step, and do not
    write them (rows that do not change, such as the bounds of joints away from their limits,
    are not written again).

    Attributes:
        P: Cost Hessian, shape (n, n), symmetric.
        q: Cost gradient, shape (n,).
        A: Constraint matrix, shape (n + 2 + m, n): identity rows (input bounds), the two wheel
            rows (v +- b w) / r, then m distance-damper rows (none without avoidance).
        lower: Constraint lower bounds, shape (n + 2 + m,).
        upper: Constraint upper bounds, shape (n + 2 + m,).
        task_velocity: The commanded task velocity x_c, shape (6,) [m/s, rad/s].
        sliding: The sliding variable s, shape (6,) (rotation part 0 when unused).
        error: The task error e, shape (6,) [m, rad].
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    task_velocity: np.ndarray
    sliding: np.ndarray
    error: np.ndarray

    @property
    def variables(self) -> int:
        """n, the number of inputs."""
        return self.P.shape[0]


class JointBounds:
    r"""The arm's rows of the QP's bounds: the joint-limit velocity damper and velocity limits.

    .. math::

        \max(-\dot q_{max}, k_l (q_{lo} + m - q)) \le \dot q
            \le \min(\dot q_{max}, k_l (q_{hi} - m - q))

    A joint inside its margin is pushed out, never faster than its velocity limit. The damper
    only moves a bound while the joint is within :math:`\dot q_{max} / k_l` of its margin;
    elsewhere the bounds are the velocity limits, so a step with every joint away from its
    limits does not write them again (with ``skip``).

    Args:
        robot: The robot (its arm's limits).
        gains: ``limit_gain`` (k_l) and ``limit_margin`` (m).
        lower: The arm's rows of l, shape (n_arm,), written in place.
        upper: The arm's rows of u, written in place.
        skip: Whether the rows keep their values between updates (nobody else writes them).
    """

    def __init__(
        self,
        robot: WMM,
        gains: TaskSpaceGains,
        lower: np.ndarray,
        upper: np.ndarray,
        skip: bool = True,
    ) -> None:
        """Precompute the limits' terms and the bands where the damper acts."""
        self.lower, self.upper = lower, upper
        k, limited = gains.limit_gain, np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
        lo_q, hi_q = robot.q_lower + gains.limit_margin, robot.q_upper - gains.limit_margin
        self._vmax = np.where(np.isfinite(robot.qdot_max), robot.qdot_max, OSQP_INFINITY)
        self._neg_vmax = -self._vmax
        self._gains = np.full(robot.n_arm, k)
        self._k_lo = np.where(limited, k * lo_q, -OSQP_INFINITY)
        self._k_hi = np.where(limited, k * hi_q, OSQP_INFINITY)
        self._scratch = np.zeros(robot.n_arm)
        # the two bounds of a joint cross only if its range is narrower than two margins
        self._may_cross = bool(np.any(hi_q < lo_q))
        # between these (1e-9 inside them, against round-off) the damper leaves -+qdot_max
        reach = self._vmax / k + 1e-9
        self._free_lo = np.where(limited, lo_q + reach, -math.inf).tolist()
        self._free_hi = np.where(limited, hi_q - reach, math.inf).tolist()
        self._skip = skip
        self._free = False  # whether the rows hold -+qdot_max

    def update(self, q_arm: np.ndarray) -> None:
        """Write the bounds for the arm's joint positions ``q_arm``, shape (n_arm,)."""
        lo, hi, vmax, neg_vmax = self.lower, self.upper, self._vmax, self._neg_vmax
        if self._skip:
            values = q_arm.tolist()
            lt = operator.lt
            if all(map(lt, self._free_lo, values)) and all(map(lt, values, self._free_hi)):
                if not self._free:
                    np.copyto(lo, neg_vmax)
                    np.copyto(hi, vmax)
                    self._free = True
                return
            self._free = False
        k_q = self._scratch
        np.multiply(q_arm, self._gains, out=k_q)
        np.subtract(self._k_lo, k_q, out=lo)
        np.maximum(lo, neg_vmax, out=lo)
        np.minimum(lo, vmax, out=lo)
        np.subtract(self._k_hi, k_q, out=hi)
        np.minimum(hi, vmax, out=hi)
        np.maximum(hi, neg_vmax, out=hi)
        if self._may_cross:
            np.maximum(hi, lo, out=hi)


class TaskSpaceCost:
    r"""The cost of the tracker's QP, P and q (1/2 u^T P u + q^T u), written in place each step.

    .. math::

        \frac{1}{2} \| W^{1/2} (J u - x_c) \|^2
            + \frac{w_p}{2} \| \dot q - k_p (q_{nom} - q) \|^2
            + \frac{w_c}{2} \| \dot q - k_p (q_{mid} - q) \|^2_{limited}
            + \frac{w_d}{2} \| u \|^2

    up to a constant, so P = J^T W J + D and q = -J^T W x_c + w_p k_p (q - q_nom) +
    w_c k_p (q - q_mid) on the arm's entries (posture differences of continuous joints taken
    the short way round). Without orientation rows or continuous joints (the usual case) both
    come from one stack of rows, so that -J is written once: P = B^T B with B = (D^{1/2}, -J)
    and q = C^T z with C = (-J, the pulls' gains, minus their offset), z = (x_c, q_arm, 1).

    Args:
        robot: The robot.
        gains: The weights and gains.
        task_velocity: x_c, shape (6,): the surface's array, read at each update.

    Attributes:
        P: Cost Hessian, shape (n, n).
        q: Cost gradient, shape (n,).
        rotation_weighted: Whether the orientation rows have a weight.
    """

    def __init__(self, robot: WMM, gains: TaskSpaceGains, task_velocity: np.ndarray) -> None:
        """The constant terms and the buffers (posture: zeros until :meth:`set_posture`)."""
        n, na = robot.n_inputs, robot.n_arm
        limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
        self.P, self.q = np.zeros((n, n)), np.zeros(n)
        self._diagonal = self.P.reshape(-1)[:: n + 1]
        self._xc = task_velocity
        self._weights = np.ones(6)
        self._weights[3:] = gains.rotation_weight
        self.rotation_weighted = gains.rotation_weight > 0.0
        self._reg = np.full(n, gains.damping)
        self._reg[2:] += gains.posture_weight + gains.centring_weight * limited
        self._posture_pull = gains.posture_weight * gains.posture_gain
        self._centring_pull = gains.centring_weight * gains.posture_gain * limited
        self._centring = gains.centring_weight > 0.0
        self._mid = robot.q_mid
        self._posture = np.zeros(na)
        self._pulls = np.zeros(n)  # (0, 0, the pulls' arm gradient)
        # continuous joints: posture differences are angles, taken the short way round
        kinds = [robot.info.joints[name].type for name in robot.arm_joints]
        self._continuous = np.array([kind == "continuous" for kind in kinds], bool)
        self._any_continuous = bool(self._continuous.any())
        # the stack of rows B and C share: D^{1/2}, -J (written each step), the pulls' gains,
        # minus their offset (written by set_posture)
        stack = np.zeros((n + 3 + na + 1, n))
        stack[:n] = np.diag(np.sqrt(self._reg))
        stack[n + 3 + np.arange(na), 2 + np.arange(na)] = self._posture_pull + self._centring_pull
        self._stack_jac, self._stack_offset = stack[n : n + 3], stack[-1, 2:]
        self._gram, self._gradient_rows = stack[: n + 3], stack[n:]
        self._z = np.zeros(3 + na + 1)
        self._z[-1] = 1.0
        self._z_xc, self._z_arm = self._z[:3], self._z[3 : 3 + na]
        self.set_posture(self._posture)

    def set_posture(self, posture: np.ndarray) -> None:
        """q_nom of the posture term, shape (n_arm,) (copied)."""
        self._posture = np.array(posture, dtype=float)
        offset = self._posture_pull * self._posture + self._centring_pull * self._mid
        np.negative(offset, out=self._stack_offset)

    def update(self, jac: np.ndarray, q_arm: np.ndarray, rotate: bool) -> None:
        """P and q for the Jacobian ``jac`` (6, n), the arm's positions and x_c.

        Args:
            jac: The nonholonomic Jacobian, shape (6, n).
            q_arm: The arm's joint positions, shape (n_arm,).
            rotate: Whether the orientation rows are tracked.
        """
        hessian, gradient, xc = self.P, self.q, self._xc
        if not (rotate or self._any_continuous):
            np.negative(jac[:3], out=self._stack_jac)
            np.dot(self._gram.T, self._gram, hessian)
            self._z_xc[...] = xc[:3]  # (cheaper than np.copyto)
            self._z_arm[...] = q_arm
            np.dot(self._z, self._gradient_rows, gradient)
            return
        rows = 6 if rotate else 3
        weighted = jac[:rows] * self._weights[:rows, None]
        np.dot(jac[:rows].T, weighted, hessian)
        np.dot(xc[:rows], weighted, gradient)
        np.add(self._diagonal, self._reg, out=self._diagonal)
        pulls = self._pulls
        arm = pulls[2:]
        np.subtract(q_arm, self._posture, out=arm)
        if self._any_continuous:
            wrapped = (arm + math.pi) % (2.0 * math.pi) - math.pi
            np.copyto(arm, wrapped, where=self._continuous)
        arm *= self._posture_pull
        if self._centring:
            arm -= self._centring_pull * (self._mid - q_arm)
        np.subtract(pulls, gradient, out=gradient)  # q = pulls - J^T W x_c
