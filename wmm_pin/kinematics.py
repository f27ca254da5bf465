r"""Kinematics of a WMM: end-effector pose, the nonholonomic Jacobian, inverse posture, reach.

All functions take a :class:`~wmm_pin.robot.WMM` and a :class:`~wmm_pin.state.State` and return
numpy arrays. The robot's own ``pin.Data`` is the scratch space.

The base velocity of the planar root joint is expressed in the base frame, (v_x, v_y, w); the
unicycle constraint (eq. 7) is v_y = 0, so the nonholonomic Jacobian keeps the v_x and w
columns and drops v_y:

.. math::

    \dot p_E = J_{nh}(q) \, u, \qquad u = (v, \omega, \dot q_{arm})
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from wmm_pin.errors import InvalidParameter, UnreachableTarget
from wmm_pin.geometry import arc_step, lateral_velocities
from wmm_pin.robot import WMM
from wmm_pin.state import Command, State

#: Tolerance [m] on the end-effector height when a 3-D target is given to :func:`base_pose_for`.
HEIGHT_TOLERANCE = 1e-6


def ee_pose(robot: WMM, state: State) -> np.ndarray:
    """Homogeneous transform ``ee_to_world``, shape (4, 4)."""
    config = robot.configuration(state)
    pin.forwardKinematics(robot.model, robot.data, config)
    return pin.updateFramePlacement(robot.model, robot.data, robot.ee_frame_id).homogeneous


def ee_position(robot: WMM, state: State) -> np.ndarray:
    """End-effector position in the world frame, shape (3,) [m]."""
    config = robot.configuration(state)
    pin.forwardKinematics(robot.model, robot.data, config)
    return pin.updateFramePlacement(robot.model, robot.data, robot.ee_frame_id).translation.copy()


def ee_jacobian(robot: WMM, state: State, position_only: bool = False) -> np.ndarray:
    """The nonholonomic end-effector Jacobian.

    Rows are the end-effector's linear and angular velocity in the world frame (axes of the
    world, origin at the end effector); columns are the inputs (v, w, arm joint rates).

    Args:
        robot: The robot.
        state: Where to evaluate it.
        position_only: Keep only the three linear rows.

    Returns:
        Shape (6, 2 + n_arm), or (3, 2 + n_arm) with ``position_only``.
    """
    config = robot.configuration(state)
    jac = pin.computeFrameJacobian(
        robot.model, robot.data, config, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    columns = np.delete(jac, 1, axis=1)  # drop the base's lateral velocity
    return columns[:3] if position_only else columns


def body_velocity(robot: WMM, command: Command) -> np.ndarray:
    """The model's velocity vector (v, 0, w, qdot), shape (nv,), for a command."""
    if command.qdot.shape[0] != robot.n_arm:
        raise InvalidParameter(
            "qdot", f"has {command.qdot.shape[0]} entries, the robot has {robot.n_arm} arm joints"
        )
    velocity = np.empty(robot.model.nv)
    velocity[0] = command.v
    velocity[1] = 0.0
    velocity[2] = command.w
    velocity[3:] = command.qdot
    return velocity


def integrate(robot: WMM, state: State, command: Command, dt: float) -> State:
    """The state after holding ``command`` for ``dt`` seconds, integrated exactly on the manifold.

    The base follows the arc of constant (v, w) exactly, so its lateral velocity is zero by
    construction; the arm joints move by ``qdot * dt`` on their own manifolds
    (``pin.integrate``).

    Args:
        robot: The robot.
        state: The state at the start of the step.
        command: Inputs held over the step.
        dt: Step length [s].
    """
    config = pin.integrate(
        robot.model, robot.configuration(state), body_velocity(robot, command) * dt
    )
    new = robot.state(config)
    x, y = arc_step(state.x, state.y, state.phi, command.v * dt, command.w * dt)
    # keep the heading unwrapped: the planar joint stores only cos/sin
    return State(x, y, state.phi + command.w * dt, new.q)


