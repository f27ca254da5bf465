r"""Task-space sliding-mode tracking of the end effector, resolved by one osqp QP per step.

**Sliding surface and reaching law.** :class:`~controllers.task_surface.TaskSurface`: with the
end-effector error e, s = e' + G e and s' = -P s - Q sat(s / Phi), integrated into the commanded
task velocity x_c (sent at the middle of the step, kept near J u by an anti-windup).

**The QP.** Over u = (v, w, qdot_arm), shape (n,) with n = 2 + n_arm, with the nonholonomic
Jacobian J (6, n) of :func:`wmm_pin.kinematics.ee_frame_state`:

.. math::

    \min_u \; \| W^{1/2} (J u - x_c) \|^2
        + w_p \| \dot q - k_p (q_{nom} - q) \|^2
        + w_c \| \dot q - k_p (q_{mid} - q) \|^2_{limited}
        + w_d \| u \|^2

subject to

.. math::

    \max(-\dot q_{max}, k_l (q_{lo} + m - q)) \le \dot q
        \le \min(\dot q_{max}, k_l (q_{hi} - m - q))

    |v \pm b w| / r \le \omega_{max}, \qquad |u - u_{k-1}| \le a_{max} dt \; (optional)

and, with an ``avoidance``, the distance dampers of :mod:`controllers.distance_limit` (a fixed
block of rows after the wheel rows).

The posture term (towards the posture the robot had at :meth:`TaskSpaceTracker.reset`, or one
given) keeps the arm away from its reach boundary: as the end effector moves away, holding the
arm's posture is only possible by moving the base, so the base carries the arm along. The
joint-limit bounds are a velocity damper: a joint may approach its limit (less a margin m) at
most at k_l times its distance to it, so with k_l dt <= 1 it never crosses it.

The matrices keep one dense sparsity pattern (A is constant; P is stored as its full upper
triangle), so one ``osqp.OSQP`` solver is set up when the tracker is made and only updated each
step.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from controllers.distance_limit import CollisionAvoidance
from controllers.qp import OSQP_INFINITY, FixedPatternQP, dense_csc, exact_solution
from controllers.task_space_gains import TaskSpaceGains
from controllers.task_space_qp import OSQP_SETTINGS, JointBounds, TaskSpaceCost, TaskSpaceQP
from controllers.task_surface import TaskSurface
from wmm_pin.errors import InvalidParameter, UnreachableTarget
from wmm_pin.kinematics import arm_reach, ee_frame_state, mount_position
from wmm_pin.reference import EEReference, Reference, require_ee
from wmm_pin.robot import WMM
from wmm_pin.state import Command, State

logger = logging.getLogger(__name__)


class TaskSpaceTracker:
    """Track an end-effector trajectory with every input: base (v, w) and arm joint rates.

    Implements the :class:`~wmm_pin.reference.Controller` protocol for an
    :class:`~wmm_pin.reference.EEReference` (its ``rotation`` is tracked when the rotation is
    weighted), as :class:`wmm_pin.ee_paths.EETrajectory` gives.

    Attributes:
        robot: The robot.
        gains: Gains and weights.
        problem: The last QP built (see :meth:`build_qp`).
        diagnostic_names: Names of :attr:`diagnostics`.
        diagnostics: Sliding variable (s_x, s_y, s_z) [m/s] and position error norm [m] of the
            last command, a new tuple each step.
    """

    diagnostic_names: tuple[str, ...] = ("s_x", "s_y", "s_z", "ee_error")

    def __init__(
        self,
        robot: WMM,
        gains: TaskSpaceGains | None = None,
        *,
        posture: npt.ArrayLike | None = None,
        accel_max: npt.ArrayLike | None = None,
        period: float = 0.01,
        osqp_settings: dict | None = None,
        avoidance: CollisionAvoidance | None = None,
    ) -> None:
        """Set up the tracker.

        Args:
            robot: The robot.
            gains: Gains and weights (defaults when ``None``).
            posture: q_nom of the posture term, shape (n_arm,); the posture at :meth:`reset`
                when ``None``.
            accel_max: Optional acceleration limits of (v, w, qdot_arm), shape (n,) or a scalar
                [m/s^2, rad/s^2]; ``None`` for none.
            period: The control period used for the first step and the acceleration limits
                when the time between calls is not known yet [s].
            osqp_settings: Extra osqp settings (they override the defaults).
            avoidance: Distance dampers against a scene and other robots (``None``: none).
        """
        self.robot = robot
        self.gains = gains or TaskSpaceGains()
        n = robot.n_inputs
        self._n = n
        self._posture_given = None
        if posture is not None:
            values = np.array(posture, dtype=float).reshape(-1)
            if values.shape != (robot.n_arm,) or not np.all(np.isfinite(values)):
                raise InvalidParameter("posture", f"expected {robot.n_arm} finite numbers")
            self._posture_given = values
        if accel_max is None:
            self._accel_max = None
        else:
            acc = np.broadcast_to(np.array(accel_max, dtype=float), (n,)).copy()
            if not np.all(acc > 0):
                raise InvalidParameter("accel_max", f"must be positive, got {acc}")
            self._accel_max = acc
        if not (math.isfinite(period) and period > 0):
            raise InvalidParameter("period", f"must be positive, got {period}")
        self.period = float(period)
        self._dt_max = 10.0 * self.period  # longest time step a command is integrated over
        if self.gains.limit_gain * self.period > 1.0:
            raise InvalidParameter(
                "limit_gain",
                f"{self.gains.limit_gain} 1/s times the period {self.period} s exceeds 1: the "
                "joint-limit damper would overshoot; lower it or the period",
            )
        #: The sliding surface and reaching law, integrated into the task velocity x_c.
        self.surface = TaskSurface(self.gains)
        self._settings = {**OSQP_SETTINGS, **(osqp_settings or {})}
        #: The distance dampers (``None``: no collision avoidance).
        self.avoidance = avoidance
        self._layout(robot)
        self._ready = False

    def _layout(self, robot: WMM) -> None:
        """The constant parts of the QP, its buffers, and the one osqp solver of this tracker."""
        n = self._n
        base = robot.base
        g = self.gains
        self._wheel_max = base.max_wheel_speed if math.isfinite(base.max_wheel_speed) else None

        # identity rows, the two wheel rows (eq. 15), then the distance rows (column-major, so
        # that osqp's values of A are a view of it)
        pairs = self.avoidance.rows if self.avoidance is not None else 0
        a_dense = np.zeros((n + 2 + pairs, n), order="F")
        a_dense[:n, :n] = np.eye(n)
        r, b = base.wheel_radius, base.half_track
        a_dense[n, :2] = (1.0 / r, -b / r)  # left wheel, then right (eq. 15)
        a_dense[n + 1, :2] = (1.0 / r, b / r)
        self._A = a_dense
        self._A_csc = dense_csc(a_dense)
        self._A_x = a_dense.reshape(-1, order="F") if pairs else None
        self._A_stale = False
        rows, cols = np.triu_indices(n)
        order = np.lexsort((rows, cols))  # CSC: column by column, rows ascending
        #: Where osqp's stored entries of P (its upper triangle, column by column) sit in P.
        self._triu_flat = rows[order] * n + cols[order]

        # buffers updated in place every step; the views below are fixed once
        #: P and q, written in place each step.
        self._cost = TaskSpaceCost(robot, g, self.surface.task_velocity)
        self._P, self._q = self._cost.P, self._cost.q
        self._P_x = np.zeros(self._triu_flat.shape[0])
        self._lower = np.full(n + 2 + pairs, -OSQP_INFINITY)
        self._upper = np.full(n + 2 + pairs, OSQP_INFINITY)
        self._pair_rows = (a_dense[n + 2 :], self._lower[n + 2 :], self._upper[n + 2 :])
        #: The arm's rows of l and u (the acceleration limits write them too).
        self._joint_bounds = JointBounds(
            robot, g, self._lower[2:n], self._upper[2:n], skip=self._accel_max is None
        )
        if self._wheel_max is not None:
            self._lower[n : n + 2] = -self._wheel_max
            self._upper[n : n + 2] = self._wheel_max
        #: The wheel rows' coefficients of (v, w) and the distance rows, for the exact solve.
        self._wheel_rows = tuple(map(tuple, a_dense[n : n + 2, :2].tolist()))
        self._active_rows: np.ndarray | None = None  # the distance rows of pairs found
        self._u = np.zeros(n)
        #: Whether the last solve was the exact one (no bound binding), not osqp's.
        self.solved_exactly = False
        self._last_exact = False
        self._t_prev: float | None = None
        self.problem: TaskSpaceQP | None = None
        xc, sliding, err = self.surface.task_velocity, self.surface.sliding, self.surface.error
        self._problem = TaskSpaceQP(
            self._P, self._q, self._A, self._lower, self._upper, xc, sliding, err
        )
        self.diagnostics: tuple[float, ...] = (0.0,) * len(self.diagnostic_names)

        # the one osqp solver of this tracker: set up now with the fixed sparsity pattern
        # (dense upper triangle of P, constant A); every step only updates its data
        self._solver = FixedPatternQP(
            dense_csc(np.eye(n), upper=True),
            np.zeros(n),
            self._A_csc,
            self._lower,
            self._upper,
            self._settings,
        )

    # ------------------------------------------------------------------ protocol
    def reset(self, state: State, reference: Reference) -> None:
        """Start from ``state`` at rest (the osqp solver set up in ``__init__`` is kept).

        Raises:
            WrongReference: The reference is not an :class:`~wmm_pin.reference.EEReference`.
            UnreachableTarget: The reference starts at a height the arm cannot reach from the
                base (the base does not change the end effector's height).
        """
        self.robot.check_state(state)
        self.check_reachable([require_ee(reference, "TaskSpaceTracker")], state)
        self._cost.set_posture(self._posture_given if self._posture_given is not None else state.q)
        self._u = np.zeros(self._n)
        self.surface.reset()
        self._t_prev = None
        self._solver.warm_start(x=np.zeros(self._n), y=np.zeros(self._lower.shape[0]))
        self._ready = True

    def command(self, t: float, state: State, reference: Reference) -> Command:
        """Build the step's QP, solve it, return (v, w, qdot_arm).

        Raises:
            WrongReference: The reference is not an :class:`~wmm_pin.reference.EEReference`.
            NoSolutionFound: osqp did not solve the QP.
        """
        if not self._ready:
            self.reset(state, reference)
        if type(reference) is not EEReference:
            reference = require_ee(reference, "TaskSpaceTracker")
        u = self.solve(self.build_qp(t, state, reference))
        u.setflags(write=False)  # a new array each step: nobody mutates it later
        self._u = u
        surface = self.surface
        surface.commit()
        self._t_prev = float(t)
        s_x, s_y, s_z = surface.sliding_position
        self.diagnostics = (s_x, s_y, s_z, surface.error_norm)  # a new tuple for the log
        return Command.trusted(u.item(0), u.item(1), u[2:])

    # ------------------------------------------------------------------ build, then solve
    def build_qp(self, t: float, state: State, reference: EEReference) -> TaskSpaceQP:
        """The QP of one step (see the module docstring), in the tracker's buffers.

        Computes the end-effector placement and Jacobian (one Pinocchio call), the sliding
        variable and the commanded task velocity; does not change the tracker's state.

        Args:
            t: Time [s].
            state: Current state.
            reference: Desired end-effector motion at ``t``.

        Returns:
            The problem, also kept as :attr:`problem`.
        """
        avoidance = self.avoidance
        placed = None
        if avoidance is not None and avoidance.enabled:
            placed = avoidance.place(state)  # its pass gives the kinematics below (if placed)
        position, rotation, jac = ee_frame_state(self.robot, state)
        t_prev = self._t_prev
        dt = self.period if t_prev is None else t - t_prev
        dt = 0.0 if dt < 0.0 else (self._dt_max if dt > self._dt_max else dt)
        rotate = self._cost.rotation_weighted and reference.rotation is not None
        self.surface.update(position, rotation, jac, self._u, reference, dt, rotate, t_prev is None)
        self._cost.update(jac, state.q, rotate)
        self._joint_bounds.update(state.q)
        if self._accel_max is not None:
            self._accel_bounds(self._accel_max, dt)
        if avoidance is not None and avoidance.enabled:
            avoidance.fill(t, state, *self._pair_rows, self._q, placed)
            # the rows after the pairs found are zero and unbounded: the exact solve skips
            # them (and reads the pairs' rows from the limit's C-ordered copy)
            self._active_rows = avoidance.written_rows
        self.problem = self._problem  # the same buffers every step
        return self._problem

    def _accel_bounds(self, accel_max: np.ndarray, dt: float) -> None:
        """The acceleration limits on l and u, after the joints' bounds (wheels constant)."""
        n, lower, upper = self._n, self._lower, self._upper
        lower[:2], upper[:2] = -OSQP_INFINITY, OSQP_INFINITY
        step = accel_max * max(dt, self.period)
        lower[:n] = np.minimum(np.maximum(lower[:n], self._u - step), upper[:n])
        upper[:n] = np.maximum(np.minimum(upper[:n], self._u + step), lower[:n])

    def solve(self, problem: TaskSpaceQP) -> np.ndarray:
        """Solve ``problem``: exactly when no bound binds, else with the tracker's osqp solver.

        P is positive definite (the damping term), so the minimiser without bounds is the
        solution of P u = -q (a Cholesky solve); when it meets every bound it is the QP's
        solution, and osqp (updated, never set up again; warm-started from the last command
        when the step before took this path) is only called when a bound binds. The solution
        is clipped to the bounds (osqp meets them to its tolerance only) and the wheel speeds
        scaled into their limit, so the limits hold exactly.

        Returns:
            u = (v, w, qdot_arm), shape (n,).

        Raises:
            NoSolutionFound: osqp's status is not solved (or solved inaccurately).
        """
        x = exact_solution(
            problem.P,
            problem.q,
            problem.lower,
            problem.upper,
            self._wheel_rows,
            self._active_rows,
        )
        self.solved_exactly = x is not None
        if self.avoidance is not None and self.avoidance.changed:
            self._A_stale = True  # osqp's A is behind the distance rows until it is updated
        if x is None:
            if self._last_exact:
                self._solver.warm_start(x=self._u)
            np.take(problem.P.reshape(-1), self._triu_flat, out=self._P_x)
            x = self._solver.solve(
                problem,
                P_x=self._P_x,
                A_x=self._A_x if self._A_stale else None,
                q=problem.q,
                lower=problem.lower,
                upper=problem.upper,
            )
            self._A_stale = False
        self._last_exact = self.solved_exactly
        if self.solved_exactly:
            return x  # within every bound already
        n = self._n
        u = np.clip(x, problem.lower[:n], problem.upper[:n])
        if self._wheel_max is not None:
            u[0], u[1] = self.robot.base.saturate(float(u[0]), float(u[1]))
        return u

    # ------------------------------------------------------------------ checks
    def check_reachable(self, references: Sequence[EEReference], state: State) -> None:
        """Raise :class:`UnreachableTarget` if a reference point is out of the arm's height range.

        The base moves in the plane, so the end effector's height is bounded by the arm's
        outer reach about its first joint (see :func:`wmm_pin.kinematics.arm_reach`).
        """
        mount_z = float(mount_position(self.robot, state)[2])
        _, outer = arm_reach(self.robot)
        for ref in references:
            height = float(require_ee(ref, "TaskSpaceTracker").position[2])
            if abs(height - mount_z) > outer + 1e-9:
                raise UnreachableTarget(
                    f"reference at t = {ref.t:.3f} s: end-effector height {height:.3f} m is "
                    f"more than the arm's reach {outer:.3f} m from its mount height "
                    f"{mount_z:.3f} m"
                )
