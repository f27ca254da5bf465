"""A recorded Meshcat scene with extra objects: boxes and coordinate frames, fixed or moving.

:class:`SceneObjects` is the part of :class:`~wmm_pin.viz.meshcat_view.MeshcatView` that does not
know about robots: it records every command (:class:`~wmm_pin.viz.meshcat_scene.SceneRecorder`,
forwarding to a live server if one is given) and keeps the moving objects for the animation.
"""

from __future__ import annotations

import meshcat
import meshcat.geometry as mg
import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InvalidParameter
from wmm_pin.viz.animation import Moving
from wmm_pin.viz.meshcat_scene import SceneRecorder, set_transform_command
from wmm_pin.viz.scene_parts import frame_triad


class SceneObjects:
    """A scene that records its commands and holds extra objects.

    Args:
        server: Also send every command to this running server.
    """

    def __init__(self, server: object | None = None) -> None:
        """An empty scene."""
        self.server = server
        self._recorder = SceneRecorder(forward=server)
        self._vis = meshcat.Visualizer(window=self._recorder)
        self._animated: list[Moving] = []

    def _default_times(self) -> np.ndarray | None:
        """Times of moving objects given without ``times`` (``None``: they must be given)."""
        return None

    def add_box(
        self,
        name: str,
        size: npt.ArrayLike,
        poses: npt.ArrayLike,
        *,
        times: npt.ArrayLike | None = None,
        color: int = 0xC9A227,
        opacity: float = 1.0,
    ) -> None:
        """Draw a box, fixed or moving (a carried payload).

        Args:
            name: Node name under ``wmm/objects``.
            size: Edge lengths (x, y, z) [m].
            poses: ``box_to_world``, shape (4, 4) for a fixed box or (N, 4, 4) for one pose per
                time in ``times``.
            times: Shape (N,) [s]; the first log's ``t`` by default.
            color: 0xRRGGBB.
            opacity: In [0, 1].

        Raises:
            InvalidParameter: A size that is not three positive lengths, or poses that do not
                match ``times``.
        """
        size = np.asarray(size, dtype=float).reshape(-1)
        if size.shape != (3,) or not np.all(np.isfinite(size) & (size > 0)):
            raise InvalidParameter("size", f"expected three positive lengths, got {size}")
        material = mg.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1)
        radius = 0.5 * float(np.linalg.norm(size))
        self._add_object(name, mg.Box(size.tolist()), material, poses, times, radius)

    def add_frames(
        self,
        name: str,
        poses: npt.ArrayLike,
        *,
        times: npt.ArrayLike | None = None,
        length: float = 0.1,
    ) -> None:
        """Draw coordinate frames (x red, y green, z blue), fixed or moving (grasp frames).

        Args:
            name: Node name under ``wmm/objects``; several frames become ``name/0``, ``name/1``...
            poses: ``frame_to_world``: (4, 4), (N, 4, 4) over ``times``, or (F, N, 4, 4) for F
                frames.
            times: Shape (N,) [s]; the first log's ``t`` by default.
            length: Axis length [m].
        """
        poses = np.asarray(poses, dtype=float)
        if poses.ndim == 4:
            for i, frame_poses in enumerate(poses):
                self.add_frames(f"{name}/{i}", frame_poses, times=times, length=length)
            return
        triad = frame_triad(length)
        self._add_object(name, triad, None, poses, times, length)

    def _add_object(
        self,
        name: str,
        geometry: mg.Geometry | mg.Object,
        material: mg.Material | None,
        poses: npt.ArrayLike,
        times: npt.ArrayLike | None,
        radius: float,
    ) -> None:
        poses = np.asarray(poses, dtype=float)
        path = f"/meshcat/wmm/objects/{name}"
        if material is None:
            self._vis[f"wmm/objects/{name}"].set_object(geometry)
        else:
            self._vis[f"wmm/objects/{name}"].set_object(geometry, material)
        if poses.shape == (4, 4):
            self._recorder.send(set_transform_command(path, poses))
            return
        if times is None:
            times = self._default_times()
            if times is None:
                raise InvalidParameter("times", "needed for moving objects in a view without logs")
        times = np.asarray(times, dtype=float).reshape(-1)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4) or poses.shape[0] != times.shape[0]:
            raise InvalidParameter(
                "poses", f"expected (4, 4) or ({times.shape[0]}, 4, 4), got {poses.shape}"
            )
        self._recorder.send(set_transform_command(path, poses[0]))
        self._animated.append(Moving(path, times, poses, radius))

    def send(self, command: dict) -> None:
        """Send one meshcat command to the scene (and the server, if any)."""
        self._recorder.send(command)

    def set_object(self, path: str, geometry: object, material: object | None = None) -> None:
        """Set the geometry (and material) of the scene node ``path`` (under ``/meshcat``)."""
        if material is None:
            self._vis[path].set_object(geometry)
        else:
            self._vis[path].set_object(geometry, material)
