"""One robot's MuJoCo model, built from the URDF the robot was loaded from (its ``info.xml``).

MuJoCo parses the URDF (parsing opens no file); the model is then edited before it is compiled:

- **Joints.** The root link gets a free joint (the base floats on the floor). The wheels and the
  arm joints stay; every joint the robot locks (fingers, casters' swivels, a torso) is removed
  and its child link welded at the locked value, as in the robot's reduced Pinocchio model.
- **Collisions.** The wheels, the casters and the base link's primitive collision shapes (a
  chassis box) touch the floor and the obstacles. A wheel collides as a sphere of the wheel
  radius (or the URDF's cylinder, :attr:`PhysicsOptions.wheel_shape`), a caster as a frictionless
  shape that reaches the floor and no lower (:mod:`wmm_pin.physics.support`). Every other shape,
  every mesh, texture and material is deleted before compiling, so MuJoCo opens no file a robot
  description names; in a world with obstacles or several robots the arm links get their shapes
  back from the robot's collision model (:mod:`wmm_pin.physics.arm_shapes`), touching the
  obstacles and the other robots (:mod:`wmm_pin.physics.collision_bits`).
- **Inertias** are the URDF's ``<inertial>`` elements only (never computed from shapes). A link
  without one has no mass; MuJoCo needs a positive mass and inertia on a moving link, so every
  link is raised to at least :data:`MIN_MASS` and :data:`MIN_INERTIA` (MuJoCo's ``boundmass``,
  ``boundinertia``), and inertias that break the triangle inequality are balanced. A link fixed
  to the base with its centre of mass below the floor (Stretch's 100 kg ``link_ground``, a
  ground plate) is no part of a robot that stands on it: its mass is left out, with a warning.
- **Actuators.** Each wheel has a PI velocity servo (MuJoCo's ``pid`` actuator on the
  integrated speed setpoint and the speed) limited to its torque limit; each arm joint a servo
  (position, velocity and a gravity feed-forward torque) limited to its URDF effort. Gains come
  from bandwidths (:class:`PhysicsOptions`) and the robot's mass and inertia.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from wmm_pin.errors import PhysicsModelError
from wmm_pin.physics import support
from wmm_pin.physics.arm_shapes import add_arm_shapes
from wmm_pin.physics.collision_bits import ROBOT_CONAFFINITY, ROBOT_CONTYPE
from wmm_pin.physics.options import PhysicsOptions
from wmm_pin.physics.warnings_log import logged_warnings
from wmm_pin.robot import WMM

logger = logging.getLogger(__name__)

#: Lower bounds of every link's mass [kg] and principal inertia [kg m^2] in the physics model.
MIN_MASS, MIN_INERTIA = 1e-3, 1e-6
#: Contact priorities: the floor's friction decides a wheel contact, a caster's (none) its own.
FLOOR_PRIORITY, CASTER_PRIORITY = 1, 2
#: pid actuator inputs: position, velocity and feed-forward setpoints.
PID_POS, PID_VEL, PID_FF = 1, 2, 4
#: The inputs of every servo (wheels and arm), in this order in MuJoCo's ``ctrl``.
SERVO_INPUTS = PID_POS | PID_VEL | PID_FF
_PRIMITIVES = (
    mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX,
)  # fmt: skip


@dataclass(frozen=True)
class RobotParts:
    """The names and gains of one robot's model (names before a world's prefix).

    Attributes:
        root: The free-floating base body.
        wheel_joints: (left, right) wheel joints.
        arm_joints: The arm joints, base side first.
        ee_site: The site at the end-effector frame.
        wheel_kp: Gain of the wheel servos on the integrated speed setpoint [N m/rad].
        wheel_kv: Gain of the wheel servos on the speed setpoint [N m s/rad].
        wheel_effort: (left, right) wheel torque limits [N m] (``inf``: none).
        arm_kp: Position gain of each arm servo [N m/rad or N/m].
        arm_kv: Velocity gain of each arm servo [N m s/rad or N s/m].
        arm_effort: Effort limit of each arm servo [N m or N] (``inf``: none).
        casters: How many casters the model has, and where they come from.
        arm_servo: ``"position"`` or ``"velocity"`` (:attr:`PhysicsOptions.arm_servo`).
        gravity_compensation: Whether the arm servos add the arm's gravity torques.
        root_offset: The root body's origin in the base frame (``WMM.root_to_base``), (x, y, z)
            [m]: the free joint moves the root body, the plant reads and places the base frame.
    """

    root: str
    wheel_joints: tuple[str, str]
    arm_joints: tuple[str, ...]
    ee_site: str
    wheel_kp: float
    wheel_kv: float
    wheel_effort: tuple[float, float]
    arm_kp: tuple[float, ...]
    arm_kv: tuple[float, ...]
    arm_effort: tuple[float, ...]
    casters: str
    arm_servo: str
    gravity_compensation: bool
    root_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def describe(self) -> dict:
        """Gains, limits and casters, JSON-serialisable."""
        return {
            "wheel_kp": self.wheel_kp,
            "wheel_kv": self.wheel_kv,
            "wheel_effort_nm": list(self.wheel_effort),
            "arm_kp": list(self.arm_kp),
            "arm_kv": list(self.arm_kv),
            "arm_effort": list(self.arm_effort),
            "casters": self.casters,
        }


def configure(spec: mujoco.MjSpec) -> None:
    """The compiler settings every spec of a physics model gets (see the module docstring)."""
    compiler = spec.compiler
    compiler.fusestatic = False  # keep the base, mount and end-effector links as bodies
    compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    compiler.boundmass = MIN_MASS
    compiler.boundinertia = MIN_INERTIA
    compiler.balanceinertia = True


def robot_spec(
    robot: WMM, physics: PhysicsOptions, arm_shapes: bool = False
) -> tuple[mujoco.MjSpec, RobotParts]:
    """The edited (not yet compiled) spec of ``robot`` and the names and gains in it.

    ``arm_shapes``: give the arm links their collision shapes, which touch obstacles only
    (:mod:`wmm_pin.physics.arm_shapes`; for a world with obstacles).

    Raises:
        PhysicsModelError: MuJoCo cannot read the URDF, or the robot has nothing but its wheels
            to stand on.
        InvalidURDF: ``arm_shapes`` and the robot's collision geometry cannot be loaded.
    """
    try:
        with logged_warnings():
            spec = mujoco.MjSpec.from_string(robot.info.xml)
    except ValueError as exc:
        logger.debug("MuJoCo's URDF parser: %s", exc)
        raise PhysicsModelError(f"{robot.source}: MuJoCo cannot read the URDF") from None
    configure(spec)
    for mesh in list(spec.meshes) + list(spec.textures) + list(spec.materials):
        spec.delete(mesh)
    wheels = support.drive_pair(robot)  # a skid-steer side's other wheels: tied to its first
    kept = {wheel.joint for wheel in robot.wheels} | set(robot.arm_joints)
    _weld_locked(spec, robot, kept)
    placements = support.neutral_placements(robot)
    _drop_mass_below_floor(spec, robot, placements)
    casters = _collisions(spec, robot, physics, placements)
    if arm_shapes:
        add_arm_shapes(spec, robot)
    for joint, drive, ratio in support.wheel_ties(robot):
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_JOINT, name1=joint, name2=drive, data=[0.0, ratio] + [0.0] * 10,
            solref=[physics.contact_time_constant, 1.0],
        )  # fmt: skip
    root = spec.body(robot.info.root)
    root.add_freejoint(name="root")
    ee_body = (
        robot.ee_frame if spec.body(robot.ee_frame) else robot.info.joints[robot.ee_frame].child
    )
    spec.body(ee_body).add_site(name="ee_site")
    inertia = support.mass_matrix(robot)
    wheel_kp, wheel_kv, wheel_effort = _wheel_actuators(spec, robot, physics, inertia)
    kp, kv, effort = _arm_actuators(spec, robot, physics, inertia)
    parts = RobotParts(
        root=robot.info.root, wheel_joints=wheels, arm_joints=tuple(robot.arm_joints),
        ee_site="ee_site", wheel_kp=wheel_kp, wheel_kv=wheel_kv, wheel_effort=wheel_effort,
        arm_kp=kp, arm_kv=kv, arm_effort=effort, casters=casters, arm_servo=physics.arm_servo,
        gravity_compensation=physics.gravity_compensation,
        root_offset=tuple(robot.root_to_base[:3, 3].tolist()),
    )  # fmt: skip
    return spec, parts


def _weld_locked(spec: mujoco.MjSpec, robot: WMM, kept: set[str]) -> None:
    """Remove every joint not in ``kept``, its child welded at the robot's locked value."""
    removed = set()
    for joint in list(spec.joints):
        if joint.name in kept:
            continue
        value = float(robot.locked.get(joint.name, 0.0))
        body = joint.parent
        axis = np.array(joint.axis, dtype=float)
        axis /= max(float(np.linalg.norm(axis)), 1e-12)
        flat = np.zeros(9)
        mujoco.mju_quat2Mat(flat, np.array(body.quat, dtype=float))
        rotation = flat.reshape(3, 3)
        if joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
            body.pos = np.array(body.pos) + rotation @ (axis * value)
        elif joint.type == mujoco.mjtJoint.mjJNT_HINGE:
            turn = np.zeros(4)
            mujoco.mju_axisAngle2Quat(turn, axis, value)
            quat = np.zeros(4)
            mujoco.mju_mulQuat(quat, np.array(body.quat, dtype=float), turn)
            pivot = np.array(joint.pos, dtype=float)
            turned = np.zeros(3)
            mujoco.mju_rotVecQuat(turned, pivot, turn)
            body.pos = np.array(body.pos) + rotation @ (pivot - turned)
            body.quat = quat
        removed.add(joint.name)
        spec.delete(joint)
    for equality in list(spec.equalities):  # mimic joints of the removed ones
        if {equality.name1, equality.name2} & removed:
            spec.delete(equality)


