r"""Coordination: the object's motion becomes each robot's end-effector reference.

Both coordinators share the loop closed on the object and the slowing of its timing law:

* **Object estimate.** The object's pose is the spring equilibrium of the actual end-effector
  positions, a least-squares rigid fit (:meth:`multi.springs.GraspSprings.equilibrium`).
* **Grasp references.** For the object pose (o, psi) and its derivatives, robot i's end effector
  should be at g_i = o + a_i with a_i = R_z(psi) r_i, moving with

  .. math::

      \dot g_i = \dot o + \dot\psi \, \hat z \times a_i, \qquad
      \ddot g_i = \ddot o + \ddot\psi \, \hat z \times a_i - \dot\psi^2 a_i .

* **Slowing.** Each step every robot's use of its limits is measured from its last command and
  state: wheel speed and joint rates over their limits (rate limits, which scale with the time
  scale lambda), joint positions (|q - centre| / half-range) and reach (distance from the mount
  to the end effector over the arm's outer reach) (position limits). The allowed time scale is
  lambda u* / u for a rate use u above 0 (u* = :attr:`SlowingLaw.target`) and falls linearly
  from 1 to the floor as a position use goes from :attr:`SlowingLaw.position_start` to 1; the
  smallest over all robots and limits is the team's, and lambda follows it with a first-order lag
  and rate limits. So the team moves no faster than its most constrained member.

:class:`Coordinator` (decentralised) gives each robot its own
:class:`~controllers.task_space.TaskSpaceTracker`. It closes the loop on the object through the
references: they are the grasps of one commanded pose between the desired pose and the estimate,

.. math::

    o_c = o_d + \beta (\hat o - o_d), \qquad
    \beta = \beta_{max} \min(1, \rho / \rho_{ref}), \qquad
    \rho = \max_i \| p_i - \hat g_i \|,

so all references stay one rigid body; rho, the residual of the rigid fit (the largest spring
stretch), is small while the grasps are consistent (beta near 0: each robot tracks the desired
grasp) and grows when one robot lags, and then the others wait for it.

:class:`CentralisedCoordinator` solves one osqp QP per step over every robot's inputs u_i, the
object twist xi = (v_x, v_y, v_z, r) and slacks sigma_i:

.. math::

    \min \sum_i \big(w_d \|u_i\|^2 + w_p \|\dot q_i - k_p (q_{nom,i} - q_i)\|^2\big)
        + w_o \|\xi - \xi_c\|^2 + w_\sigma \sum_i \|\sigma_i\|^2

    \text{s.t.} \quad J_i u_i - G_i \xi - \sigma_i = -k_f (p_i - \hat g_i), \quad
        G_i = [\, I_3 \;|\; \hat z \times \hat a_i \,],

with the joint-limit dampers and wheel-speed rows of each robot, where
xi_c = xi_d + k_o (pose_d - pose_hat) is the object's commanded twist and the right-hand side
pulls every end effector back onto the fitted rigid body. The rigid-grasp equalities are softened
by the slacks only: with w_sigma >> w_o the QP slows the object rather than stretch the grasps.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import osqp
import scipy.sparse as sparse

from controllers.task_space import NoSolutionFound, TaskSpaceGains, TaskSpaceTracker
from multi.errors import InvalidTeam
from multi.object_path import ObjectReference
from multi.team import Team
from wmm_pin.kinematics import arm_reach, ee_frame_state
from wmm_pin.reference import Reference
from wmm_pin.state import Command, State

logger = logging.getLogger(__name__)

OSQP_INFINITY = 1e30
_SOLVED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


@dataclass(frozen=True)
class SlowingLaw:
    """How the coordinator slows the object's timing law (see the module docstring).

    Attributes:
        enabled: Slow at all (``False``: lambda stays 1).
        target: u*, the largest rate use (wheel speed, joint rate over limit) aimed at.
        position_start: Position use (joint position, reach) at which slowing starts.
        floor: Smallest time scale.
        lag: Time constant of lambda [s].
        rate_down: Fastest decrease of lambda [1/s].
        rate_up: Fastest increase of lambda [1/s].
    """

    enabled: bool = True
    target: float = 0.8
    position_start: float = 0.92
    floor: float = 0.05
    lag: float = 0.1
    rate_down: float = 2.0
    rate_up: float = 0.3

    def __post_init__(self) -> None:
        """Validate: fractions in (0, 1), positive lag and rates."""
        for name in ("target", "position_start", "floor"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 < value < 1.0):
                raise InvalidTeam(f"slowing.{name}", f"must be in (0, 1), got {value!r}")
        for name in ("lag", "rate_down", "rate_up"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise InvalidTeam(f"slowing.{name}", f"must be positive, got {value!r}")

    def allowed(self, scale: float, uses: list[tuple[float, float]]) -> float:
        """The largest time scale the robots' limit uses allow, in [floor, 1].

        Args:
            scale: The time scale the uses were measured at.
            uses: (rate use, position use) of each robot.
        """
        allowed = 1.0
        for rate, position in uses:
            if rate > 1e-12:
                allowed = min(allowed, scale * self.target / rate)
            if position > self.position_start:
                fall = (position - self.position_start) / (1.0 - self.position_start)
                allowed = min(allowed, 1.0 - (1.0 - self.floor) * fall)
        return min(1.0, max(self.floor, allowed))

    def follow(self, scale: float, allowed: float, dt: float) -> float:
        """The time scale after ``dt`` [s] of first-order lag towards ``allowed``, rate-limited."""
        if not self.enabled:
            return scale
        rate = min(self.rate_up, max(-self.rate_down, (allowed - scale) / self.lag))
        return min(1.0, max(self.floor, scale + rate * dt))


def grasp_motion(
    offset: list[float], ref: ObjectReference, pose: tuple[float, float, float, float] | None = None
) -> tuple[list[float], list[float], list[float]]:
    r"""Position, velocity and acceleration of a grasp point carried by the object.

    .. math::

        g = o + a, \quad \dot g = \dot o + \dot\psi\, \hat z \times a, \quad
        \ddot g = \ddot o + \ddot\psi\, \hat z \times a - \dot\psi^2 a_{xy},
        \qquad a = R_z(\psi) r

    Args:
        offset: r, ``grasp_in_object`` (3 floats) [m].
        ref: The object's motion (velocity, acceleration, yaw rate and acceleration).
        pose: The object pose (x, y, z, psi) to place the grasp at; ``ref``'s own by default.

    Returns:
        (g, g', g''), three lists of 3 floats [m, m/s, m/s^2].
    """
    x, y, z, psi = ref.pose if pose is None else pose
    c, s = math.cos(psi), math.sin(psi)
    r = offset
    ax, ay = c * r[0] - s * r[1], s * r[0] + c * r[1]
    rate, acc = ref.psi_dot, ref.psi_ddot
    return (
        [x + ax, y + ay, z + r[2]],
        [ref.vx - rate * ay, ref.vy + rate * ax, 0.0],
        [ref.ax - acc * ay - rate * rate * ax, ref.ay + acc * ax - rate * rate * ay, 0.0],
    )


class _Limits:
    """Per-robot constants of the limit-use measures, as lists of floats."""

    def __init__(self, robot) -> None:
        base = robot.base
        self.inv_wheel = 1.0 / (base.wheel_radius * base.max_wheel_speed)
        self.track = base.half_track
        self.inv_rate = (1.0 / np.asarray(robot.qdot_max)).tolist()
        limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
        lower = np.where(limited, robot.q_lower, 0.0)
        upper = np.where(limited, robot.q_upper, 0.0)
        self.mid = (0.5 * (lower + upper)).tolist()
        span = upper - lower
        usable = limited & (span > 0)
        self.inv_half = np.where(usable, 2.0 / np.where(usable, span, 1.0), 0.0).tolist()
        self.inv_reach = 1.0 / max(arm_reach(robot)[1], 1e-9)

    def uses(self, command: Command, q: list[float], ee, mount) -> tuple[float, float]:
        """(rate use, position use) of one robot."""
        rate = (abs(command.v) + self.track * abs(command.w)) * self.inv_wheel
        for qd, inv in zip(command.qdot.tolist(), self.inv_rate, strict=True):
            rate = max(rate, abs(qd) * inv)
        position = 0.0
        for value, mid, inv in zip(q, self.mid, self.inv_half, strict=True):
            position = max(position, abs(value - mid) * inv)
        dx, dy, dz = ee[0] - mount[0], ee[1] - mount[1], ee[2] - mount[2]
        position = max(position, math.sqrt(dx * dx + dy * dy + dz * dz) * self.inv_reach)
        return rate, position


class _Base:
    """The object loop shared by both coordinators: time scale, references, limit uses."""

    diagnostic_names: tuple[str, ...] = ()

    def __init__(self, team: Team, slowing: SlowingLaw | None, period: float) -> None:
        if not (math.isfinite(period) and period > 0):
            raise InvalidTeam("dt", f"must be positive, got {period}")
        self.team = team
        self.slowing = slowing or SlowingLaw()
        self.period = float(period)
        self._limits = [_Limits(r) for r in team.robots]
        self._offsets = team.offsets.tolist()
        self.tau = 0.0
        self.time_scale = 1.0
        self.time_scale_rate = 0.0
        #: Largest (rate use, position use) of each robot at the last step.
        self.uses: list[tuple[float, float]] = [(0.0, 0.0)] * team.size
        self.object_reference: ObjectReference | None = None
        self.diagnostics: list[tuple[float, ...]] = [()] * team.size

    @property
    def finished(self) -> bool:
        """Whether the virtual time has reached the end of the timing law."""
        return self.tau >= self.team.trajectory.duration

    def reset(self, states: list[State]) -> None:
        """Back to the start of the timing law, at time scale 1."""
        self.tau = 0.0
        self.time_scale = 1.0
        self.time_scale_rate = 0.0
        self.object_reference = self.team.trajectory.at(0.0, 0.0)

    def _grasp(self, i: int, ref: ObjectReference, pose) -> tuple[list, list, list]:
        return grasp_motion(self._offsets[i], ref, pose)

    def _advance(self, commands, qs, points, mounts) -> None:
        """Measure the limit uses, update lambda and advance the virtual time by lambda dt."""
        law, lam, dt = self.slowing, self.time_scale, self.period
        self.uses = [
            limits.uses(command, q, ee, mount)
            for limits, command, q, ee, mount in zip(
                self._limits, commands, qs, points, mounts, strict=True
            )
        ]
        self.tau = min(self.tau + lam * dt, self.team.trajectory.duration)
        self.time_scale = law.follow(lam, law.allowed(lam, self.uses), dt)
        self.time_scale_rate = (self.time_scale - lam) / dt

    def desired_points(self) -> list[list[float]]:
        """Each robot's desired grasp point of the last step (from the desired object pose)."""
        ref = self.object_reference
        return [self._grasp(i, ref, ref.pose)[0] for i in range(self.team.size)]


class Coordinator(_Base):
    """Decentralised: one :class:`~controllers.task_space.TaskSpaceTracker` per robot.

    Attributes:
        team: The team.
        trackers: Each robot's tracker.
        consistency: beta_max in [0, 1), the largest weight of the estimated pose in the
            commanded one.
        consistency_residual: rho_ref, the fit residual at which beta reaches beta_max [m].
        beta: beta of the last step.
        slowing: The slowing law.
        period: Control period [s].
    """

    diagnostic_names = TaskSpaceTracker.diagnostic_names

    def __init__(
        self,
        team: Team,
        gains: TaskSpaceGains | None = None,
        *,
        consistency: float = 0.9,
        consistency_residual: float = 2e-3,
        slowing: SlowingLaw | None = None,
        period: float = 0.01,
    ) -> None:
        """One tracker per robot, with ``gains`` (the tracker's defaults when ``None``)."""
        super().__init__(team, slowing, period)
        if not (isinstance(consistency, int | float) and 0.0 <= consistency < 1.0):
            raise InvalidTeam("consistency", f"must be in [0, 1), got {consistency!r}")
        if not (
            isinstance(consistency_residual, int | float)
            and math.isfinite(consistency_residual)
            and consistency_residual > 0
        ):
            raise InvalidTeam(
                "consistency_residual", f"must be positive, got {consistency_residual!r}"
            )
        self.consistency = float(consistency)
        self.consistency_residual = float(consistency_residual)
        self.beta = 0.0
        self.trackers = [TaskSpaceTracker(r, gains, period=period) for r in team.robots]

    def reset(self, states: list[State]) -> None:
        """Restart the timing law and every tracker (set up its solver)."""
        super().reset(states)
        ref = self.object_reference
        for i, (tracker, state) in enumerate(zip(self.trackers, states, strict=True)):
            g, gd, gdd = self._grasp(i, ref, ref.pose)
            start = Reference(0.0, ee=np.array(g), ee_vel=np.array(gd), ee_acc=np.array(gdd))
            tracker.reset(state, start)

    def step(self, t, states, qs, points, mounts, pose_hat) -> list[Command]:
        """Every robot's command for this step; then advance the timing law.

        Args:
            t: Time [s].
            states: Each robot's state.
            qs: Each robot's arm joints as lists of floats.
            points: Each robot's end-effector position (x, y, z) [m].
            mounts: Each robot's arm mount position (x, y, z) [m].
            pose_hat: The object's estimated pose (x, y, z, psi).
        """
        ref = self.team.trajectory.at(t, self.tau, self.time_scale, self.time_scale_rate)
        self.object_reference = ref
        # the commanded pose, between the desired one and the estimate (beta from the fit's
        # residual); the velocity and acceleration fed forward are the desired motion's
        x, y, z, psi = pose_hat
        c, s = math.cos(psi), math.sin(psi)
        worst = 0.0
        for p, r in zip(points, self._offsets, strict=True):
            dx = p[0] - x - c * r[0] + s * r[1]
            dy = p[1] - y - s * r[0] - c * r[1]
            dz = p[2] - z - r[2]
            worst = max(worst, dx * dx + dy * dy + dz * dz)
        beta = self.consistency * min(1.0, math.sqrt(worst) / self.consistency_residual)
        self.beta = beta
        dpsi = math.remainder(pose_hat[3] - ref.psi, 2.0 * math.pi)
        pose = (
            ref.x + beta * (pose_hat[0] - ref.x),
            ref.y + beta * (pose_hat[1] - ref.y),
            ref.z + beta * (pose_hat[2] - ref.z),
            ref.psi + beta * dpsi,
        )
        commands = []
        diagnostics = []
        for i, (tracker, state) in enumerate(zip(self.trackers, states, strict=True)):
            g, gd, gdd = self._grasp(i, ref, pose)
            reference = Reference(t, ee=np.array(g), ee_vel=np.array(gd), ee_acc=np.array(gdd))
            commands.append(tracker.command(t, state, reference))
            diagnostics.append(tracker.diagnostics)
        self.diagnostics = diagnostics
        self._advance(commands, qs, points, mounts)
        return commands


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
        for name, value in self.__dict__.items():
            low_ok = (
                value >= 0
                if name in ("limit_margin", "posture_weight", "posture_gain")
                else (value > 0)
            )
            if not (isinstance(value, int | float) and math.isfinite(value) and low_ok):
                raise InvalidTeam(f"gains.{name}", f"out of range: {value!r}")


class CentralisedCoordinator(_Base):
    """One osqp QP per step over all robots' inputs and the object twist (module docstring).

    Attributes:
        team: The team.
        gains: Weights and gains.
        problem: The last QP built.
    """

    diagnostic_names = ("slack_x", "slack_y", "slack_z", "ee_error")

    def __init__(
        self,
        team: Team,
        gains: CentralGains | None = None,
        *,
        slowing: SlowingLaw | None = None,
        period: float = 0.01,
        osqp_settings: dict | None = None,
    ) -> None:
        """Lay out the QP (its sparsity pattern is fixed; the solver is set up at reset)."""
        super().__init__(team, slowing, period)
        self.gains = g = gains or CentralGains()
        robots = team.robots
        n = team.size
        sizes = [r.n_inputs for r in robots]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        nu = int(starts[-1])
        self._starts = starts.tolist()
        self._xi = nu
        self._sigma = nu + 4
        nz = nu + 4 + 3 * n
        self._nz = nz
        rows = 3 * n + nz + 2 * n
        mask = np.zeros((rows, nz), dtype=bool)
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
            a[w_row, c0 : c0 + 2] = (1.0 / r, b / r)
            a[w_row + 1, c0 : c0 + 2] = (1.0 / r, -b / r)
            mask[w_row : w_row + 2, c0 : c0 + 2] = True
        a[3 * n : 3 * n + nz] = np.eye(nz)
        mask[3 * n : 3 * n + nz] = np.eye(nz, dtype=bool)
        self._A = a
        self._mask_t = mask.T.copy()
        cols, rows_nz = np.nonzero(self._mask_t)
        indptr = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=nz))])
        self._A_pattern = (rows_nz, indptr, rows)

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
        self._solver: osqp.OSQP | None = None
        self._postures: list[np.ndarray] = []
        self.problem: CentralQP | None = None

    def _csc(self) -> sparse.csc_matrix:
        rows_nz, indptr, rows = self._A_pattern
        return sparse.csc_matrix((self._A.T[self._mask_t], rows_nz, indptr), shape=(rows, self._nz))

    def reset(self, states: list[State]) -> None:
        """Restart the timing law; set up the osqp solver once, at the start posture."""
        super().reset(states)
        self._postures = [np.array(s.q) for s in states]
        ref = self.object_reference
        pose = ref.pose
        self.build_qp(0.0, states, [self._grasp(i, ref, pose)[0] for i in range(len(states))], pose)
        self._solver = osqp.OSQP()
        self._solver.setup(
            sparse.csc_matrix(np.triu(self._P)),
            self._q,
            self._csc(),
            self._lower,
            self._upper,
            **self._settings,
        )

    def build_qp(self, t, states, points, pose_hat) -> CentralQP:
        """Build the step's QP in the buffers (the Jacobians, the right-hand sides, bounds).

        Uses :attr:`object_reference` (the object's desired motion at this step); does not
        solve. The arguments are those of :meth:`Coordinator.step`.

        Returns:
            The problem, also kept as :attr:`problem`.
        """
        g = self.gains
        team, n = self.team, self.team.size
        ref = self.object_reference
        a, q, lower, upper = self._A, self._q, self._lower, self._upper
        nu = self._xi
        x, y, z, psi = pose_hat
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
        for i, (robot, state) in enumerate(zip(team.robots, states, strict=True)):
            c0, c1 = self._starts[i], self._starts[i + 1]
            _, _, jac = ee_frame_state(robot, state)
            a[3 * i : 3 * i + 3, c0:c1] = jac[:3]
            r = self._offsets[i]
            ax, ay = c * r[0] - s * r[1], s * r[0] + c * r[1]
            a[3 * i, nu + 3] = ay  # -G_i: -(z x a_i) = (a_y, -a_x, 0)
            a[3 * i + 1, nu + 3] = -ax
            p = points[i]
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

    def step(self, t, states, qs, points, mounts, pose_hat) -> list[Command]:
        """Every robot's command from one QP; then advance the timing law.

        The arguments are those of :meth:`Coordinator.step`.

        Raises:
            NoSolutionFound: osqp did not solve the QP.
        """
        ref = self.team.trajectory.at(t, self.tau, self.time_scale, self.time_scale_rate)
        self.object_reference = ref
        self.build_qp(t, states, points, pose_hat)
        solver = self._solver
        if solver is None:
            raise InvalidTeam("coordinator", "call reset() before step()")
        solver.update(q=self._q, l=self._lower, u=self._upper, Ax=self._A.T[self._mask_t])
        result = solver.solve(raise_error=False)
        if result.info.status_val not in _SOLVED:
            raise NoSolutionFound(self.problem, result)
        z = result.x
        n = self.team.size
        commands = []
        diagnostics = []
        desired = [self._grasp(i, ref, ref.pose)[0] for i in range(n)]
        for i, robot in enumerate(self.team.robots):
            c0, c1 = self._starts[i], self._starts[i + 1]
            base_row = 3 * n + c0
            u = np.minimum(np.maximum(z[c0:c1], self._lower[base_row : base_row + c1 - c0]),
                           self._upper[base_row : base_row + c1 - c0])  # fmt: skip
            v, w = robot.base.saturate(float(u[0]), float(u[1]))
            qdot = u[2:].copy()
            qdot.flags.writeable = False
            commands.append(Command.trusted(v, w, qdot))
            slack = z[self._sigma + 3 * i : self._sigma + 3 * i + 3]
            p, d = points[i], desired[i]
            error = math.sqrt(sum((p[k] - d[k]) ** 2 for k in range(3)))
            diagnostics.append((float(slack[0]), float(slack[1]), float(slack[2]), error))
        self.diagnostics = diagnostics
        self._advance(commands, qs, points, mounts)
        return commands
