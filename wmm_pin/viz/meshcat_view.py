"""Meshcat views of one robot or a team: replay, follow a simulation, export HTML.

A :class:`MeshcatView` replays a :class:`~wmm_pin.log.Log`, draws a running simulation (through
the observer :class:`~wmm_pin.viz.live_view.LiveView`) or writes a self-contained HTML animation
(:func:`export_html`).

The scene holds each robot's URDF visual geometry (:class:`~wmm_pin.viz.drawn_robot.DrawnRobot`)
with its wheels turning, the desired base path (a ribbon), the desired end-effector path, the real
end-effector trail (growing as the robot moves) and any extra object (:meth:`MeshcatView.add_box`,
:meth:`MeshcatView.add_frames`). Every command is recorded in a scene tree, as the Meshcat server
keeps one, so :meth:`MeshcatView.export_html` needs no server; with a
:class:`~wmm_pin.viz.meshcat_server.MeshcatServer` the same commands are also sent live.

The HTML file (:mod:`wmm_pin.viz.meshcat_scene`) holds the scene and a meshcat animation clip
(one position and one quaternion track per moving geometry, decimated to ``fps``); it plays on
opening, meshcat's "Animations" panel replays it, ``file.html#t=4.5`` opens it paused at 4.5 s.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InvalidParameter, ViewerError
from wmm_pin.log import Log
from wmm_pin.robot import WMM
from wmm_pin.state import State
from wmm_pin.viz.animation import (
    check_fps,
    check_logs,
    frame_times,
    object_clips,
    readonly,
    robot_clips,
    sample_index,
    trail_clips,
)
from wmm_pin.viz.camera import camera_commands, overview_camera
from wmm_pin.viz.drawn_robot import DrawnRobot
from wmm_pin.viz.meshcat_scene import (
    SceneRecorder,
    set_property_command,
    set_transform_command,
    write_html,
)
from wmm_pin.viz.scene_parts import frame_triad, path_objects, trail_pieces

__all__ = ["MeshcatView", "export_html"]


class MeshcatView:
    """A Meshcat scene of one robot or several, with their runs.

    Args:
        robots: One robot or a list (a team).
        logs: One :class:`~wmm_pin.log.Log` per robot, or ``None`` (draw the robots only, for
            :meth:`follow`).
        server: Also send the scene to this running server (live view).
        package_dirs: Package roots: meshes are read from these and the URDF's folder only.

    Raises:
        InvalidParameter: Not one log per robot, or a log that does not fit its robot
            (``logs[i]`` named).
        ViewerError: A robot's meshes cannot be found. ``MeshRefused``: one may not be read.
    """

    def __init__(
        self,
        robots: WMM | Sequence[WMM],
        logs: Log | Sequence[Log] | None = None,
        *,
        server: object | None = None,
        package_dirs: Sequence[str | Path] = (),
    ) -> None:
        """Build the scene; the robots are drawn at their first logged pose."""
        self.robots = [robots] if isinstance(robots, WMM) else list(robots)
        if not self.robots:
            raise InvalidParameter("robots", "no robot given")
        for i, robot in enumerate(self.robots):
            if not isinstance(robot, WMM):
                raise InvalidParameter(f"robots[{i}]", f"expected a WMM, got {type(robot)!r}")
        if logs is None:
            self.logs: list[Log] | None = None
        else:
            self.logs = [logs] if isinstance(logs, Log) else list(logs)
            check_logs(self.robots, self.logs)
        self.server = server
        #: (target, position) of the camera in the world [m], once set.
        self.camera: tuple[np.ndarray, np.ndarray] | None = None
        self._recorder = SceneRecorder(forward=server)
        self._vis = meshcat.Visualizer(window=self._recorder)
        self._drawn: list[DrawnRobot] = []
        names: set[str] = set()
        for i, robot in enumerate(self.robots):
            name = robot.name if robot.name not in names else f"{robot.name}_{i}"
            names.add(name)
            self._drawn.append(DrawnRobot(robot, self._vis, f"wmm/robots/{name}", package_dirs))
        self._animated: list[tuple[str, np.ndarray, np.ndarray]] = []  # path, times, poses
        self._trails: list[list[tuple[str, float]]] = []  # per robot: (path, visible from)
        if self.logs is not None:
            for drawn, log in zip(self._drawn, self.logs, strict=True):
                self._draw_paths(drawn, log)
            self._frame_camera()
            self.show(0.0)

    # ------------------------------------------------------------------ scene content
    @property
    def duration(self) -> float:
        """Length of the longest log [s] (0 without logs)."""
        return max((float(log.t[-1]) for log in self.logs), default=0.0) if self.logs else 0.0

    def _draw_paths(self, drawn: DrawnRobot, log: Log) -> None:
        base = f"wmm/paths/{drawn.node.rsplit('/', 1)[-1]}"
        for name, drawing in path_objects(log):
            self._vis[f"{base}/{name}"].set_object(drawing)
        pieces: list[tuple[str, float]] = []
        for k, (line, visible_from) in enumerate(trail_pieces(log)):
            path = f"{base}/ee_trail/{k:04d}"
            self._vis[path].set_object(line)
            self._recorder.send(set_property_command(f"/meshcat/{path}", "visible", False))
            pieces.append((f"/meshcat/{path}", visible_from))
        self._trails.append(pieces)

    def _frame_camera(self) -> None:
        target, position = overview_camera(self.logs or [])
        self.set_camera(target, position)

    def set_camera(self, target: npt.ArrayLike, position: npt.ArrayLike) -> None:
        """Point the camera at ``target`` from ``position`` (world coordinates [m]).

        meshcat 0.3.2's orbit controls always turn about the page's origin, so the scene (the
        ``/meshcat`` tree with the grid and axes) is shifted by ``-target`` instead.
        """
        self.camera = (np.asarray(target, dtype=float), np.asarray(position, dtype=float))
        for command in camera_commands(*self.camera):
            self._recorder.send(command)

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
        self._add_object(name, mg.Box(size.tolist()), material, poses, times)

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
        self._add_object(name, triad, None, poses, times)

    def _add_object(
        self,
        name: str,
        geometry: mg.Geometry | mg.Object,
        material: mg.Material | None,
        poses: npt.ArrayLike,
        times: npt.ArrayLike | None,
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
            if not self.logs:
                raise InvalidParameter("times", "needed for moving objects in a view without logs")
            times = self.logs[0].t
        times = np.asarray(times, dtype=float).reshape(-1)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4) or poses.shape[0] != times.shape[0]:
            raise InvalidParameter(
                "poses", f"expected (4, 4) or ({times.shape[0]}, 4, 4), got {poses.shape}"
            )
        self._recorder.send(set_transform_command(path, poses[0]))
        self._animated.append((path, times, poses))

    def send(self, command: dict) -> None:
        """Send one meshcat command to the scene (and the server, if any)."""
        self._recorder.send(command)

    def set_object(self, path: str, geometry: object, material: object | None = None) -> None:
        """Set the geometry (and material) of the scene node ``path`` (under ``/meshcat``)."""
        if material is None:
            self._vis[path].set_object(geometry)
        else:
            self._vis[path].set_object(geometry, material)

    def robot_commands(
        self, index: int, state: State, wheel_angles: tuple[float, float]
    ) -> tuple[list[dict], np.ndarray]:
        """``set_transform`` commands drawing ``robots[index]`` at ``state``, and its EE position.

        Returns:
            (commands, end-effector position (3,) [m]).
        """
        drawn = self._drawn[index]
        placements = drawn.placements(state.x, state.y, state.phi, state.q, wheel_angles)
        return drawn.transform_commands(placements), drawn.ee_position()

    def node_name(self, index: int) -> str:
        """The scene name of ``robots[index]``."""
        return self._drawn[index].node.rsplit("/", 1)[-1]

    # ------------------------------------------------------------------ poses over time
    def _robot_commands(self, t: float) -> list[dict]:
        if not self.logs:
            raise ViewerError("no log to show: build the view with logs (or use follow())")
        commands: list[dict] = []
        for drawn, log in zip(self._drawn, self.logs or [], strict=True):
            k = sample_index(log, t)
            placements = drawn.placements(
                float(log.x[k]),
                float(log.y[k]),
                float(log.phi[k]),
                readonly(log.q[k]),
                (float(log.wheel_angles[k, 0]), float(log.wheel_angles[k, 1])),
            )
            commands += drawn.transform_commands(placements)
        for path, times, poses in self._animated:
            k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1))
            commands.append(set_transform_command(path, poses[k]))
        return commands

    def show(self, t: float, shown: dict[str, bool] | None = None) -> None:
        """Draw everything at time ``t`` [s] (the nearest earlier log sample).

        Args:
            t: Time [s].
            shown: Visibility of each piece of trail as last sent; only changes are sent
                (every piece's when ``None``). Updated in place.
        """
        for command in self._robot_commands(t):
            self._recorder.send(command)
        for pieces in self._trails:
            for path, start in pieces:
                visible = start <= t
                if shown is None or shown.get(path) != visible:
                    self._recorder.send(set_property_command(path, "visible", visible))
                    if shown is not None:
                        shown[path] = visible

    def replay(
        self,
        speed: float = 1.0,
        fps: float = 30.0,
        *,
        sleep: Callable[[float], None] = time.sleep,
    ) -> int:
        """Play the logs by sending poses at ``fps``, ``speed`` times faster than real time.

        Useful with a server; ``speed=math.inf`` sends every frame without waiting.

        Returns:
            Number of frames sent.

        Raises:
            InvalidParameter: A non-positive ``speed`` or ``fps``.
        """
        if not (speed > 0):
            raise InvalidParameter("speed", f"must be positive, got {speed}")
        check_fps(fps)
        shown = {path: False for pieces in self._trails for path, _ in pieces}
        start = time.monotonic()
        frames = frame_times(self.duration, fps)
        for t in frames:
            if math.isfinite(speed):
                delay = start + t / speed - time.monotonic()
                if delay > 0:
                    sleep(delay)
            self.show(float(t), shown)
        return len(frames)

    # ------------------------------------------------------------------ animation and export
    def animation_command(self, fps: float = 30.0, *, play: bool = True) -> dict:
        """The meshcat ``set_animation`` command of the logs, decimated to ``fps``.

        One position and one quaternion track (float32) per geometry object, a visibility
        track per piece of end-effector trail and one pair per moving extra object.
        """
        check_fps(fps)
        if not self.logs:
            raise ViewerError("no log to animate: build the view with logs")
        times = frame_times(self.duration, fps)
        animations = [
            clip
            for drawn, log in zip(self._drawn, self.logs, strict=True)
            for clip in robot_clips(drawn, log, times)
        ]
        animations += object_clips(self._animated, times)
        animations += trail_clips(self._trails)
        return {
            "type": "set_animation",
            "path": "",
            "animations": animations,
            "options": {"play": bool(play), "repetitions": 1},
        }

    def upload_animation(self, fps: float = 30.0, *, play: bool = True) -> None:
        """Load the animation into the scene (and the server's): meshcat's panel replays it."""
        self._recorder.send(self.animation_command(fps, play=play))

    def export_html(self, path: str | Path, fps: float = 30.0, *, title: str | None = None) -> Path:
        """Write the scene and its animation to one self-contained HTML file.

        Args:
            path: The ``.html`` file; missing folders are created.
            fps: Animation frame rate [1/s].
            title: Page title (default: the robots' names).

        Returns:
            The path written.

        Raises:
            InvalidParameter: ``path`` cannot be written, or a non-positive ``fps``.
        """
        self.upload_animation(fps)
        title = title or "wmm-pin: " + ", ".join(r.name for r in self.robots)
        return write_html(Path(path), self._recorder.records(), title)

    def commands(self) -> list[bytes]:
        """The recorded scene as packed meshcat commands (what the HTML file replays)."""
        return self._recorder.commands()


def export_html(
    robots: WMM | Sequence[WMM],
    logs: Log | Sequence[Log],
    path: str | Path,
    fps: float = 30.0,
    *,
    title: str | None = None,
    package_dirs: Sequence[str | Path] = (),
) -> Path:
    """Write one self-contained HTML file that replays the run(s) offline.

    The same as ``MeshcatView(robots, logs, package_dirs=...).export_html(path, fps, title=...)``;
    build the view yourself to add objects (a payload, grasp frames) first.

    Raises:
        InvalidParameter: Logs that do not fit the robots, an unwritable ``path``, a
            non-positive ``fps``.
        ViewerError: Meshes that cannot be found.
    """
    check_fps(fps)
    view = MeshcatView(robots, logs, package_dirs=package_dirs)
    return view.export_html(path, fps, title=title)
