"""One robot drawn in a Meshcat scene: its URDF's visual geometry, one scene node per rigid body.

Each joint of the full model that carries visual geometry (the base, each wheel, each arm link)
is a node ``<robot>/<joint name>`` whose pose is the joint's ``joint_to_world``; its geometry
objects are children at their fixed ``geometry_to_joint`` placement. An animation therefore has
one position and one quaternion track per rigid body, however many meshes the body has. Heavy
meshes are drawn through lighter copies (:mod:`wmm_pin.viz.display_mesh`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.commands import SetObject
from pinocchio.visualize import MeshcatVisualizer

from wmm_pin.errors import ViewerError
from wmm_pin.meshes import vetted_xml
from wmm_pin.robot import WMM
from wmm_pin.state import State
from wmm_pin.viz.display_mesh import DISPLAY_TRIANGLES, display_mesh
from wmm_pin.viz.meshcat_scene import SceneRecorder, set_transform_command


class DrawnRobot:
    """A robot's visual geometry in the scene and the poses of its rigid bodies.

    Args:
        robot: The robot.
        vis: The Meshcat visualizer (scene) to draw in.
        node: The scene path of the robot.
        package_dirs: Extra folders for ``package://`` meshes.
        max_triangles: Meshes with more triangles are drawn through a copy with at most this
            many (``None``: as they are).

    Attributes:
        paths: Scene path of each body node (``/meshcat/...``), in the order of ``joints``.
        joints: Joint index (in ``robot.full_model``) of each body.
    """

    def __init__(
        self,
        robot: WMM,
        vis: meshcat.Visualizer,
        node: str,
        package_dirs: Sequence[str | Path],
        max_triangles: int | None = DISPLAY_TRIANGLES,
    ) -> None:
        """Load the geometry into ``vis`` under ``node``."""
        self.robot = robot
        self.node = node
        self.model = robot.full_model
        self.data = self.model.createData()
        geometry = visual_geometry(robot, package_dirs)
        self.geometry = geometry
        scratch = SceneRecorder()
        visualizer = MeshcatVisualizer(self.model, None, geometry)
        visualizer.initViewer(viewer=meshcat.Visualizer(window=scratch))
        visualizer.loadViewerModel(rootNodeName="scratch")
        self.joints = sorted({int(obj.parentJoint) for obj in geometry.geometryObjects})
        self._sphere_body, self._sphere_centre, self.radii = bounding_spheres(geometry, self.joints)
        self.paths = [f"/meshcat/{node}/{self.model.names[j]}" for j in self.joints]
        body_path = dict(zip(self.joints, self.paths, strict=True))
        for obj in geometry.geometryObjects:
            loaded = scratch.nodes.get(
                "/meshcat/" + visualizer.getViewerNodeName(obj, pin.GeometryType.VISUAL)
            )
            if loaded is None or loaded["lowered"] is None:
                continue  # a geometry Pinocchio's viewer cannot draw (it warned)
            path = f"{body_path[int(obj.parentJoint)]}/{obj.name}"
            lighter = display_mesh(obj, max_triangles) if max_triangles else None
            matrix = obj.placement.homogeneous.copy()
            if lighter is None:
                command = dict(loaded["lowered"], path=path)
                matrix[:3, :3] *= np.asarray(obj.meshScale, dtype=float)
            else:
                command = SetObject(
                    lighter, mesh_material(obj, lighter.colours is not None)
                ).lower()
                command["path"] = path
            vis.window.send(command)
            vis.window.send(set_transform_command(path, matrix))
        self.ee_frame_id = self.model.getFrameId(robot.ee_frame)
        self._last: list[pin.SE3] | None = None

    def placements(
        self, x: float, y: float, phi: float, q: np.ndarray, wheels: tuple[float, float]
    ) -> list[pin.SE3]:
        """World placement of every body (``joint_to_world``), in the order of ``paths``."""
        config = self.robot.full_configuration(State.trusted(x, y, phi, q), wheels)
        pin.forwardKinematics(self.model, self.data, config)
        self._last = [self.data.oMi[j].copy() for j in self.joints]
        return self._last

    def last_placements(self) -> list[pin.SE3]:
        """The body placements of the last :meth:`placements` call (the neutral pose before)."""
        if self._last is None:
            s = self.robot.neutral_state()
            return self.placements(s.x, s.y, s.phi, s.q, (0.0, 0.0))
        return self._last

    def spheres(self, placements: list[pin.SE3]) -> tuple[np.ndarray, np.ndarray]:
        """Spheres bounding each geometry object at body ``placements``: centres (K, 3), radii.

        Radii [m] are those of :attr:`radii`; centres are world points [m].
        """
        rotations = np.array([p.rotation for p in placements])[self._sphere_body]
        translations = np.array([p.translation for p in placements])[self._sphere_body]
        centres = np.einsum("kij,kj->ki", rotations, self._sphere_centre) + translations
        return centres, self.radii

    def ee_position(self) -> np.ndarray:
        """End-effector position of the last :meth:`placements` call, shape (3,) [m]."""
        return pin.updateFramePlacement(self.model, self.data, self.ee_frame_id).translation.copy()

    def transform_commands(self, placements: list[pin.SE3]) -> list[dict]:
        """``set_transform`` commands putting every body at its placement."""
        return [
            set_transform_command(path, placement.homogeneous)
            for path, placement in zip(self.paths, placements, strict=True)
        ]


def bounding_spheres(
    geometry: pin.GeometryModel, joints: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spheres that bound the geometry objects (coal's local boxes; unbounded shapes left out).

    Returns:
        Per object: its body's index in ``joints``, its centre in the body's frame [m] and
        its radius [m].
    """
    bodies, centres, radii = [], [], []
    for obj in geometry.geometryObjects:
        shape = obj.geometry
        try:
            shape.computeLocalAABB()
            centre = np.asarray(shape.aabb_center, dtype=float).reshape(3)
            radius = float(shape.aabb_radius)
        except (AttributeError, RuntimeError, ValueError):
            continue
        if not (np.all(np.isfinite(centre)) and math.isfinite(radius) and 0 <= radius < 1e3):
            continue
        bodies.append(joints.index(int(obj.parentJoint)))
        centres.append(obj.placement.act(centre))
        radii.append(radius)
    return (
        np.array(bodies, dtype=int),
        np.array(centres, dtype=float).reshape(-1, 3),
        np.array(radii, dtype=float),
    )