def _collisions(
    spec: mujoco.MjSpec, robot: WMM, physics: PhysicsOptions, placements: dict[str, pin.SE3]
) -> str:
    """Keep the wheels', casters' and chassis' shapes (see the module docstring); describe them."""
    wheel_bodies = {robot.info.joints[w.joint].child: w.joint for w in robot.wheels}
    stands_on = support.support_of(robot, physics.casters)
    casters = set(stands_on.links)
    root = robot.info.root
    for geom in list(spec.geoms):
        body = geom.parent.name
        if body in wheel_bodies:
            if physics.wheel_shape == "sphere" or geom.type != mujoco.mjtGeom.mjGEOM_CYLINDER:
                spec.delete(geom)
            else:
                _robot_geom(geom)
        elif body in casters:
            if geom.type == mujoco.mjtGeom.mjGEOM_MESH or not _on_the_floor(geom, placements[body]):
                spec.delete(geom)
            else:
                _caster_geom(geom, physics)
        elif body == root and geom.type in _PRIMITIVES:
            _robot_geom(geom)
        else:
            spec.delete(geom)
    radius = robot.base.wheel_radius
    for body_name in wheel_bodies:
        body = spec.body(body_name)
        if not list(body.geoms):
            geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0.0, 0.0])
            _robot_geom(geom)
    for name in casters:  # a caster link whose shapes were meshes: a sphere on its centre
        body = spec.body(name)
        if not list(body.geoms):
            height = float(placements[name].translation[2])
            geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[height, 0.0, 0.0])
            _caster_geom(geom, physics)
    if casters:
        return f"{len(casters)} caster links of the URDF, frictionless"
    added = stands_on.spheres
    if stands_on.skid_wheels:
        return f"none: {stands_on.skid_wheels} wheels, skid steer"
    if not added:
        raise PhysicsModelError(
            f"{robot.source}: no caster to stand on (no link named 'caster' with collision "
            "geometry, no sphere on the base touching the ground): give physics.casters"
        )
    base = spec.body(root)
    for caster in added:
        geom = base.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[caster.radius, 0.0, 0.0],
            pos=[caster.x, caster.y, caster.z],
        )  # fmt: skip
        _caster_geom(geom, physics)
    origin = "given" if stands_on.given else "drawn on the base or the paper's"
    return f"{len(added)} frictionless caster spheres added ({origin})"


