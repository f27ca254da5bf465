"""A MuJoCo world: a floor, one or more robots, and optionally a carried object held by grasps.

:class:`World` compiles the robots' specs (:mod:`wmm_pin.physics.model`, each under the prefix
``r<i>/``) onto a floor plane, with MuJoCo's ``discrete`` integrator (its constraint forces are
computed against the same inertia that performs the velocity update, so a wheel's velocity servo
and its floor contact agree: with ``implicitfast`` the base runs ahead of its wheels while it
accelerates) and elliptic friction cones. An object (:class:`ObjectSpec`) is a free box with the
given mass and inertia, touching the scene's obstacles only; each grasp is a ``connect`` equality
(a ball joint) between a robot's end-effector site and a site of the object, and its force is read
from MuJoCo's constraint forces. In a world of several robots, the robots touch each other (every
shape a robot has in MuJoCo, its arm's when it has them), never themselves. The world knows no
robot type: it reads and writes arrays by index.

The collision bits are :mod:`wmm_pin.physics.collision_bits`'.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from wmm_pin.errors import InvalidParameter, PhysicsModelError
from wmm_pin.physics.collision_bits import (
    OBJECT_CONTYPE,
    OBSTACLE_CONAFFINITY,
    touch_other_robots,
)
from wmm_pin.physics.model import FLOOR_PRIORITY, RobotParts, configure
from wmm_pin.physics.options import PhysicsOptions
from wmm_pin.physics.warnings_log import logged_warnings, quietly
from wmm_pin.scene import Obstacle, Scene

logger = logging.getLogger(__name__)

#: MuJoCo's type of an equality constraint row, as a plain int (for comparing arrays fast).
_EQUALITY = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
_BAD_ACCELERATION = int(mujoco.mjtWarning.mjWARN_BADQACC)


@dataclass(frozen=True)
class ObjectSpec:
    """A carried rigid object and its grasps.

    Attributes:
        size: Extent along its x, y, z axes [m] (a box centred on its origin, its centre of
            mass).
        mass: Its mass [kg].
        inertia: Principal moments of inertia about its x, y, z axes [kg m^2].
        grasps: (robot index, grasp position in the object frame [m]) of each held grasp.
    """

    size: tuple[float, float, float]
    mass: float
    inertia: tuple[float, float, float]
    grasps: tuple[tuple[int, tuple[float, float, float]], ...]


class _Indices:
    """Where one robot's numbers are in MuJoCo's arrays."""

    def __init__(self, model: mujoco.MjModel, prefix: str, parts: RobotParts) -> None:
        self.body = model.body(prefix + parts.root).id
        root = model.joint(prefix + "root")
        self.free_q, self.free_v = int(root.qposadr[0]), int(root.dofadr[0])
        wheels = [model.joint(prefix + name) for name in parts.wheel_joints]
        self.wheel_q = np.array([int(j.qposadr[0]) for j in wheels])
        self.wheel_v = np.array([int(j.dofadr[0]) for j in wheels])
        arm = [model.joint(prefix + name) for name in parts.arm_joints]
        self.arm_q = np.array([int(j.qposadr[0]) for j in arm], dtype=int)
        self.arm_v = np.array([int(j.dofadr[0]) for j in arm], dtype=int)
        ids = [model.actuator(prefix + f"{n}_servo").id for n in parts.wheel_joints]
        self.wheel_actuators = np.array(ids, dtype=int)
        ids += [model.actuator(prefix + f"{n}_servo").id for n in parts.arm_joints]
        first = int(model.actuator_ctrladr[ids[0]])
        #: The robot's ctrl entries, one slice: (position, velocity, feed-forward) setpoints of
        #: its left and right wheel servos, then of each arm servo.
        self.ctrl = slice(first, first + 3 * len(ids))
        expected = [first + 3 * k for k in range(len(ids))]
        if [int(model.actuator_ctrladr[i]) for i in ids] != expected:
            raise PhysicsModelError("the robot's servos are not laid out as the plant expects")
        self.ee_site = model.site(prefix + parts.ee_site).id
        #: qpos entries of (x, y, quaternion, left and right wheel angles, arm joints).
        self.positions = np.concatenate(
            [np.arange(self.free_q, self.free_q + 2), np.arange(self.free_q + 3, self.free_q + 7),
             self.wheel_q, self.arm_q]
        ).astype(int)  # fmt: skip


class World:
    """Robots (and an object) on a floor, compiled once (see the module docstring).

    Args:
        specs: Each robot's spec and parts, from :func:`~wmm_pin.physics.model.robot_spec`.
        physics: The physics options (step, friction, contacts).
        carried: The carried object, if any.
        scene: Static obstacles, fixed to the floor: the wheels, casters and chassis touch them
            as they touch the floor, and so do the arms' shapes when the specs have them
            (``robot_spec(..., arm_shapes=True)``) and the object.

    With several robots, each spec is changed in place before it is attached: its shapes get
    the collision bits that make them touch the other robots' and not their own.
    """

    def __init__(
        self,
        specs: Sequence[tuple[mujoco.MjSpec, RobotParts]],
        physics: PhysicsOptions,
        carried: ObjectSpec | None = None,
        scene: Scene | None = None,
    ) -> None:
        """Build and compile the world."""
        world = mujoco.MjSpec()
        configure(world)
        world.modelname = "wmm_world"
        option = world.option
        option.timestep = physics.timestep
        option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
        option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        world.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
            friction=[physics.friction, 0.005, 1e-4], priority=FLOOR_PRIORITY, contype=1,
            conaffinity=2, solref=[physics.contact_time_constant, 1.0],
        )  # fmt: skip
        if scene is not None and not isinstance(scene, Scene):
            raise InvalidParameter("scene", f"expected a Scene, got {type(scene).__name__}")
        obstacles = scene.obstacles if scene is not None else ()
        for i, obstacle in enumerate(obstacles):
            _add_obstacle(world, i, obstacle, physics)
        self.obstacles = len(obstacles)
        self._obstacle_names = [o.name or f"obstacle {i}" for i, o in enumerate(obstacles)]
        self.parts = [parts for _, parts in specs]
        for i, (spec, _) in enumerate(specs):
            if len(specs) > 1:
                touch_other_robots(spec, i, len(specs))
            world.attach(spec, frame=world.worldbody.add_frame(), prefix=f"r{i}/")
        if carried is not None:
            _add_object(world, carried, self.parts, physics)
        try:
            with logged_warnings():
                self.model = world.compile()
        except ValueError as exc:
            logger.debug("MuJoCo's compiler: %s", exc)
            raise PhysicsModelError("MuJoCo cannot compile the physics model") from None
        self.data = mujoco.MjData(self.model)
        self._warnings = self.data.warning.number  # MuJoCo's counts (a view, kept in place)
        self.robots = [_Indices(self.model, f"r{i}/", p) for i, p in enumerate(self.parts)]
        model = self.model
        #: The obstacle each geom is (-1: none), and the robot whose body tree holds it.
        self._geom_obstacle = np.full(model.ngeom, -1, dtype=int)
        for i in range(self.obstacles):
            self._geom_obstacle[model.geom(f"obstacle{i}").id] = i
        robot_of_root = {r.body: i for i, r in enumerate(self.robots)}
        roots = model.body_rootid[model.geom_bodyid]
        self._geom_robot = np.array([robot_of_root.get(int(b), -1) for b in roots], dtype=int)
        self.carried = carried
        self.timestep = physics.timestep
        if carried is not None:
            model = self.model
            self._object_body = model.body("object").id
            joint = model.joint("object_free")
            self._object_q, self._object_v = int(joint.qposadr[0]), int(joint.dofadr[0])
            count = len(carried.grasps)
            self._grasp_ids = [model.equality(f"grasp{k}").id for k in range(count)]
            self._grasp_sites = [model.site(f"grasp{k}_site").id for k in range(count)]
            #: The grasp index of each equality (-1: not a grasp).
            self._grasp_slots = np.full(model.neq, -1, dtype=int)
            self._grasp_slots[self._grasp_ids] = np.arange(count)
            self._all_held = np.repeat(np.arange(count), 3)  # the slots of every grasp's rows

    # ------------------------------------------------------------------ placing
    def reset(self) -> None:
        """Every position, velocity, force and solver warm start back to the compiled model's."""
        mujoco.mj_resetData(self.model, self.data)

    def place_robot(self, index: int, pose: tuple[float, float, float], q: np.ndarray) -> None:
        """Put robot ``index``'s base frame at (x, y, phi) [m, rad] with its arm at ``q``, at rest.

        The free joint moves the root body, which sits at ``root_offset`` in the base frame (on
        the floor under the wheel axle). Wheel angles start at 0; call :meth:`forward` after.
        """
        ids, d = self.robots[index], self.data
        x, y, phi = pose
        ox, oy, oz = self.parts[index].root_offset
        c, s = math.cos(phi), math.sin(phi)
        d.qpos[ids.free_q : ids.free_q + 7] = (
            x + c * ox - s * oy,
            y + s * ox + c * oy,
            oz,
            math.cos(phi / 2),
            0.0,
            0.0,
            math.sin(phi / 2),
        )
        d.qvel[ids.free_v : ids.free_v + 6] = 0.0
        d.qpos[ids.wheel_q] = 0.0
        d.qvel[ids.wheel_v] = 0.0
        d.qpos[ids.arm_q] = q
        d.qvel[ids.arm_v] = 0.0

    def place_object(self, pose: tuple[float, float, float, float]) -> None:
        """Put the object at (x, y, z, psi) [m, rad], at rest; call :meth:`forward` after."""
        x, y, z, psi = pose
        d, q = self.data, self._object_q
        d.qpos[q : q + 7] = (x, y, z, math.cos(psi / 2), 0.0, 0.0, math.sin(psi / 2))
        d.qvel[self._object_v : self._object_v + 6] = 0.0

    def forward(self) -> None:
        """Recompute everything derived from the positions (after placing)."""
        quietly(mujoco.mj_forward, self.model, self.data)

    def kinematics(self) -> None:
        """Recompute the bodies' and sites' poses from the positions now.

        After a step, MuJoCo's poses are those at the start of the step; this brings them to
        its end (without touching the simulation).
        """
        mujoco.mj_kinematics(self.model, self.data)

    # ------------------------------------------------------------------ commanding
    def controls(self, index: int) -> np.ndarray:
        """Robot ``index``'s servo setpoints: a view of MuJoCo's ``ctrl``, shape (2 + n_arm, 3).

        Rows: its left wheel, right wheel and arm joints; columns: (position, velocity,
        feed-forward) setpoints. Writing to the view sets the servos (MuJoCo's arrays stay in
        place for the life of the world, a reset included).
        """
        ctrl = self.data.ctrl[self.robots[index].ctrl]
        return ctrl.reshape(-1, 3)

    def advance(self, steps: int) -> None:
        """Take ``steps`` physics steps (MuJoCo's warnings go to the log, not to the terminal).

        Raises:
            PhysicsModelError: The simulation became unstable: MuJoCo met a huge or non-finite
                acceleration and put every body back where the compiled model has it, which a
                run must not carry on from.
        """
        quietly(mujoco.mj_step, self.model, self.data, steps)
        if self._warnings[_BAD_ACCELERATION]:
            raise PhysicsModelError(
                "the physics simulation became unstable (a huge or non-finite acceleration)"
            )

    # ------------------------------------------------------------------ reading
    def base_pose(self, index: int) -> tuple[float, float, float, float]:
        """Robot ``index``'s base position (x, y, z) [m] and heading (yaw) [rad]."""
        d, body = self.data, self.robots[index].body
        x, y, z = d.xpos[body]
        w, qx, qy, qz = d.xquat[body]
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return float(x), float(y), float(z), yaw

    def tilt(self, index: int) -> float:
        """Angle between robot ``index``'s base z axis and the vertical [rad]."""
        zz = float(self.data.xmat[self.robots[index].body][8])
        return math.acos(max(-1.0, min(1.0, zz)))

    def arm_positions(self, index: int) -> np.ndarray:
        """Robot ``index``'s arm joint positions (a copy) [rad or m]."""
        return self.data.qpos[self.robots[index].arm_q]

    def wheel_angles(self, index: int) -> np.ndarray:
        """Robot ``index``'s (left, right) wheel joint angles (a copy) [rad]."""
        return self.data.qpos[self.robots[index].wheel_q]

    def ee_position(self, index: int) -> np.ndarray:
        """World position of robot ``index``'s end-effector site (a copy) [m]."""
        return self.data.site_xpos[self.robots[index].ee_site].copy()

    def object_pose(self) -> tuple[float, float, float, float]:
        """The object's position (x, y, z) [m] and heading (yaw) [rad]."""
        d, body = self.data, self._object_body
        x, y, z = d.xpos[body]
        w, qx, qy, qz = d.xquat[body]
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return float(x), float(y), float(z), yaw

    def grasp_points(self) -> np.ndarray:
        """World positions of the object's grasp sites, shape (n, 3) [m] (a copy)."""
        return self.data.site_xpos[self._grasp_sites].copy()

    def grasp_forces(self) -> np.ndarray:
        """The force of each grasp on the object, shape (n, 3), world frame [N].

        A connect equality's three constraint forces are the world-frame force on its first
        site (the object's); they are gathered from MuJoCo's constraint rows.
        """
        d = self.data
        rows = np.flatnonzero(d.efc_type == _EQUALITY)  # an int: an enum compares element-wise
        slots = self._grasp_slots[d.efc_id[rows]]  # the grasp of each row, -1 for none
        held = self._all_held
        if slots.shape == held.shape and (slots == held).all():  # each grasp's x, y, z rows
            return d.efc_force[rows].reshape(-1, 3)
        forces = np.zeros((len(self._grasp_ids), 3))
        for k in range(forces.shape[0]):  # some grasp is not active: the rows of the others
            mine = rows[slots == k]
            if mine.size == 3:
                forces[k] = d.efc_force[mine]
        return forces

    def contact_with(self, index: int, depth: float = 0.0) -> tuple[str, float] | None:
        """The deepest obstacle (``'name'``) or robot (``robot j``) robot ``index`` touches now.

        With its depth, if deeper than ``depth`` [m] (``None``: none; the last step's contacts).
        """
        data, deepest = self.data, None
        for k in range(data.ncon):
            contact = data.contact[k]
            g1, g2 = contact.geom1, contact.geom2
            first, second = self._geom_robot[g1], self._geom_robot[g2]
            if index not in (first, second) or -contact.dist <= depth:
                continue
            other = second if first == index else first
            obstacle = max(self._geom_obstacle[g1], self._geom_obstacle[g2])
            if obstacle >= 0:
                label = repr(self._obstacle_names[obstacle])
            elif other >= 0 and other != index:
                label = f"robot {other}"
            else:
                continue  # the floor
            if deepest is None or -contact.dist > deepest[1]:
                deepest = (label, float(-contact.dist))
        return deepest

    def describe(self) -> dict:
        """The model's size, JSON-serialisable."""
        m = self.model
        return {"nbody": int(m.nbody), "nq": int(m.nq), "nv": int(m.nv), "nu": int(m.nu),
                "obstacles": self.obstacles}  # fmt: skip


