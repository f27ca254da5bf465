"""The arm's collision shapes in a robot's MuJoCo model: the obstacles and other robots meet them.

:mod:`wmm_pin.physics.model` keeps the shapes a robot stands and drives on (wheels, casters, a
chassis) and deletes the rest, meshes included, so MuJoCo opens no file. In a world with
obstacles the arm should not pass through them: :func:`add_arm_shapes` gives each arm link the
shapes of the robot's collision model (:class:`~wmm_pin.collision_model.CollisionModel`: the
URDF's ``<collision>`` elements, each mesh as its convex hull, read through the confined
loader), as MuJoCo geoms in the link's body: boxes, spheres, cylinders and capsules as such, a
hull as a mesh of its vertices (given inline, no file). Their collision bits make them touch the
obstacles and, in a world of several robots, the other robots: not the floor, not the robot itself
(:mod:`wmm_pin.physics.collision_bits`).
"""

from __future__ import annotations

import coal
import mujoco
import numpy as np
import pinocchio as pin

from wmm_pin.collision_model import CollisionModel
from wmm_pin.physics.collision_bits import ARM_CONTYPE
from wmm_pin.robot import WMM

#: A hull smaller than this along every axis [m] is left out: MuJoCo refuses to compile a mesh
#: of too small a volume (1e-15 m^3) or surface, and no obstacle is met by such a speck.
MIN_HULL_EXTENT = 1e-4


def add_arm_shapes(spec: mujoco.MjSpec, robot: WMM) -> int:
    """Add the shapes of every arm link to ``spec`` (see the module docstring); how many.

    A shape on an arm joint is placed in the body of the joint's child link, whose frame is
    the joint's frame in Pinocchio (the placement Pinocchio gives the shape). The base's own
    shapes are left as :mod:`~wmm_pin.physics.model` made them.
    """
    model = CollisionModel(robot)
    bodies = {
        robot.model.getJointId(name): robot.info.joints[name].child for name in robot.arm_joints
    }
    added = 0
    for obj in model.geometry.geometryObjects:
        body_name = bodies.get(obj.parentJoint)
        if body_name is None:
            continue
        geom = spec.body(body_name).add_geom(name=f"arm_shape_{added}")
        if not _shape(spec, geom, obj.geometry, f"arm_hull_{added}"):
            spec.delete(geom)
            continue
        placement: pin.SE3 = obj.placement
        geom.pos = placement.translation.tolist()
        geom.quat = pin.Quaternion(placement.rotation).coeffs()[[3, 0, 1, 2]].tolist()
        geom.contype, geom.conaffinity, geom.condim = ARM_CONTYPE, 0, 3
        geom.mass = 0.0  # (inertias come from the URDF only)
        added += 1
    return added


def _shape(spec: mujoco.MjSpec, geom: mujoco.MjsGeom, shape: object, mesh: str) -> bool:
    """Give ``geom`` coal's ``shape``; False for one MuJoCo has no equal of.

    Those are a mesh without a hull (flat, or under four points), a hull under
    :data:`MIN_HULL_EXTENT` along every axis, a primitive with a size of zero (a flat box, a
    point: MuJoCo refuses a size under ``mjMINVAL``), a cone...
    """
    if isinstance(shape, coal.Box):
        geom.type, sizes = mujoco.mjtGeom.mjGEOM_BOX, np.asarray(shape.halfSide).tolist()
    elif isinstance(shape, coal.Sphere):
        geom.type, sizes = mujoco.mjtGeom.mjGEOM_SPHERE, [shape.radius]
    elif isinstance(shape, coal.Cylinder):
        geom.type, sizes = mujoco.mjtGeom.mjGEOM_CYLINDER, [shape.radius, shape.halfLength]
    elif isinstance(shape, coal.Capsule):
        geom.type, sizes = mujoco.mjtGeom.mjGEOM_CAPSULE, [shape.radius, shape.halfLength]
    elif isinstance(shape, coal.ConvexBase):
        points = np.asarray(shape.points(), dtype=float)
        if np.ptp(points, axis=0).max() < MIN_HULL_EXTENT:
            return False
        # a thin hull's volume can be under MuJoCo's bound; its inertia is never used (mass 0,
        # the URDF's inertias): computed from the surface (a shell), it compiles
        spec.add_mesh(
            name=mesh, uservert=points.reshape(-1).tolist(),
            inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,
        )  # fmt: skip
        geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, mesh
        return True
    else:
        return False
    if min(sizes) < mujoco.mjMINVAL:
        return False
    geom.size = sizes + [0.0] * (3 - len(sizes))
    return True
