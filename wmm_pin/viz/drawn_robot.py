"""One robot drawn in a Meshcat scene: its URDF's visual geometry and where each piece goes."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import meshcat
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from wmm_pin.errors import ViewerError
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


def package_dirs(robot: WMM, extra: Sequence[str | Path]) -> list[str]:
    """Folders ``package://`` meshes are looked for in.

    ``extra``, the URDF's folder and three of its parents, and example-robot-data's ``share``
    folder (for ``package://example-robot-data/...``).
    """
    dirs = [str(Path(d)) for d in extra]
    source = Path(str(robot.source))
    if source.is_file():
        dirs += [str(p) for p in list(source.resolve().parents)[:4]]
    try:
        import example_robot_data

        robots = Path(example_robot_data.getModelPath("panda_description/urdf/panda.urdf"))
        dirs += [str(robots.resolve().parents[1]), str(robots.resolve())]
    except (ImportError, OSError, ValueError, IndexError):  # example-robot-data is optional
        pass
    return dirs


def visual_geometry(robot: WMM, extra_dirs: Sequence[str | Path]) -> pin.GeometryModel:
    """The robot's visual geometry (every link, wheels included), meshes loaded."""
    dirs = package_dirs(robot, extra_dirs)
    try:
        return pin.buildGeomFromUrdfString(robot.full_model, robot.info.xml, pin.VISUAL, None, dirs)
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(
            f"{robot.source}: cannot load the visual geometry ({exc}); searched {dirs}, pass "
            "package_dirs= for package:// meshes"
        ) from None
