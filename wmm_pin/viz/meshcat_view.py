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
(one position and one quaternion track per rigid body, float32, keyframes only where the motion
needs them); it plays on opening, meshcat's "Animations" panel replays it, ``file.html#t=4.5``
opens it paused at 4.5 s. Heavy meshes are drawn through lighter copies
(:mod:`wmm_pin.viz.display_mesh`), each stored once in the page. The camera follows the robots
by default (:mod:`wmm_pin.viz.camera`: ``follow``, ``overview`` or ``fixed``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path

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
    position_clip,
    readonly,
    robot_clips,
    sample_index,
    spheres_at,
    trail_clips,
)
from wmm_pin.viz.camera import (
    SHIFTED,
    VIEW_DIRECTION,
    Camera,
    bounding_sphere,
    camera_commands,
    distance_for,
    framing,
    overview,
    shift_commands,
)
from wmm_pin.viz.drawn_robot import DrawnRobot
from wmm_pin.viz.meshcat_scene import (
    set_property_command,
    set_transform_command,
    write_html,
)
from wmm_pin.viz.scene_objects import SceneObjects
from wmm_pin.viz.scene_parts import floor_grid, path_objects, trail_pieces

__all__ = ["MeshcatView", "export_html"]

#: Rate [1/s] at which the run is sampled to frame the camera.
FRAMING_FPS = 10.0