def _robot_geom(geom: mujoco.MjsGeom) -> None:
    geom.contype, geom.conaffinity, geom.condim = ROBOT_CONTYPE, ROBOT_CONAFFINITY, 3


def _caster_geom(geom: mujoco.MjsGeom, physics: PhysicsOptions) -> None:
    """Frictionless, and (its priority decides its contacts) the floor's contact stiffness."""
    _robot_geom(geom)
    geom.condim = 1
    geom.priority = CASTER_PRIORITY
    geom.friction = [0.0, 0.0, 0.0]
    geom.solref = [physics.contact_time_constant, 1.0]


def _on_the_floor(geom: mujoco.MjsGeom, link: pin.SE3) -> bool:
    """Make a caster sphere reach the floor and no lower; False when it is all below it."""
    if geom.type != mujoco.mjtGeom.mjGEOM_SPHERE:
        return True
    radius = support.floor_radius(float(link.act(np.array(geom.pos))[2]), float(geom.size[0]))
    if radius is not None:
        geom.size = [radius, 0.0, 0.0]  # (logged at debug level by support.floor_radius)
    return radius is not None


def _drop_mass_below_floor(spec: mujoco.MjSpec, robot: WMM, links: dict[str, pin.SE3]) -> None:
    """Leave out the mass of each link fixed to the base with its centre of mass below the floor."""
    children: dict[str, list[str]] = {}
    for joint in robot.info.joints.values():
        if joint.type == "fixed":
            children.setdefault(joint.parent, []).append(joint.child)
    carried, stack = set(), [robot.info.root]  # the links the base carries by fixed joints only
    while stack:
        carried.add(link := stack.pop())
        stack.extend(children.get(link, ()))
    for name in sorted((carried - {robot.info.root}) & links.keys()):  # never the base itself
        body = spec.body(name)
        height = float(links[name].act(np.array(body.ipos, dtype=float))[2]) if body else 0.0
        if height < -support.GROUND_TOLERANCE and body.mass > MIN_MASS:  # (more than 1 mm below)
            logger.warning(
                "%s: link %r (%.3g kg) is fixed to the base with its centre of mass %.3f m "
                "below the floor; the physics model leaves its mass out",
                robot.source, name, body.mass, -height,
            )  # fmt: skip
            body.mass = MIN_MASS
            body.fullinertia = [MIN_INERTIA, MIN_INERTIA, MIN_INERTIA, 0.0, 0.0, 0.0]


