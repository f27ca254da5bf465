r"""The decentralised coordinator: one task-space tracker per robot, on one commanded object pose.

Each robot's :class:`~controllers.task_space.TaskSpaceTracker` tracks its grasp point of one
commanded object pose, between the desired pose and the estimate (see
:mod:`multi.coordination`),

.. math::

    o_c = o_d + \beta (\hat o - o_d), \qquad
    \beta = \beta_{max} \min(1, \rho / \rho_{ref}), \qquad
    \rho = \max_i \| p_i - \hat g_i \|,

so all references stay one rigid body; rho, the residual of the rigid fit (the largest spring
stretch), is small while the grasps are consistent (beta near 0: each robot tracks the desired
grasp) and grows when one robot lags, and then the others wait for it.

With collision avoidance, each tracker's QP holds the distance dampers of its robot
(:mod:`controllers.distance_limit`) against the scene and the other robots' geometry, placed
at their current states and taken as still (each robot keeps its own distance; two robots
approaching each other both slow).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from controllers.distance_limit import CollisionAvoidance
from controllers.task_space import TaskSpaceTracker
from controllers.task_space_gains import TaskSpaceGains
from multi.coordination import ObjectLoop, SlowingLaw, team_avoidance
from multi.team import Team
from wmm_pin.errors import InvalidTeam
from wmm_pin.geometry import require_positive
from wmm_pin.reference import EEReference
from wmm_pin.state import Command, State


class DecentralisedCoordinator(ObjectLoop):
    """Decentralised: one :class:`~controllers.task_space.TaskSpaceTracker` per robot.

    A :class:`~multi.coordination.Coordinator`.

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

    diagnostic_names: tuple[str, ...] = TaskSpaceTracker.diagnostic_names

    def __init__(
        self,
        team: Team,
        gains: TaskSpaceGains | None = None,
        *,
        consistency: float = 0.9,
        consistency_residual: float = 2e-3,
        slowing: SlowingLaw | None = None,
        period: float = 0.01,
        avoidance: Sequence[CollisionAvoidance] | None = None,
    ) -> None:
        """One tracker per robot, with ``gains`` (the tracker's defaults when ``None``).

        ``avoidance``: one per robot (their ``peers`` the other robots' models), or ``None``.
        """
        super().__init__(team, slowing, period)
        if not (isinstance(consistency, int | float) and 0.0 <= consistency < 1.0):
            raise InvalidTeam("consistency", f"must be in [0, 1), got {consistency!r}")
        self.consistency = float(consistency)
        self.consistency_residual = require_positive(
            consistency_residual, "consistency_residual", error=InvalidTeam
        )
        self.beta = 0.0
        self.avoidance = team_avoidance(team, avoidance, every=False)
        limits: list[CollisionAvoidance | None] = (
            list(self.avoidance) if self.avoidance is not None else [None] * team.size
        )
        self.trackers = [
            TaskSpaceTracker(r, gains, period=period, avoidance=limit)
            for r, limit in zip(team.robots, limits, strict=True)
        ]

    def reset(self, states: Sequence[State]) -> None:
        """Restart the timing law and every tracker."""
        super().reset(states)
        pose = self.object_reference.pose
        for i, (tracker, state) in enumerate(zip(self.trackers, states, strict=True)):
            tracker.reset(state, self._reference(0.0, i, pose))

    def _reference(self, t: float, i: int, pose: tuple[float, float, float, float]) -> EEReference:
        g, gd, gdd = self.grasp(i, pose)
        return EEReference(t, np.array(g), np.array(gd), np.array(gdd))

    def step(self, t: float, states: Sequence[State]) -> list[Command]:
        """Every robot's command for this step; then advance the timing law."""
        frames = self.begin(t, states)  # (every robot placed before any QP looks at its peers)
        ref = self.object_reference
        # the commanded pose, between the desired one and the estimate (beta from the fit's
        # residual); the velocity and acceleration fed forward are the desired motion's
        x, y, z, psi = self.pose_hat
        c, s = math.cos(psi), math.sin(psi)
        worst = 0.0
        for frame, r in zip(frames, self._offsets, strict=True):
            p = frame.position.tolist()
            dx = p[0] - x - c * r[0] + s * r[1]
            dy = p[1] - y - s * r[0] - c * r[1]
            dz = p[2] - z - r[2]
            worst = max(worst, dx * dx + dy * dy + dz * dz)
        beta = self.consistency * min(1.0, math.sqrt(worst) / self.consistency_residual)
        self.beta = beta
        dpsi = math.remainder(psi - ref.psi, 2.0 * math.pi)
        pose = (
            ref.x + beta * (x - ref.x),
            ref.y + beta * (y - ref.y),
            ref.z + beta * (z - ref.z),
            ref.psi + beta * dpsi,
        )
        commands = []
        diagnostics = []
        for i, (tracker, state) in enumerate(zip(self.trackers, states, strict=True)):
            commands.append(tracker.command(t, state, self._reference(t, i, pose)))
            diagnostics.append(tracker.diagnostics)
        self.diagnostics = diagnostics
        self.advance(commands, states, frames)
        return commands