class MeshcatView(SceneObjects):
    """A Meshcat scene of one robot or several, with their runs.

    Args:
        robots: One robot or a list (a team).
        logs: One :class:`~wmm_pin.log.Log` per robot, or ``None`` (draw the robots only, for
            a :class:`~wmm_pin.viz.live_view.LiveView`).
        server: Also send the scene to this running server (live view).
        package_dirs: Package roots: meshes are read from these and the URDF's folder only.
        camera: How the view is framed: a :class:`~wmm_pin.viz.camera.Camera` or its words
            (``"follow"``, the default; ``"overview"``; ``"fixed X Y Z TX TY TZ"``).

    Raises:
        InvalidParameter: Not one log per robot, or a log that does not fit its robot
            (``logs[i]`` named), or a bad ``camera``.
        ViewerError: A robot's meshes cannot be found. ``MeshRefused``: one may not be read.
    """

    def __init__(
        self,
        robots: WMM | Sequence[WMM],
        logs: Log | Sequence[Log] | None = None,
        *,
        server: object | None = None,
        package_dirs: Sequence[str | Path] = (),
        camera: Camera | str | None = None,
    ) -> None:
        """Build the scene; the robots are drawn at their first logged pose."""
        self.framing = camera if isinstance(camera, Camera) else Camera.parse(camera)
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
        super().__init__(server)
        #: (target, position) of the camera in the world [m] at time 0, once set.
        self.camera: tuple[np.ndarray, np.ndarray] | None = None
        self._follow: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # t, targets, d
        self._drawn: list[DrawnRobot] = []
        names: set[str] = set()
        for i, robot in enumerate(self.robots):
            name = robot.name if robot.name not in names else f"{robot.name}_{i}"
            names.add(name)
            self._drawn.append(DrawnRobot(robot, self._vis, f"wmm/robots/{name}", package_dirs))
        self._trails: list[list[tuple[str, float]]] = []  # per robot: (path, visible from)
        logs_xy = [(log.x, log.y) for log in self.logs or []]
        xs = np.concatenate([x for x, _ in logs_xy] or [np.zeros(1)])
        ys = np.concatenate([y for _, y in logs_xy] or [np.zeros(1)])
        self._vis["wmm/floor"].set_object(floor_grid(xs, ys))
        self._recorder.send(set_property_command("/Grid", "visible", False))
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

    def _default_times(self) -> np.ndarray | None:
        return self.logs[0].t if self.logs else None

    def _frame_camera(self) -> None:
        """Frame the camera as :attr:`framing` asks, with the robots and objects drawn so far."""
        self._follow = None
        if self.framing.mode == "fixed":
            self.set_camera(self.framing.target, self.framing.position)  # type: ignore[arg-type]
            return
        logs = self.logs or []
        times = frame_times(self.duration, FRAMING_FPS) if logs else np.zeros(1)
        spheres = [self._spheres(float(t)) for t in times]
        if self.framing.mode == "overview":
            paths = [np.column_stack([log.x, log.y, np.zeros_like(log.x)]) for log in logs]
            paths += [log.ee for log in logs]
            points = np.vstack(paths or [np.zeros((0, 3))])
            self.set_camera(*overview(spheres, points[np.all(np.isfinite(points), axis=1)]))
            return
        targets, distance = framing(spheres)
        self._follow = (times, targets, distance * VIEW_DIRECTION)
        self.set_camera(*self.camera_at(0.0))

    def _spheres(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if self.logs:
            return spheres_at(self._drawn, self.logs, self._animated, t)
        centres, radii = zip(*(d.spheres(d.last_placements()) for d in self._drawn), strict=True)
        return np.vstack(centres), np.concatenate(radii)

    def camera_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(target, position) [m] of the camera at time ``t`` [s] (moving when following)."""
        if self._follow is None:
            if self.camera is None:
                raise ViewerError("the camera is not set yet")
            return self.camera
        times, targets, offset = self._follow
        target = np.array([np.interp(t, times, targets[:, k]) for k in range(3)])
        return target, target + offset

    def set_camera(self, target: npt.ArrayLike, position: npt.ArrayLike) -> None:
        """Point the camera at ``target`` from ``position`` (world coordinates [m]); it stays.

        meshcat 0.3.2's orbit controls always turn about the page's origin, so the scene (the
        ``/meshcat`` tree with the grid and axes) is shifted by ``-target`` instead.
        """
        self.camera = (np.asarray(target, dtype=float), np.asarray(position, dtype=float))
        for command in camera_commands(*self.camera):
            self._recorder.send(command)

    def frame_live(self) -> None:
        """Frame the robots as last drawn (the live view calls it after each frame).

        ``follow`` centres them, at a distance set by the first frame; ``overview`` frames
        the first frame once; ``fixed`` was set at construction.
        """
        if self.framing.mode == "fixed" or (self.framing.mode == "overview" and self.camera):
            return
        if self.framing.mode == "overview":
            self.set_camera(*overview([self._spheres(0.0)], np.zeros((0, 3))))
            return
        target, radius = bounding_sphere(*self._spheres(0.0))
        if self._follow is None:
            self._follow = (np.zeros(1), target[None], distance_for(radius) * VIEW_DIRECTION)
            self.set_camera(target, target + self._follow[2])
        for command in shift_commands(target):
            self._recorder.send(command)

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
            raise ViewerError("no log to show: build the view with logs (or use LiveView)")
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
        for obj in self._animated:
            commands.append(set_transform_command(obj.path, obj.pose_at(t)))
        if self._follow is not None:
            commands += shift_commands(self.camera_at(t)[0])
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

        One position and one quaternion track (float32, keyframes only where the motion needs
        them) per rigid body and per moving extra object, a visibility track per piece of
        end-effector trail, and the camera's shift when it follows. The camera is framed again
        first, with the objects added since the view was built.
        """
        check_fps(fps)
        if not self.logs:
            raise ViewerError("no log to animate: build the view with logs")
        self._frame_camera()
        times = frame_times(self.duration, fps)
        animations = [
            clip
            for drawn, log in zip(self._drawn, self.logs, strict=True)
            for clip in robot_clips(drawn, log, times)
        ]
        animations += object_clips(self._animated, times)
        animations += trail_clips(self._trails)
        if self._follow is not None:
            shifts = -np.array([self.camera_at(float(t))[0] for t in times])
            animations += [position_clip(node, times, shifts) for node in SHIFTED]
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
    camera: Camera | str | None = None,
) -> Path:
    """Write one self-contained HTML file that replays the run(s) offline.

    The same as ``MeshcatView(robots, logs, package_dirs=..., camera=...).export_html(path, fps,
    title=...)``;
    build the view yourself to add objects (a payload, grasp frames) first.

    Raises:
        InvalidParameter: Logs that do not fit the robots, an unwritable ``path``, a
            non-positive ``fps``.
        ViewerError: Meshes that cannot be found.
    """
    check_fps(fps)
    view = MeshcatView(robots, logs, package_dirs=package_dirs, camera=camera)
    return view.export_html(path, fps, title=title)
