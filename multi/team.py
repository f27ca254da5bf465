"""A team: several WMMs, one payload, one object trajectory, and where each robot starts.

Start-up places every robot so that its end effector sits on its grasp at the object's start pose:
the arm's posture is its ready posture, moved (least-norm steps on the arm joints) until the end
effector is at the grasp's height, and the base position then follows from the inverse posture
map :func:`wmm_pin.kinematics.base_pose_for` with the base heading given (by default the
direction the object's path leaves in, so the bases start driving forward).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from multi.object_path import ObjectTrajectory
from multi.payload import Payload, transform_points
from multi.springs import DEFAULT_STIFFNESS, GraspSprings, stiffness_array
from wmm_pin.errors import (
    DuplicateGrasp,
    EmptyTeam,
    GraspOutOfReach,
    InvalidTeam,
    UnreachableTarget,
)
from wmm_pin.kinematics import base_pose_for, ee_jacobian, ee_position, reachable
from wmm_pin.robot import WMM
from wmm_pin.state import State

logger = logging.getLogger(__name__)

#: Largest end-effector height error [m] accepted by :func:`posture_at_height`.
HEIGHT_TOLERANCE = 1e-7
#: Least horizontal spread [m] of the grasps held: closer, they do not fix the object's heading.
MIN_GRASP_SPREAD = 1e-3


def start_posture(robot: WMM) -> np.ndarray:
    """The arm posture a robot starts from: its ready posture."""
    return np.array(robot.ready_state().q)


def posture_at_height(
    robot: WMM, q0: npt.ArrayLike, height: float, iterations: int = 50
) -> np.ndarray:
    """Arm joints near ``q0`` that put the end effector at ``height`` [m].

    Weighted Gauss-Newton on the height alone, q <- q + W J_z^T (z* - z) / (J_z W J_z^T), with
    J_z the height row of the arm columns of the end-effector Jacobian and W_jj the square of
    joint j's room to its nearer limit over its half-range (1 for an unlimited joint), so joints
    near a limit move least; q is kept within the limits (less 0.05).

    Raises:
        UnreachableTarget: The height is not reached (out of the arm's vertical range).
    """
    q = np.array(q0, dtype=float)
    lo = robot.q_lower + 0.05
    hi = robot.q_upper - 0.05
    limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    half = np.where(limited, 0.5 * (robot.q_upper - robot.q_lower), 1.0)
    state = State(0.0, 0.0, 0.0, q)
    for _ in range(iterations):
        error = height - float(ee_position(robot, state)[2])
        if abs(error) < HEIGHT_TOLERANCE:
            return q
        row = ee_jacobian(robot, state, position_only=True)[2, 2:]
        room = np.where(limited, np.minimum(q - robot.q_lower, robot.q_upper - q) / half, 1.0)
        weighted = row * np.maximum(room, 1e-3) ** 2
        norm = float(row @ weighted)
        if norm < 1e-10:
            break
        step = weighted * (error / norm)
        largest = float(np.abs(step).max())
        if largest > 0.3:
            step *= 0.3 / largest
        q = np.minimum(np.maximum(q + step, lo), hi)
        state = State(0.0, 0.0, 0.0, q)
    z = float(ee_position(robot, state)[2])
    raise UnreachableTarget(
        f"{robot.name} cannot put its end effector at height {height:.4g} m (it gets to {z:.4g} m)"
    )


class Team:
    """N robots holding one payload, and the object's trajectory.

    Attributes:
        robots: The robots, in order.
        payload: The object.
        trajectory: The object's desired motion.
        grasp_index: Index into ``payload.grasps`` of the grasp each robot holds, shape (N,).
        offsets: ``grasp_in_object`` of each robot's grasp, shape (N, 3) [m].
        springs: The grasp springs (stiffness per robot).
        start: Each robot's start state (end effector on its grasp unless states were given).
    """

    def __init__(
        self,
        robots: Sequence[WMM],
        payload: Payload,
        trajectory: ObjectTrajectory,
        *,
        assignment: Sequence[int | str] | None = None,
        headings: Sequence[float] | float | None = None,
        postures: Sequence[npt.ArrayLike | None] | None = None,
        initial_states: Sequence[State] | None = None,
        stiffness: float | npt.ArrayLike = DEFAULT_STIFFNESS,
    ) -> None:
        """Validate the team and place every robot.

        Args:
            robots: The robots (at least two, on grasps apart: one ball grasp, or several at one
                horizontal point, leave the object's heading free).
            payload: The object.
            trajectory: Its desired motion; its height is where the object's origin is carried.
            assignment: The grasp (index or name) each robot holds; the first N by default.
            headings: Base heading of each robot at the start [rad] (one number: all); by
                default the direction the path leaves in.
            postures: Arm posture each robot starts near (``None`` entries: ready posture).
            initial_states: Start states given directly instead of placing the robots; each
                grasp must then be within its robot's reach.
            stiffness: Grasp spring stiffness, one value or one per robot [N/m].

        Raises:
            EmptyTeam: No robot (field ``robots``).
            DuplicateGrasp: Two robots on one grasp (field ``assignment``).
            GraspOutOfReach: A grasp its robot cannot reach at the start (field
                ``grasps[<name>]``).
            InvalidTeam: More robots than grasps, an unknown grasp, sizes that do not match,
                grasps that do not fix the object's heading (field ``robots``).
        """
        robots = tuple(robots)
        if not robots:
            raise EmptyTeam("robots", "a team needs at least one robot")
        n = len(robots)
        grasps = payload.grasps
        if assignment is None:
            if n > len(grasps):
                raise InvalidTeam(
                    "robots", f"{n} robots but the payload has only {len(grasps)} grasps"
                )
            index = list(range(n))
        else:
            if len(assignment) != n:
                raise InvalidTeam("assignment", f"expected {n} grasps, got {len(assignment)}")
            index = [
                payload.index(a) if isinstance(a, str) else _grasp_index(a, len(grasps))
                for a in assignment
            ]
        holders: dict[int, int] = {}
        for robot_i, grasp_i in enumerate(index):
            if grasp_i in holders:
                raise DuplicateGrasp(
                    "assignment",
                    f"robots {holders[grasp_i]} and {robot_i} both hold grasp "
                    f"{grasps[grasp_i].name!r}",
                )
            holders[grasp_i] = robot_i
        grasp_index = np.array(index, dtype=int)
        offsets = payload.grasp_positions[grasp_index]
        if float(np.ptp(offsets[:, :2], axis=0).max()) < MIN_GRASP_SPREAD:
            raise InvalidTeam(
                "robots",
                f"{n} robot(s) on grasps at one horizontal point: ball grasps there leave the "
                "object free to turn about them (its heading unknown); a team needs two or more "
                "robots on grasps apart",
            )
        self.robots = robots
        self.payload = payload
        self.trajectory = trajectory
        self.grasp_index = grasp_index
        self.offsets = offsets
        self.springs = GraspSprings(self.offsets, stiffness_array(stiffness, n))
        self.start = self._place(headings, postures, initial_states)

    @property
    def size(self) -> int:
        """N, the number of robots."""
        return len(self.robots)

    @property
    def grasp_names(self) -> list[str]:
        """Name of the grasp each robot holds."""
        return [self.payload.grasps[i].name for i in self.grasp_index]

    def grasp_points(self, pose: npt.ArrayLike) -> np.ndarray:
        """World position of each robot's grasp for the object pose (x, y, z, psi), (N, 3)."""
        x, y, z, psi = (float(v) for v in np.asarray(pose, dtype=float).reshape(4))
        return transform_points(self.offsets, x, y, z, psi)

    def displaced(self, offsets: npt.ArrayLike) -> list[State]:
        """The start states with each base moved by ``offsets`` (N, 2) [m]: initial grasp errors."""
        shift = np.asarray(offsets, dtype=float).reshape(self.size, 2)
        return [
            s.replace(x=s.x + dx, y=s.y + dy) for s, (dx, dy) in zip(self.start, shift, strict=True)
        ]

    def _place(
        self,
        headings: Sequence[float] | float | None,
        postures: Sequence[npt.ArrayLike | None] | None,
        initial_states: Sequence[State] | None,
    ) -> tuple[State, ...]:
        n = self.size
        points = self.grasp_points(self.trajectory.start_pose())
        names = self.grasp_names
        if initial_states is not None:
            given = tuple(initial_states)
            if len(given) != n:
                raise InvalidTeam("initial_states", f"expected {n} states, got {len(given)}")
            for robot, state, point, name in zip(self.robots, given, points, names, strict=True):
                robot.check_state(state)
                if not reachable(robot, state, point):
                    raise GraspOutOfReach(
                        f"grasps[{name}]",
                        f"{robot.name} at ({state.x:.3f}, {state.y:.3f}) cannot reach the grasp at "
                        f"{np.round(point, 3).tolist()}",
                    )
            return given
        if headings is None:
            first = self.trajectory.path.point(0.0)
            headings = [math.atan2(first[3], first[2])] * n
        elif isinstance(headings, int | float):
            headings = [float(headings)] * n
        headings = list(headings)
        if len(headings) != n:
            raise InvalidTeam("headings", f"expected {n} headings, got {len(headings)}")
        postures = list(postures) if postures is not None else [None] * n
        if len(postures) != n:
            raise InvalidTeam("postures", f"expected {n} postures, got {len(postures)}")
        states = []
        for robot, point, name, phi, posture in zip(
            self.robots, points, names, headings, postures, strict=True
        ):
            q0 = start_posture(robot) if posture is None else np.asarray(posture, dtype=float)
            try:
                q = posture_at_height(robot, q0, float(point[2]))
                state = base_pose_for(robot, point, float(phi), q)
            except UnreachableTarget as exc:
                raise GraspOutOfReach(f"grasps[{name}]", str(exc)) from None
            states.append(state)
            logger.debug("%s on grasp %s: base at %s", robot.name, name, state.pose)
        return tuple(states)


def _grasp_index(value: object, count: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not 0 <= value < count:
        raise InvalidTeam("assignment", f"grasp index {value!r} is not in [0, {count})")
    return int(value)
