r"""The centralised coordinator: one osqp QP per step over every robot and the object's twist.

Over every robot's inputs u_i, the object twist xi = (v_x, v_y, v_z, r) and slacks sigma_i:

.. math::

    \min \sum_i \big(w_d \|u_i\|^2 + w_p \|\dot q_i - k_p (q_{nom,i} - q_i)\|^2\big)
        + w_o \|\xi - \xi_c\|^2 + w_\sigma \sum_i \|\sigma_i\|^2

    \text{s.t.} \quad J_i u_i - G_i \xi - \sigma_i = -k_f (p_i - \hat g_i), \quad
        G_i = [\, I_3 \;|\; \hat z \times \hat a_i \,],

with the joint-limit dampers and wheel-speed rows of each robot, where
xi_c = xi_d + k_o (pose_d - pose_hat) is the object's commanded twist and the right-hand side
pulls every end effector back onto the fitted rigid body (see :mod:`multi.coordination` for the
estimate, the grasp references and the slowing). The rigid-grasp equalities are softened by the
slacks only: with w_sigma >> w_o the QP slows the object rather than stretch the grasps.
With collision avoidance the distance dampers of :mod:`multi.pair_rows` follow the wheel rows
(pairs between robots as rows over both robots' inputs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
import scipy.sparse as sparse

from controllers.distance_limit import CollisionAvoidance
from controllers.qp import OSQP_INFINITY, FixedPatternQP
from multi.coordination import ObjectLoop, SlowingLaw, team_avoidance
from multi.pair_rows import fill_pair_rows, pair_row_count
from multi.team import Team
from wmm_pin.errors import InvalidTeam
from wmm_pin.geometry import require_non_negative, require_positive
from wmm_pin.state import Command, State


class CentralQP(NamedTuple):
    """The centralised QP of one step: minimise 1/2 z^T P z + q^T z, l <= A z <= u.

    z = (u_1, ..., u_N, xi, sigma_1, ..., sigma_N); the arrays are the coordinator's buffers.

    Attributes:
        P: Cost Hessian, shape (n_z, n_z) (constant).
        q: Cost gradient, shape (n_z,).
        A: Constraints, shape (3N + n_z + 2N, n_z): the rigid-grasp equalities, identity rows
            (bounds), two wheel rows per robot.
        lower, upper: Their bounds.
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


@dataclass(frozen=True)
class CentralGains:
    """Weights and gains of :class:`CentralisedCoordinator`.

    Attributes:
        object_gain: k_o, pull of the object twist towards the desired pose [1/s].
        formation_gain: k_f, pull of each end effector onto the fitted rigid body [1/s].
        object_weight: w_o.
        slack_weight: w_sigma.
        posture_weight: w_p.
        posture_gain: k_p [1/s].
        damping: w_d.
        limit_gain: k_l of the joint-limit damper [1/s].
        limit_margin: Distance kept from joint limits [rad or m].
    """

    object_gain: float = 4.0
    formation_gain: float = 4.0
    object_weight: float = 1.0
    slack_weight: float = 1e3
    posture_weight: float = 0.02
    posture_gain: float = 1.0
    damping: float = 1e-4
    limit_gain: float = 5.0
    limit_margin: float = 0.02

    def __post_init__(self) -> None:
        """Validate: finite, positive (margin and posture terms non-negative)."""
        for f in fields(self):
            check = (
                require_non_negative
                if f.name in ("limit_margin", "posture_weight", "posture_gain")
                else require_positive
            )
            value = check(getattr(self, f.name), f"gains.{f.name}", error=InvalidTeam)
            object.__setattr__(self, f.name, value)