def _add_obstacle(
    world: mujoco.MjSpec, index: int, obstacle: Obstacle, physics: PhysicsOptions
) -> None:
    """A static box or upright cylinder, touched as the floor is (its masks and stiffness)."""
    yaw = 0.5 * obstacle.yaw
    if obstacle.shape == "box":
        kind, size = mujoco.mjtGeom.mjGEOM_BOX, [0.5 * v for v in obstacle.size]
    else:
        radius, height = obstacle.size
        kind, size = mujoco.mjtGeom.mjGEOM_CYLINDER, [radius, 0.5 * height, 0.0]
    world.worldbody.add_geom(
        name=f"obstacle{index}", type=kind, size=size, pos=list(obstacle.position),
        quat=[math.cos(yaw), 0.0, 0.0, math.sin(yaw)], friction=[physics.friction, 0.005, 1e-4],
        priority=FLOOR_PRIORITY, contype=1, conaffinity=OBSTACLE_CONAFFINITY,
        solref=[physics.contact_time_constant, 1.0],
    )  # fmt: skip


def _add_object(
    world: mujoco.MjSpec, carried: ObjectSpec, parts: Sequence[RobotParts], physics: PhysicsOptions
) -> None:
    """The free object, its grasp sites and one connect equality per grasp."""
    body = world.worldbody.add_body(name="object")
    body.add_freejoint(name="object_free")
    body.mass = carried.mass
    body.inertia = list(carried.inertia)
    body.explicitinertial = True
    half = [max(0.5 * v, 1e-3) for v in carried.size]
    body.add_geom(
        name="object_shape",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        contype=OBJECT_CONTYPE,
        conaffinity=0,
        mass=0.0,
    )  # fmt: skip  (an obstacle's priority gives their contacts its friction and stiffness)
    for k, (robot, position) in enumerate(carried.grasps):
        body.add_site(name=f"grasp{k}_site", pos=list(position))
        world.add_equality(
            name=f"grasp{k}", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_SITE,
            name1=f"grasp{k}_site", name2=f"r{robot}/{parts[robot].ee_site}",
            solref=[physics.grasp_time_constant, 1.0],
        )  # fmt: skip
