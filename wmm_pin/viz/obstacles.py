"""A scene's obstacles in a Meshcat view (and so in its HTML export)."""

from __future__ import annotations

from typing import Any

import meshcat.geometry as mg
import numpy as np

from wmm_pin.scene import Scene
from wmm_pin.viz.meshcat_scene import set_transform_command

#: Colour of the obstacles (0xRRGGBB).
OBSTACLE_COLOR = 0x8C6D5A


def draw_obstacles(view: Any, scene: Scene, opacity: float = 0.8) -> None:
    """Add every obstacle of ``scene`` to ``view`` (a :class:`MeshcatView`) as a fixed shape.

    Boxes go through ``view.add_box``; a cylinder is meshcat's (whose axis is its y axis) turned
    upright.
    """
    for i, obstacle in enumerate(scene.obstacles):
        name = f"obstacles/{i}"
        pose = obstacle.placement
        if obstacle.shape == "box":
            view.add_box(name, obstacle.size, pose, color=OBSTACLE_COLOR, opacity=opacity)
            continue
        radius, height = obstacle.size
        upright = np.eye(4)
        upright[:3, :3] = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))  # y to z
        material = mg.MeshLambertMaterial(
            color=OBSTACLE_COLOR, opacity=opacity, transparent=opacity < 1.0
        )
        view.set_object(f"wmm/objects/{name}", mg.Cylinder(height, radius), material)
        view.send(set_transform_command(f"/meshcat/wmm/objects/{name}", pose @ upright))