def lateral_velocity(start: State, end: State, dt: float) -> float:
    """Body-frame lateral velocity [m/s] of the constant twist that takes ``start`` to ``end``.

    This is the residual of the nonholonomic constraint (7) over one step: zero when the base
    moved along an arc of constant (v, w).
    """
    return float(
        lateral_velocities(
            np.array([start.x, end.x]),
            np.array([start.y, end.y]),
            np.array([start.phi, end.phi]),
            dt,
        )[0]
    )


def mount_position(robot: WMM, state: State) -> np.ndarray:
    """World position of the first arm joint (the paper's mount point M, eq. 4), shape (3,) [m].

    The mount is fixed on the base (only fixed or locked joints lie between them), so this is
    the base pose applied to :attr:`WMM.mount_in_base`, without a Pinocchio call.
    """
    mx, my, mz = robot.mount_in_base
    c, s = math.cos(state.phi), math.sin(state.phi)
    return np.array([state.x + c * mx - s * my, state.y + s * mx + c * my, mz])


def arm_reach(robot: WMM) -> tuple[float, float]:
    """Inner and outer radius [m] of the arm's workspace about its first joint.

    The outer radius is the sum of the distances between successive joint origins (and the end
    effector), plus the travel of prismatic joints; the inner radius is what the longest segment
    leaves uncovered by the others (|L1 - L2| for a 2-link arm). Exact for a planar 2-link arm
    and for chains of spherical joints; a bound for other arms.
    """
    if robot.n_arm == 0:
        return 0.0, 0.0
    model, data = robot.model, robot.data
    state = robot.neutral_state()
    pin.forwardKinematics(model, data, robot.configuration(state))
    ee = pin.updateFramePlacement(model, data, robot.ee_frame_id).translation
    points = [data.oMi[model.getJointId(n)].translation for n in robot.arm_joints] + [ee]
    segments = [float(np.linalg.norm(b - a)) for a, b in zip(points[:-1], points[1:], strict=True)]
    travel = sum(
        hi - lo
        for name, lo, hi in zip(robot.arm_joints, robot.q_lower, robot.q_upper, strict=True)
        if robot.info.joints[name].type == "prismatic"
    )
    outer = sum(segments) + travel
    longest = max(segments)
    inner = max(0.0, longest - (outer - longest))
    return inner, outer


def reachable(robot: WMM, state: State, target: npt.ArrayLike) -> bool:
    """Whether ``target`` lies in the arm's workspace from the base pose of ``state`` (ineq. 6).

    Args:
        robot: The robot.
        state: Its base pose is used (the arm joints are not).
        target: World point, shape (2,) for a planar check (distances in x, y, as in the
            paper) or (3,).

    Returns:
        True when inner radius <= |target - M| <= outer radius (see :func:`arm_reach`).
    """
    point = _target(target)
    mount = mount_position(robot, state)
    delta = point - mount[: point.shape[0]]
    distance = float(np.linalg.norm(delta))
    inner, outer = arm_reach(robot)
    return inner - 1e-12 <= distance <= outer + 1e-12


def base_pose_for(robot: WMM, ee_target: npt.ArrayLike, phi: float, q: npt.ArrayLike) -> State:
    """Inverse posture: the base position that puts the end effector on ``ee_target``.

    With the heading ``phi`` and the arm joints ``q`` fixed, the end effector's offset from the
    base is fixed in the base frame, so the base position is the target minus that offset turned
    by phi (for the paper's robot, x_R = x_E - D cos phi - L1 cos(phi + theta_1) - L2 cos(phi +
    theta_1 + theta_2), and likewise for y).

    Args:
        robot: The robot.
        ee_target: World position, shape (2,) (x, y) or (3,) (x, y, z) [m].
        phi: Base heading [rad].
        q: Arm joint positions, shape (n_arm,).

    Returns:
        The state (x, y, phi, q).

    Raises:
        UnreachableTarget: A 3-D target at a height the end effector does not have with ``q``
            (the base cannot change the height).
        InvalidState: Non-finite or wrongly sized inputs.
    """
    point = _target(ee_target)
    at_origin = State(0.0, 0.0, phi, np.asarray(q, dtype=float))
    offset = ee_position(robot, at_origin)
    if point.shape[0] == 3 and abs(point[2] - offset[2]) > HEIGHT_TOLERANCE:
        raise UnreachableTarget(
            f"ee_target height {point[2]:.6g} m: with these arm joints the end effector is at "
            f"{offset[2]:.6g} m, and the base cannot change it"
        )
    return at_origin.replace(x=point[0] - offset[0], y=point[1] - offset[1])


