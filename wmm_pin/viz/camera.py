"""Where the camera of a Meshcat scene looks from, and the commands that put it there."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wmm_pin.log import Log
from wmm_pin.viz.meshcat_scene import set_property_command, set_transform_command


def overview_camera(logs: Sequence[Log]) -> tuple[np.ndarray, np.ndarray]:
    """(target, position) [m] of a camera that sees every base and desired path of ``logs``."""
    xs = np.concatenate([log.x for log in logs] + [log.x_d for log in logs if log.x_d is not None])
    ys = np.concatenate([log.y for log in logs] + [log.y_d for log in logs if log.y_d is not None])
    xs, ys = xs[np.isfinite(xs)], ys[np.isfinite(ys)]
    centre = np.array([0.5 * (xs.min() + xs.max()), 0.5 * (ys.min() + ys.max()), 0.0])
    extent = max(xs.max() - xs.min(), ys.max() - ys.min(), 1.0)
    return centre, centre + np.array([0.1, -0.65, 0.65]) * extent


def camera_commands(target: np.ndarray, position: np.ndarray) -> list[dict]:
    """The meshcat commands that point the camera at ``target`` from ``position`` [m].

    meshcat 0.3.2's orbit controls always turn about the page's origin, so the scene (the
    ``/meshcat`` tree with the grid and axes) is shifted by ``-target`` instead.
    """
    offset = position - target
    shift = np.eye(4)
    shift[:3, 3] = -target
    commands = [set_transform_command(node, shift) for node in ("/meshcat", "/Grid", "/Axes")]
    # The camera lives in a y-up frame: world (x, y, z) is (x, z, -y) there.
    commands.append(
        set_property_command(
            "/Cameras/default/rotated/<object>",
            "position",
            [float(offset[0]), float(offset[2]), float(-offset[1])],
        )
    )
    return commands
