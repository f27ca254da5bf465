"""One robot drawn in a Meshcat scene: its URDF's visual geometry and where each piece goes."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import meshcat
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from wmm_pin.errors import ViewerError
from wmm_pin.meshes import vetted_xml
from wmm_pin.robot import WMM
from wmm_pin.state import State
from wmm_pin.viz.meshcat_scene import set_transform_command


class DrawnRobot:
    """A robot's visual geometry in the scene and the poses of its geometry objects.

    Args:
        robot: The robot.
        vis: The Meshcat visualizer (scene) to draw in.
        node: The scene path of the robot.
        package_dirs: Extra folders for ``package://`` meshes.
    """

    def __init__(
        self,
        robot: WMM,
        vis: meshcat.Visualizer,
        node: str,
        package_dirs: Sequence[str | Path],
    ) -> None:
        """Load the geometry into ``vis`` under ``node``."""
        self.robot = robot
        self.node = node
        self.model = robot.full_model
        self.data = self.model.createData()
        geometry = visual_geometry(robot, package_dirs)
        self.geometry = geometry
        self.geometry_data = geometry.createData()
        visualizer = MeshcatVisualizer(self.model, None, geometry)
        visualizer.initViewer(viewer=vis)
        visualizer.loadViewerModel(rootNodeName=node)
        self.paths = [
            "/meshcat/" + visualizer.getViewerNodeName(obj, pin.GeometryType.VISUAL)
            for obj in geometry.geometryObjects
        ]
        self.scales = [np.asarray(obj.meshScale, dtype=float) for obj in geometry.geometryObjects]
        self.ee_frame_id = self.model.getFrameId(robot.ee_frame)

    def placements(
        self, x: float, y: float, phi: float, q: np.ndarray, wheels: tuple[float, float]
    ) -> list[pin.SE3]:
        """World placement of every geometry object (``geometry_to_world``)."""
        config = self.robot.full_configuration(State.trusted(x, y, phi, q), wheels)
        pin.forwardKinematics(self.model, self.data, config)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)
        return list(self.geometry_data.oMg)

    def ee_position(self) -> np.ndarray:
        """End-effector position of the last :meth:`placements` call, shape (3,) [m]."""
        return pin.updateFramePlacement(self.model, self.data, self.ee_frame_id).translation.copy()

    def transform_commands(self, placements: list[pin.SE3]) -> list[dict]:
        """``set_transform`` commands for every geometry object (mesh scale applied)."""
        commands = []
        for path, scale, placement in zip(self.paths, self.scales, placements, strict=True):
            matrix = placement.homogeneous.copy()
            matrix[:3, :3] *= scale
            commands.append(set_transform_command(path, matrix))
        return commands


def visual_geometry(robot: WMM, package_dirs: Sequence[str | Path]) -> pin.GeometryModel:
    """The robot's visual geometry (every link, wheels included), meshes loaded.

    Every mesh goes through :func:`wmm_pin.meshes.mesh_file` first (the URDF's folder and the
    package roots only, textures of ``.dae`` files included); Pinocchio is handed absolute
    paths of checked files and no folder to search.

    Raises:
        MeshRefused: A mesh, or a texture it names, may not be read.
        ViewerError: A mesh cannot be found or loaded.
    """
    xml, missing = vetted_xml(robot.info.xml, robot.info.mesh_folders, package_dirs)
    if missing:
        raise ViewerError(
            f"{robot.source}: {len(missing)} mesh file(s) not found (the first: "
            f"{missing[0][:120]!r}) in the URDF's folder or the package roots; pass "
            "package_dirs= (--package-dir) for package:// meshes"
        )
    try:
        return pin.buildGeomFromUrdfString(robot.full_model, xml, pin.VISUAL, None, [])
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(f"{robot.source}: cannot load the visual geometry ({exc})") from None