def _wheel_actuators(
    spec: mujoco.MjSpec, robot: WMM, physics: PhysicsOptions, inertia: np.ndarray
) -> tuple[float, float, tuple[float, float]]:
    """A PI velocity servo on each wheel: a PD on the integrated speed setpoint.

    For the robot's inertia I on a wheel (:func:`~wmm_pin.physics.support.wheel_inertia`) and
    the bandwidth omega:
    kv = I omega, kp = I (omega / 2)^2 (a critically damped speed loop whose integral action
    holds the speed under a steady load, such as turning with the centre of mass ahead of the
    axle).
    """
    moment = support.wheel_inertia(robot, inertia)
    omega = physics.wheel_bandwidth
    kp, kv = moment * (0.5 * omega) ** 2, moment * omega
    efforts = []
    for side in support.sides(robot):
        name, count = side[0].joint, len(side)
        joint = spec.joint(name)
        effort = (physics.wheel_effort or _urdf_effort(joint)) * count  # a side's wheels
        efforts.append(effort)
        actuator = spec.add_actuator(
            name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_pid(kp=kp, kv=kv, ctrlspec=SERVO_INPUTS)
        _limit(joint, actuator, effort)
    return kp, kv, (efforts[0], efforts[1])


def _arm_actuators(
    spec: mujoco.MjSpec, robot: WMM, physics: PhysicsOptions, inertia: np.ndarray
) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """A servo on each arm joint, its gains from the joint's inertia in the ready posture."""
    model = robot.model
    omega, zeta = physics.arm_bandwidth, physics.arm_damping_ratio
    kps, kvs, efforts = [], [], []
    for name in robot.arm_joints:
        index = model.idx_vs[model.getJointId(name)]
        moment = float(inertia[index, index]) + physics.arm_armature
        joint = spec.joint(name)
        joint.armature = physics.arm_armature
        effort = _urdf_effort(joint) * physics.arm_effort_scale
        actuator = spec.add_actuator(
            name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        if physics.arm_servo == "position":
            kp, kv = moment * omega**2, 2.0 * zeta * moment * omega
        else:  # no position term: the position setpoint is there, with no gain
            kp, kv = 0.0, moment * omega
        actuator.set_to_pid(kp=kp, kv=kv, ctrlspec=SERVO_INPUTS)
        _limit(joint, actuator, effort)
        kps.append(kp)
        kvs.append(kv)
        efforts.append(effort)
    return tuple(kps), tuple(kvs), tuple(efforts)


def _urdf_effort(joint: mujoco.MjsJoint) -> float:
    """The URDF ``<limit effort>`` of a joint (MuJoCo's actuator force range), ``inf`` if none."""
    effort = float(joint.actfrcrange[1])
    return effort if effort > 0 else math.inf


def _limit(joint: mujoco.MjsJoint, actuator: mujoco.MjsActuator, effort: float) -> None:
    """Clamp the actuator, and the total on the joint, to ``effort`` (unless it is ``inf``)."""
    if math.isinf(effort):
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        return
    actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    actuator.forcerange = [-effort, effort]
    joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
    joint.actfrcrange = [-effort, effort]