def mesh_material(obj: pin.GeometryObject, vertex_colours: bool = False) -> mg.MeshPhongMaterial:
    """The Phong material of a geometry object's colour (``meshColor``, alpha as opacity).

    With ``vertex_colours`` the mesh's own colours are drawn (the material white, its opacity
    kept).
    """
    rgba = np.clip(np.asarray(obj.meshColor, dtype=float), 0.0, 1.0)
    colour = int(rgba[0] * 255) << 16 | int(rgba[1] * 255) << 8 | int(rgba[2] * 255)
    opacity = float(rgba[3])
    return mg.MeshPhongMaterial(
        color=0xFFFFFF if vertex_colours else colour,
        opacity=opacity,
        transparent=opacity < 1.0,
        vertexColors=vertex_colours,
    )


def visual_geometry(robot: WMM, package_dirs: Sequence[str | Path]) -> pin.GeometryModel:
    """The robot's visual geometry (every link, wheels included), meshes loaded.

    Every mesh goes through :func:`wmm_pin.meshes.mesh_file` first (the URDF's folder and the
    package roots only, textures of ``.dae`` files included); Pinocchio is handed absolute
    paths of checked files and no folder to search.

    Raises:
        MeshRefused: A mesh, or a texture it names, may not be read.
        ViewerError: A mesh cannot be found or loaded.

    The result is shared between calls for the same robot description: do not modify it.
    """
    xml, missing = vetted_xml(robot.info.xml, robot.info.mesh_folders, package_dirs)
    if missing:
        raise ViewerError(
            f"{robot.source}: {len(missing)} mesh file(s) not found (the first: "
            f"{missing[0][:120]!r}) in the URDF's folder or the package roots; pass "
            "package_dirs= (--package-dir) for package:// meshes"
        )
    model = robot.full_model
    key = (xml, tuple(model.names), model.nq)
    cached = _GEOMETRY.get(key)
    if cached is not None:  # a team of identical robots loads its meshes once
        return cached
    try:
        geometry = pin.buildGeomFromUrdfString(model, xml, pin.VISUAL, None, [])
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"{robot.source}: cannot load the visual geometry ({exc})") from None
    if len(_GEOMETRY) >= 8:
        _GEOMETRY.pop(next(iter(_GEOMETRY)))
    _GEOMETRY[key] = geometry
    return geometry


#: Visual geometry already loaded, by vetted URDF text and model (never mutated).
_GEOMETRY: dict[tuple, pin.GeometryModel] = {}