def _target(target: npt.ArrayLike) -> np.ndarray:
    try:
        point = np.asarray(target, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameter("ee_target", f"expected 2 or 3 numbers, got {target!r}") from None
    if point.shape[0] not in (2, 3):
        raise InvalidParameter("ee_target", f"expected 2 or 3 numbers, got {point.shape[0]}")
    if not np.all(np.isfinite(point)):
        raise InvalidParameter("ee_target", f"must be finite, got {point}")
    return point


def arm_points(robot: WMM, state: State) -> np.ndarray:
    """World positions of the base origin, each arm joint and the end effector, for drawing.

    Returns:
        Shape (n_arm + 2, 3) [m].
    """
    config = robot.configuration(state)
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, config)
    points = [np.array([state.x, state.y, 0.0])]
    points += [data.oMi[model.getJointId(n)].translation.copy() for n in robot.arm_joints]
    points.append(pin.updateFramePlacement(model, data, robot.ee_frame_id).translation.copy())
    return np.array(points)


class FrameState(NamedTuple):
    """What one Pinocchio pass gives a controller about the end effector (arrays read-only).

    Attributes:
        position: End-effector position in the world frame, shape (3,) [m].
        rotation: ``ee_to_world``, shape (3, 3).
        jacobian: The nonholonomic Jacobian (6, 2 + n_arm), as :func:`ee_jacobian`.
    """

    position: np.ndarray
    rotation: np.ndarray
    jacobian: np.ndarray


_LOCAL_WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED
_new_tuple = tuple.__new__


def ee_frame_state(robot: WMM, state: State) -> FrameState:
    """End-effector placement and nonholonomic Jacobian from one Pinocchio call.

    ``pin.computeFrameJacobian`` runs the forward kinematics of the end effector's support and
    updates its placement, so a controller needs nothing else per step. The result for the last
    ``state`` object is kept: a coordinator and the trackers it drives, asking about the same
    (immutable) state, share one pass, and so does a :func:`joint_pass` made for it before.

    Returns:
        The :class:`FrameState`; its arrays are read-only and are not reused.
    """
    cached = robot._frame_cache
    if cached is not None and cached[0] is state:
        return cached[1]
    model, data, frame = robot.model, robot.data, robot.ee_frame_id
    jac = pin.computeFrameJacobian(
        model, data, robot.scratch_configuration(state), frame, _LOCAL_WORLD_ALIGNED
    )
    return _keep_frame_state(robot, state, jac)


def joint_pass(robot: WMM, state: State) -> None:
    """Every joint's placement and Jacobian at ``state`` in ``robot.data``, in one pass.

    ``pin.computeJointJacobians`` is what a collision model places its geometry from and its
    distance rows read; the end effector's Jacobian is read off it (``pin.getFrameJacobian``,
    no second pass) and kept, so that :func:`ee_frame_state` of the same ``state`` costs nothing.
    """
    model, data, frame = robot.model, robot.data, robot.ee_frame_id
    pin.computeJointJacobians(model, data, robot.scratch_configuration(state))
    _keep_frame_state(robot, state, pin.getFrameJacobian(model, data, frame, _LOCAL_WORLD_ALIGNED))


def _keep_frame_state(robot: WMM, state: State, jac: np.ndarray) -> FrameState:
    """The :class:`FrameState` of the pass just made (``jac``, the frame's), kept for ``state``."""
    # the placement that pass updated, computed again (the same product): cheaper than
    # reading data.oMf; one conversion for both parts
    pose = pin.updateFramePlacement(robot.model, robot.data, robot.ee_frame_id).homogeneous
    pose.setflags(write=False)  # (cheaper than through .flags)
    columns = jac.take(robot.nonholonomic_columns, axis=1)  # drop the base's lateral velocity
    columns.setflags(write=False)
    result = _new_tuple(FrameState, (pose[:3, 3], pose[:3, :3], columns))  # no Python __new__
    robot._frame_cache = (state, result)
    return result
