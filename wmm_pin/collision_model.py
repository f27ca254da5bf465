r"""A robot's collision geometry, placed by its kinematics, and the Jacobian of a point on it.

The geometry is the URDF's ``<collision>`` elements (``pin.buildGeomFromUrdfString`` on the
robot's reduced model, every mesh file found through :mod:`wmm_pin.meshes`; each shape checked
and a mesh replaced by its convex hull, which contains it, by :mod:`wmm_pin.collision_shapes`); a
robot without collision elements gets a box around its wheels and says so
(:attr:`CollisionModel.fallback`).

**Broad phase.** Each geometry object has a bounding sphere (its local box's centre and
radius, fixed in its joint's frame); a pair whose spheres are farther apart than a distance
cannot be closer than it. The centres are placed when first read after :meth:`update`.

**How far a sphere moves.** Between two states, along the straight path in (x, y, phi, q), a
point p on joint j moves at most

.. math::

    \|\Delta p\| \le \|(\Delta x, \Delta y)\| + |\Delta\phi| \, D_1 + \sum_i |\Delta q_i| \, D_i,

D_i a bound on p's distance from revolute joint i's axis in every configuration: the lengths
of the joint placements from i to j plus p's distance from joint j's origin (triangle
inequality; the rotations keep lengths), the largest over the sphere centres; with each D_i
grown by the shape's bounding radius the same sum bounds how far any point of a shape moves
(and the base's shapes move by the first two terms alone). Each :meth:`CollisionModel.update`
adds those bounds from the last placement to ``centre_travel``, ``travel`` and
``joint_travel``, with no Pinocchio call: the move since an earlier placement is at most
their growth since (triangle inequality).

**Point Jacobian.** For a point p fixed on joint j (origin o_j), with that joint's Jacobian
(linear rows J_v, angular rows J_w, world axes) the rate of n' p is

.. math::

    n^T \dot p = \big(n^T J_v + (r \times n)^T J_\omega\big) \dot q, \qquad r = p - o_j,

and the nonholonomic columns (v, w, qdot_arm) are kept, so a base's point moves only along
the directions its wheels allow.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from operator import mul, sub
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from wmm_pin.collision_shapes import collision_shape, loader_failure
from wmm_pin.errors import InvalidURDF
from wmm_pin.kinematics import arm_reach, joint_pass
from wmm_pin.meshes import vetted_xml
from wmm_pin.robot import WMM
from wmm_pin.state import State

logger = logging.getLogger(__name__)

_hypot, _remainder, _TAU = math.hypot, math.remainder, math.tau

#: Height [m] of the fallback box (a robot without collision elements), from the ground.
FALLBACK_HEIGHT = 0.3


def collision_xml(robot: WMM) -> str:
    """The robot's URDF text with every collision mesh vetted, and the visual elements dropped.

    Each ``<collision>`` mesh goes through :func:`wmm_pin.meshes.vetted_xml` (the project's one
    gate: the URDF's folders and the package roots only, refused files a ``MeshRefused``); a
    collision element whose mesh is not found is removed (logged), so Pinocchio is never asked
    to look a file up itself.

    Raises:
        MeshRefused: A collision mesh may not be read.
    """
    root = ET.fromstring(robot.info.xml)
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    xml, missing = vetted_xml(ET.tostring(root, encoding="unicode"), robot.info.mesh_folders)
    if missing:
        logger.warning(
            "%s: %d collision mesh(es) not found; those elements are left out",
            robot.name,
            len(missing),
        )
    return xml


def _fallback_geometry(robot: WMM) -> pin.GeometryModel:
    """One box around the wheels on the base joint (a robot without collision elements)."""
    base = robot.base
    lateral = [abs(w.lateral) for w in robot.wheels] or [base.half_track]
    length = 2.0 * base.wheel_radius
    width = 2.0 * (max(lateral) + 0.5 * base.wheel_radius)
    placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5 * FALLBACK_HEIGHT]))
    box = coal.Box(length, width, FALLBACK_HEIGHT)
    geometry = pin.GeometryModel()
    frame = robot.model.getFrameId(robot.model.frames[1].name) if robot.model.nframes > 1 else 0
    geometry.addGeometryObject(pin.GeometryObject("base_bounding_box", frame, 1, placement, box))
    return geometry


def build_collision_geometry(robot: WMM) -> tuple[pin.GeometryModel, bool]:
    """The robot's collision geometry on its reduced model, and whether it is the fallback.

    Raises:
        InvalidURDF: Pinocchio cannot read the collision elements.
    """
    try:
        geometry = pin.buildGeomFromUrdfString(
            robot.model, collision_xml(robot), pin.COLLISION, None, []
        )
    except (RuntimeError, ValueError) as exc:
        reason = loader_failure(exc)
        message = f"{robot.source}: cannot load the collision geometry ({reason})"
        raise InvalidURDF(message) from None
    if geometry.ngeoms == 0:
        logger.warning(
            "%s has no collision elements: its base's bounding box is its collision geometry",
            robot.name,
        )
        return _fallback_geometry(robot), True
    for obj in geometry.geometryObjects:
        obj.geometry = collision_shape(obj.geometry, obj.name)
    return geometry, False


class CollisionModel:
    """A robot's collision geometry and where it is (updated with :meth:`update`).

    Attributes:
        robot: The robot.
        geometry: Its ``pin.GeometryModel`` (meshes as convex hulls).
        fallback: Whether the geometry is the fallback box (no collision elements).
        names: Each geometry object's name.
        shapes: Each object's coal shape.
        joints: Each object's parent joint id, shape (k,).
        radii: Each object's bounding-sphere radius [m], shape (k,).
        centres: Each bounding sphere's world centre after :meth:`update` (placed when first
            read), shape (k, 3) [m].
    """

    def __init__(self, robot: WMM) -> None:
        """Build the geometry (see :func:`build_collision_geometry`)."""
        self.robot = robot
        self.geometry, self.fallback = build_collision_geometry(robot)
        self.geometry_data = pin.GeometryData(self.geometry)
        objects = list(self.geometry.geometryObjects)
        self.names = [o.name for o in objects]
        self.shapes = [o.geometry for o in objects]
        self.joints = np.array([o.parentJoint for o in objects], dtype=np.intp)
        local = np.zeros((len(objects), 3))
        radii = np.zeros(len(objects))
        for k, obj in enumerate(objects):
            obj.geometry.computeLocalAABB()
            local[k] = obj.placement.act(np.asarray(obj.geometry.aabb_center, dtype=float))
            radii[k] = float(obj.geometry.aabb_radius)
        self._local_centres = local
        self.radii = radii
        self._homogeneous_centres = np.ones((len(objects), 4))
        self._placed = False  # whether the centres are those of :attr:`state`
        _, first, slot = np.unique(self.joints, return_index=True, return_inverse=True)
        #: Each object's ``object_to_world`` (Pinocchio's own placements, updated in place).
        self.poses: list[pin.SE3] = [self.geometry_data.oMg[k] for k in range(len(objects))]
        # the centres in the frame of the first object on their joint (what update places, so
        # nothing is read from the robot's data, which others share): the poses of those
        # objects times every (centre, 1) is one product, (4 joints, k), and the entries
        # (4 slot_k + i, k) are the world centres
        count = len(objects)
        self._local_homogeneous = np.ones((4, count))
        for k in range(count):
            frame = objects[int(first[slot[k]])].placement
            self._local_homogeneous[:3, k] = frame.actInv(local[k])
        self._frame_poses = [self.poses[int(k)] for k in first]
        rows = 4 * slot.reshape(-1, 1) + np.arange(4)
        self._pick = rows * count + np.arange(count).reshape(-1, 1)
        self.state: State | None = None
        model = robot.model
        #: Placements at a new state so far, and the last one at which each joint's pose may
        #: have changed: a shape on a joint that has not moved since has the same pose, bit
        #: for bit (what :mod:`wmm_pin.proximity` keeps its distances by).
        self.step = 0
        self.moved_at = [0] * model.njoints
        #: Each object's joint, a list.
        self.joint_of: list[int] = self.joints.tolist()
        arm_ids = [model.getJointId(name) for name in robot.arm_joints]
        # a chain base, arm joint 1, 2, ...: the first coordinate changed moves its joint and
        # every one after it (else every joint is taken as moved)
        self._chain = arm_ids == list(range(2, 2 + len(arm_ids))) and all(
            model.parents[j] == j - 1 for j in range(2, model.njoints)
        )
        self._last_q = [math.nan] * robot.n_arm  # floats: the step's sums in floats
        self._last_base = (math.nan, math.nan, math.nan)
        self._envelope_radius = self._radius_about_mount(robot)
        #: M in the base frame as floats (numpy scalars would make every step's sums slow).
        self._mount_floats = tuple(robot.mount_in_base.tolist())
        self._step_levers = self._travel_levers(robot)
        #: A bound [m] on how far any point of any shape has moved over the placements so far
        #: (the sum of each placement's bound from the one before; ``math.inf`` when there is
        #: no bound): a point has moved at most the growth of it since an earlier placement.
        self.travel = 0.0
        #: The same bound per joint, for the shapes on it (the base's shapes move with the base
        #: alone; every other joint's is :attr:`travel`), a list.
        self.joint_travel = [0.0] * model.njoints
        #: The same bound for the bounding spheres' centres [m].
        self.centre_travel = 0.0
        # (obstacles, reach, x, y, margin) of the last envelope found far from every obstacle
        self._far: tuple[Any, float, float, float, float] | None = None
        #: The obstacle pairs of the last full broad phase, for the steps that follow it
        #: (kept and read by :mod:`wmm_pin.proximity`).
        self.broad_phase: Any = None
        #: coal's functions and results of each pair with the obstacles, kept by
        #: :mod:`wmm_pin.proximity`.
        self.pair_table: Any = None

    def _radius_about_mount(self, robot: WMM) -> float:
        """A radius about the mount point M holding every shape in every configuration [m].

        Shapes on the base joint are fixed in the base frame; any other shape's sphere centre
        lies on a link of the arm, whose joints are no farther from M than the arm's outer
        reach plus the shape's own distance from its joint.
        """
        mount = np.asarray(robot.mount_in_base)
        radius = 0.0
        outer = arm_reach(robot)[1]
        for k, joint in enumerate(self.joints.tolist()):
            centre, r = self._local_centres[k], float(self.radii[k])
            if joint == 1:
                radius = max(radius, float(np.linalg.norm(centre - mount)) + r)
            else:
                radius = max(radius, outer + float(np.linalg.norm(centre)) + r)
        return radius

    def _travel_levers(self, robot: WMM) -> tuple[Any, ...] | None:
        """D_1 and the arm's D_i of the centres, of the shapes, and D_1 of the base's shapes.

        As floats (``None`` if a joint is not revolute).
        """
        centres, shapes = self._lever_arms(robot), self._lever_arms(robot, grown=True)
        if centres is None or shapes is None:
            return None
        on_base = [k for k, joint in enumerate(self.joint_of) if joint == 1]
        arms = np.linalg.norm(self._local_centres[on_base], axis=1) + self.radii[on_base]
        base = float(arms.max()) if on_base else 0.0
        return (centres[0], centres[1].tolist(), shapes[0], shapes[1].tolist(), base)

    def _lever_arms(self, robot: WMM, grown: bool = False) -> tuple[float, np.ndarray] | None:
        """D_1 and each arm joint's D_i (largest over the centres), ``None`` if not revolute.

        D_i of a centre on joint j: the lengths of the joint placements after i on j's chain,
        plus the centre's distance from j's origin (0 for a joint not supporting j); with
        ``grown``, plus the shape's bounding radius (every point of the shape).
        """
        model = robot.model
        arm_ids = [model.getJointId(name) for name in robot.arm_joints]
        if not all(model.joints[j].shortname().startswith("JointModelR") for j in arm_ids):
            return None  # a prismatic (or other) joint: no bound of this kind
        lengths = [float(np.linalg.norm(p.translation)) for p in model.jointPlacements]
        levers = np.zeros(model.njoints)
        for k, joint in enumerate(self.joints.tolist()):
            chain = [int(i) for i in model.supports[joint]]
            arm = float(np.linalg.norm(self._local_centres[k]))
            if grown:
                arm += float(self.radii[k])
            for i in reversed(chain):  # from j back to the root: the length after i grows
                levers[i] = max(levers[i], arm)
                arm += lengths[i]
        return float(levers[1]), levers[arm_ids]

    def envelope(self, state: State) -> tuple[np.ndarray, float]:
        """A sphere holding the whole robot at ``state``: centre at M (no Pinocchio), radius."""
        return np.array(self._mount_point(state)), self._envelope_radius

    def _mount_point(self, state: State) -> tuple[float, float, float]:
        mx, my, mz = self._mount_floats
        c, s = math.cos(state.phi), math.sin(state.phi)
        return (state.x + c * mx - s * my, state.y + s * mx + c * my, mz)

    def near(
        self, state: State, obstacles: Any, peers: Sequence[CollisionModel], reach: float
    ) -> bool:
        """Whether the envelope at ``state`` is within ``reach`` of an obstacle's or a peer's.

        ``obstacles`` has ``centres`` (m, 3) and ``radii`` (m,), or is ``None`` (static: once
        the envelope is found a margin beyond ``reach`` of all of them, it stays beyond
        ``reach`` while its centre, at a constant height, moves less than that margin, and
        they are not looked at again till then); a peer's envelope is taken at its last
        placed state (a peer never placed counts as near).
        """
        centre, radius = self._mount_point(state), self._envelope_radius
        if obstacles is not None and len(obstacles):
            far = self._far
            if not (
                far is not None
                and far[0] is obstacles
                and far[1] == reach
                and math.hypot(centre[0] - far[2], centre[1] - far[3]) < far[4]
            ):
                diff = obstacles.centres - centre
                gaps = np.sqrt(np.einsum("ij,ij->i", diff, diff))
                gaps -= obstacles.radii
                margin = float(gaps.min()) - (reach + radius)
                if margin < 0.0:
                    self._far = None
                    return True
                self._far = (obstacles, reach, centre[0], centre[1], margin)
        for peer in peers:
            if peer.state is None:
                return True
            gap = math.dist(peer._mount_point(peer.state), centre)
            if gap - peer._envelope_radius - radius < reach:
                return True
        return False

    def __len__(self) -> int:
        """How many geometry objects."""
        return len(self.names)

    def update(self, state: State) -> None:
        """Place the geometry at ``state``: joint placements and Jacobians (one pass).

        :func:`~wmm_pin.kinematics.joint_pass` runs the forward kinematics and every joint's
        Jacobian at once (and keeps the end effector's, so a controller's
        :func:`~wmm_pin.kinematics.ee_frame_state` of this state makes no second pass);
        ``pin.updateGeometryPlacements`` then places each object from the joint placements
        (:attr:`poses` are Pinocchio's own, updated in place); the bounding spheres follow when
        :attr:`centres` is first read. Nothing is done again for the same state object.
        """
        if state is self.state:
            return
        robot = self.robot
        joint_pass(robot, state)
        pin.updateGeometryPlacements(robot.model, robot.data, self.geometry, self.geometry_data)
        self.state = state
        self._placed = False
        self.step += 1
        first = self._first_moved(state)
        if first < len(self.moved_at):
            self.moved_at[first:] = [self.step] * (len(self.moved_at) - first)

    def _first_moved(self, state: State) -> int:
        """The first joint whose pose may differ from the last placement's (njoints: none).

        Also grows :attr:`travel`, :attr:`joint_travel` and :attr:`centre_travel` by the
        bounds of the move from the last placement.
        """
        last_x, last_y, last_phi = last = self._last_base
        q, last_q = state.q.tolist(), self._last_q
        arm = list(map(abs, map(sub, q, last_q)))
        levers, x, y, phi = self._step_levers, state.x, state.y, state.phi
        if levers is None or last_x != last_x:  # no bound, or the first placement (NaN)
            self.travel = self.centre_travel = math.inf if levers is None else 0.0
            self.joint_travel = [self.travel] * len(self.moved_at)
        else:
            turn_centres, arm_centres, turn_shapes, arm_shapes, turn_base = levers
            planar = _hypot(x - last_x, y - last_y)
            turn = abs(_remainder(phi - last_phi, _TAU))
            self.centre_travel += planar + turn * turn_centres + sum(map(mul, arm, arm_centres))
            travel = self.travel = self.travel + (
                planar + turn * turn_shapes + sum(map(mul, arm, arm_shapes))
            )
            travels = self.joint_travel
            travels[1] += planar + turn * turn_base
            travels[2:] = [travel] * (len(travels) - 2)
        base = (x, y, phi)
        if base != last or not self._chain:
            self._last_base, self._last_q = base, q
            return 1
        if q == last_q:
            return len(self.moved_at)
        self._last_q = q
        return 2 + list(map(bool, arm)).index(True)  # the first joint that moved

    @property
    def homogeneous_centres(self) -> np.ndarray:
        """(centres, 1) of the bounding spheres at :attr:`state`, shape (k, 4) [m]."""
        if not self._placed:
            poses = np.array([placement.homogeneous for placement in self._frame_poses])
            world = poses.reshape(-1, 4) @ self._local_homogeneous
            world.take(self._pick, out=self._homogeneous_centres)
            self._placed = True
        return self._homogeneous_centres

    @property
    def centres(self) -> np.ndarray:
        """Each bounding sphere's world centre at :attr:`state`, shape (k, 3) [m]."""
        return self.homogeneous_centres[:, :3]

    def placement(self, index: int) -> pin.SE3:
        """``object_to_world`` of geometry object ``index`` after :meth:`update`."""
        return self.poses[int(index)]