class CentralisedCoordinator(ObjectLoop):
    """One osqp QP per step over all robots' inputs and the object twist (module docstring).

    A :class:`~multi.coordination.Coordinator`.

    Attributes:
        team: The team.
        gains: Weights and gains.
        problem: The last QP built.
    """

    diagnostic_names: tuple[str, ...] = ("slack_x", "slack_y", "slack_z", "ee_error")

    def __init__(
        self,
        team: Team,
        gains: CentralGains | None = None,
        *,
        slowing: SlowingLaw | None = None,
        period: float = 0.01,
        osqp_settings: dict | None = None,
        avoidance: Sequence[CollisionAvoidance] | None = None,
    ) -> None:
        """Lay out the QP (its sparsity pattern is fixed; the solver is set up at reset).

        ``avoidance``: one per robot, or ``None`` (see :mod:`multi.pair_rows`).
        """
        super().__init__(team, slowing, period)
        self.avoidance = team_avoidance(team, avoidance, every=True)
        self.gains = g = gains or CentralGains()
        robots = team.robots
        n = team.size
        self._layout_constraints()
        starts, nu, nz, rows = self._starts, self._xi, self._nz, self._A.shape[0]
        diag = np.full(nz, 2.0 * g.damping)
        for i in range(n):
            diag[starts[i] + 2 : starts[i + 1]] += 2.0 * g.posture_weight
        diag[nu : nu + 4] = 2.0 * g.object_weight
        diag[self._sigma :] = 2.0 * g.slack_weight
        self._P = np.diag(diag)
        self._q = np.zeros(nz)
        self._lower = np.full(rows, -OSQP_INFINITY)
        self._upper = np.full(rows, OSQP_INFINITY)
        for i, robot in enumerate(robots):
            w_row = 3 * n + nz + 2 * i
            limit = robot.base.max_wheel_speed
            if math.isfinite(limit):
                self._lower[w_row : w_row + 2] = -limit
                self._upper[w_row : w_row + 2] = limit
        self._arm = []
        for robot in robots:
            limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
            vmax = np.where(np.isfinite(robot.qdot_max), robot.qdot_max, OSQP_INFINITY)
            k_lo = np.where(
                limited, g.limit_gain * (robot.q_lower + g.limit_margin), -OSQP_INFINITY
            )
            k_hi = np.where(limited, g.limit_gain * (robot.q_upper - g.limit_margin), OSQP_INFINITY)
            self._arm.append((vmax, k_lo, k_hi))
        self._settings = {
            "verbose": False,
            "polishing": False,
            "warm_starting": True,
            "eps_abs": 1e-6,
            "eps_rel": 1e-6,
            "max_iter": 8000,
            "adaptive_rho": True,
        }
        self._settings.update(osqp_settings or {})
        self._solver: FixedPatternQP | None = None
        self._postures: list[np.ndarray] = []
        self.problem: CentralQP | None = None

    def _layout_constraints(self) -> None:
        """A's fixed pattern: grasp equalities over (u_i, xi, sigma_i), bounds, wheel rows."""
        robots = self.team.robots
        n = self.team.size
        sizes = [r.n_inputs for r in robots]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        nu = int(starts[-1])
        self._starts = starts.tolist()
        self._xi = nu
        self._sigma = nu + 4
        nz = nu + 4 + 3 * n
        self._nz = nz
        pair_rows = pair_row_count(self.avoidance)
        rows = 3 * n + nz + 2 * n + pair_rows
        mask = np.zeros((rows, nz), dtype=bool)
        mask[rows - pair_rows :, :nu] = True  # the pair rows, dense over every robot's inputs
        a = np.zeros((rows, nz))
        for i, robot in enumerate(robots):
            c0, c1 = starts[i], starts[i + 1]
            mask[3 * i : 3 * i + 3, c0:c1] = True
            mask[3 * i : 3 * i + 3, nu : nu + 4] = True
            for k in range(3):
                mask[3 * i + k, self._sigma + 3 * i + k] = True
                a[3 * i + k, self._sigma + 3 * i + k] = -1.0
                a[3 * i + k, nu + k] = -1.0
            r, b = robot.base.wheel_radius, robot.base.half_track
            w_row = 3 * n + nz + 2 * i
            a[w_row, c0 : c0 + 2] = (1.0 / r, -b / r)  # left wheel, then right (eq. 15)
            a[w_row + 1, c0 : c0 + 2] = (1.0 / r, b / r)
            mask[w_row : w_row + 2, c0 : c0 + 2] = True
        a[3 * n : 3 * n + nz] = np.eye(nz)
        mask[3 * n : 3 * n + nz] = np.eye(nz, dtype=bool)
        self._A = a
        self._pair_start = rows - pair_rows
        cols, rows_nz = np.nonzero(mask.T)  # column by column: the order of csc values
        indptr = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=nz))])
        self._A_pattern = (rows_nz, indptr, rows)
        # where each csc value sits in A (row-major), and the buffer the step gathers them into
        self._A_take = rows_nz * nz + cols
        self._A_x = np.empty(self._A_take.shape[0])

    def _A_values(self) -> np.ndarray:
        """A's values in the fixed csc order, gathered into a preallocated buffer."""
        return np.take(self._A.reshape(-1), self._A_take, out=self._A_x)

    def _csc(self) -> sparse.csc_matrix:
        rows_nz, indptr, rows = self._A_pattern
        return sparse.csc_matrix((self._A_values().copy(), rows_nz, indptr), shape=(rows, self._nz))

    def reset(self, states: Sequence[State]) -> None:
        """Restart the timing law; set up the osqp solver once, at the start posture."""
        super().reset(states)
        self._postures = [np.array(s.q) for s in states]
        self.build_qp(states, self.frames(states))
        self._solver = FixedPatternQP(
            sparse.csc_matrix(np.triu(self._P)),
            self._q,
            self._csc(),
            self._lower,
            self._upper,
            self._settings,
        )

    def build_qp(self, states: Sequence[State], frames: Sequence) -> CentralQP:
        """Build the step's QP in the buffers (the Jacobians, the right-hand sides, bounds).

        Uses :attr:`object_reference` and :attr:`pose_hat` (the object's desired motion and
        its estimate at this step); does not solve.

        Args:
            states: Each robot's measured state.
            frames: Their :class:`~wmm_pin.kinematics.FrameState`.

        Returns:
            The problem, also kept as :attr:`problem`.
        """
        g = self.gains
        n = self.team.size
        ref = self.object_reference
        a, q, lower, upper = self._A, self._q, self._lower, self._upper
        nu = self._xi
        x, y, z, psi = self.pose_hat
        c, s = math.cos(psi), math.sin(psi)
        k_o, k_f = g.object_gain, g.formation_gain
        dpsi = math.remainder(ref.psi - psi, 2.0 * math.pi)
        xi_c = (
            ref.vx + k_o * (ref.x - x),
            ref.vy + k_o * (ref.y - y),
            k_o * (ref.z - z),
            ref.psi_dot + k_o * dpsi,
        )
        q[:] = 0.0
        q[nu : nu + 4] = [-2.0 * g.object_weight * v for v in xi_c]
        for i, state in enumerate(states):
            c0, c1 = self._starts[i], self._starts[i + 1]
            a[3 * i : 3 * i + 3, c0:c1] = frames[i].jacobian[:3]
            r = self._offsets[i]
            ax, ay = c * r[0] - s * r[1], s * r[0] + c * r[1]
            a[3 * i, nu + 3] = ay  # -G_i: -(z x a_i) = (a_y, -a_x, 0)
            a[3 * i + 1, nu + 3] = -ax
            p = frames[i].position.tolist()
            rhs = (
                -k_f * (p[0] - x - ax),
                -k_f * (p[1] - y - ay),
                -k_f * (p[2] - z - r[2]),
            )
            lower[3 * i : 3 * i + 3] = rhs
            upper[3 * i : 3 * i + 3] = rhs
            q_arm = state.q
            q[c0 + 2 : c1] = -2.0 * g.posture_weight * g.posture_gain * (self._postures[i] - q_arm)
            vmax, k_lo, k_hi = self._arm[i]
            k_q = g.limit_gain * q_arm
            lo = np.maximum(-vmax, k_lo - k_q)
            hi = np.maximum(np.minimum(vmax, k_hi - k_q), lo)
            lower[3 * n + c0 + 2 : 3 * n + c1] = lo
            upper[3 * n + c0 + 2 : 3 * n + c1] = hi
        self.problem = CentralQP(self._P, q, a, lower, upper)
        return self.problem

    def step(self, t: float, states: Sequence[State]) -> list[Command]:
        """Every robot's command from one QP; then advance the timing law.

        Raises:
            NoSolutionFound: osqp did not solve the QP.
        """
        frames = self.begin(t, states)
        self.build_qp(states, frames)
        if self.avoidance is not None:
            first = self._pair_start
            fill_pair_rows(
                self.avoidance, t, states, self._starts, self._A[first:, : self._xi],
                self._lower[first:], self._q[: self._xi],
            )  # fmt: skip
        if self._solver is None:
            raise InvalidTeam("coordinator", "call reset() before step()")
        z = self._solver.solve(
            self.problem,
            A_x=self._A_values(),
            q=self._q,
            lower=self._lower,
            upper=self._upper,
        )
        n = self.team.size
        commands = []
        diagnostics: list[tuple[float, ...]] = []
        desired = self.signals.desired_points
        for i, robot in enumerate(self.team.robots):
            c0, c1 = self._starts[i], self._starts[i + 1]
            bounds = slice(3 * n + c0, 3 * n + c1)
            u = np.minimum(np.maximum(z[c0:c1], self._lower[bounds]), self._upper[bounds])
            v, w = robot.base.saturate(float(u[0]), float(u[1]))
            qdot = u[2:].copy()
            qdot.flags.writeable = False
            commands.append(Command.trusted(v, w, qdot))
            slack = z[self._sigma + 3 * i : self._sigma + 3 * i + 3]
            error = math.dist(frames[i].position.tolist(), desired[i])
            diagnostics.append((float(slack[0]), float(slack[1]), float(slack[2]), error))
        self.diagnostics = diagnostics
        self.advance(commands, states, frames)
        return commands
