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

    The arrays are the tracker's buffers: copy them to keep them past the next step.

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
