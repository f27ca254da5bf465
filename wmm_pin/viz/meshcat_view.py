"""Meshcat views of one robot or a team: replay, follow a simulation, export HTML.

A :class:`MeshcatView` replays a :class:`~wmm_pin.log.Log`, follows a running simulation
(:class:`LiveFollower`) or writes a self-contained HTML animation (:func:`export_html`).

The scene is built from each URDF's visual geometry with Pinocchio's ``MeshcatVisualizer``
(meshes resolved from the URDF's folder, the given package folders and example-robot-data's):
the robots with their wheels turning, the desired base path (a ribbon on the ground), the desired
end-effector path (a line), the real end-effector trail (a line that grows as the robot moves),
and any extra object (:meth:`MeshcatView.add_box`, :meth:`MeshcatView.add_frames`: a payload,
grasp frames). Every command is recorded in a scene tree, as the Meshcat server keeps one, so
:meth:`MeshcatView.export_html` writes a file without any server; with a
:class:`~wmm_pin.viz.meshcat_server.MeshcatServer` the same commands are also sent live.

The HTML file holds meshcat's viewer script, then the scene and a meshcat animation clip (one
position and one quaternion track per moving geometry, decimated to ``fps``, float32 arrays)
as a gzip-compressed, base64-encoded stream of msgpack commands that the page inflates with the
browser's ``DecompressionStream``. Each mesh file is in the stream once, however many links or
robots use it (large values go to a table of blobs), and the clip holds poses only. The page
plays the animation on opening; meshcat's "Animations" panel has play, pause, reset, a time
slider and the playback speed. ``file.html#t=4.5`` opens it paused at 4.5 s.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import numpy.typing as npt
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from wmm_pin.errors import InvalidParameter, ViewerError
from wmm_pin.log import Log
from wmm_pin.robot import WMM
from wmm_pin.state import State
from wmm_pin.viz.meshcat_scene import (
    SceneRecorder,
    f32,
    set_property_command,
    set_transform_command,
    write_html,
)

logger = logging.getLogger(__name__)

__all__ = ["LiveFollower", "MeshcatView", "export_html"]

#: Colours (0xRRGGBB) of the drawn paths.
BASE_PATH_COLOR = 0x2B6CB0
EE_PATH_COLOR = 0x2F9E44
EE_TRAIL_COLOR = 0xD62828
#: Width of the desired base path ribbon [m].
BASE_PATH_WIDTH = 0.02
#: The end-effector trail becomes visible in pieces of this duration [s].
TRAIL_PIECE = 0.25


# ---------------------------------------------------------------------------- one drawn robot
class _DrawnRobot:
    """A robot's visual geometry in the scene and the poses of its geometry objects."""

    def __init__(
        self,
        robot: WMM,
        vis: meshcat.Visualizer,
        node: str,
        package_dirs: Sequence[str],
    ) -> None:
        self.robot = robot
        self.node = node
        self.model = robot.full_model
        self.data = self.model.createData()
        geometry = _visual_geometry(robot, package_dirs)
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


def _package_dirs(robot: WMM, extra: Sequence[str | Path]) -> list[str]:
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


def _visual_geometry(robot: WMM, package_dirs: Sequence[str | Path]) -> pin.GeometryModel:
    dirs = _package_dirs(robot, package_dirs)
    try:
        return pin.buildGeomFromUrdfString(robot.full_model, robot.info.xml, pin.VISUAL, None, dirs)
    except (RuntimeError, ValueError) as exc:
        raise ViewerError(
            f"{robot.source}: cannot load the visual geometry ({exc}); searched {dirs}, pass "
            "package_dirs= for package:// meshes"
        ) from None


# ---------------------------------------------------------------------------- the view
class MeshcatView:
    """A Meshcat scene of one robot or several, with their runs.

    Args:
        robots: One robot or a list (a team).
        logs: One :class:`~wmm_pin.log.Log` per robot, or ``None`` (draw the robots only, for
            :meth:`follow`).
        server: Also send the scene to this running server (live view).
        package_dirs: Folders to resolve ``package://`` meshes from.

    Raises:
        InvalidParameter: Not one log per robot, or a log that does not fit its robot
            (``logs[i]`` named).
        ViewerError: A robot's meshes cannot be found.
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
            _check_logs(self.robots, self.logs)
        self.server = server
        #: (target, position) of the camera in the world [m], once set.
        self.camera: tuple[np.ndarray, np.ndarray] | None = None
        self._recorder = SceneRecorder(forward=server)
        self._vis = meshcat.Visualizer(window=self._recorder)
        self._drawn: list[_DrawnRobot] = []
        names: set[str] = set()
        for i, robot in enumerate(self.robots):
            name = robot.name if robot.name not in names else f"{robot.name}_{i}"
            names.add(name)
            self._drawn.append(_DrawnRobot(robot, self._vis, f"wmm/robots/{name}", package_dirs))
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

    def _draw_paths(self, drawn: _DrawnRobot, log: Log) -> None:
        base = f"wmm/paths/{drawn.node.rsplit('/', 1)[-1]}"
        xy = np.column_stack([log.x_d, log.y_d])
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if len(xy) >= 2:
            self._vis[f"{base}/base_desired"].set_object(
                _ribbon(_thin(xy), BASE_PATH_WIDTH, 0.002),
                mg.MeshLambertMaterial(color=BASE_PATH_COLOR, opacity=0.8, transparent=True),
            )
        ee_d = log.ee_d[np.all(np.isfinite(log.ee_d), axis=1)]
        if len(ee_d) >= 2:
            self._vis[f"{base}/ee_desired"].set_object(
                mg.Line(mg.PointsGeometry(_thin(ee_d).T), mg.LineBasicMaterial(color=EE_PATH_COLOR))
            )
        pieces: list[tuple[str, float]] = []
        stride = max(1, int(round(TRAIL_PIECE / max(_dt(log), 1e-9))))
        for k, start in enumerate(range(0, log.steps, stride)):
            stop = min(start + stride, log.steps)
            points = log.ee[start : stop + 1 : max(1, stride // 8)]
            points = np.vstack([points, log.ee[stop]])
            path = f"{base}/ee_trail/{k:04d}"
            self._vis[path].set_object(
                mg.Line(mg.PointsGeometry(points.T), mg.LineBasicMaterial(color=EE_TRAIL_COLOR))
            )
            self._recorder.send(set_property_command(f"/meshcat/{path}", "visible", False))
            pieces.append((f"/meshcat/{path}", float(log.t[stop])))
        self._trails.append(pieces)

    def _frame_camera(self) -> None:
        xs = np.concatenate([np.r_[log.x, log.x_d] for log in self.logs or []])
        ys = np.concatenate([np.r_[log.y, log.y_d] for log in self.logs or []])
        xs, ys = xs[np.isfinite(xs)], ys[np.isfinite(ys)]
        centre = np.array([0.5 * (xs.min() + xs.max()), 0.5 * (ys.min() + ys.max()), 0.0])
        extent = max(xs.max() - xs.min(), ys.max() - ys.min(), 1.0)
        self.set_camera(centre, centre + np.array([0.1, -0.65, 0.65]) * extent)

    def set_camera(self, target: npt.ArrayLike, position: npt.ArrayLike) -> None:
        """Point the camera at ``target`` from ``position`` (world coordinates [m]).

        meshcat 0.3.2's orbit controls always turn about the page's origin, so the scene (the
        ``/meshcat`` tree with the grid and axes) is shifted by ``-target`` instead.
        """
        target = np.asarray(target, dtype=float)
        offset = np.asarray(position, dtype=float) - target
        self.camera = (target.copy(), target + offset)
        shift = np.eye(4)
        shift[:3, 3] = -target
        for node in ("/meshcat", "/Grid", "/Axes"):
            self._recorder.send(set_transform_command(node, shift))
        # The camera lives in a y-up frame: world (x, y, z) is (x, z, -y) there.
        self._recorder.send(
            set_property_command(
                "/Cameras/default/rotated/<object>",
                "position",
                [float(offset[0]), float(offset[2]), float(-offset[1])],
            )
        )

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
        triad = mg.LineSegments(
            mg.PointsGeometry(
                position=np.array(
                    [[0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]], dtype=float
                ).T
                * length,
                color=np.array(
                    [[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1]], dtype=float
                ).T,
            ),
            mg.LineBasicMaterial(vertexColors=True),
        )
        self._add_object(name, triad, None, poses, times)

    def _add_object(self, name, geometry, material, poses, times) -> None:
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

    # ------------------------------------------------------------------ poses over time
    def _robot_commands(self, t: float) -> list[dict]:
        if not self.logs:
            raise ViewerError("no log to show: build the view with logs (or use follow())")
        commands: list[dict] = []
        for drawn, log in zip(self._drawn, self.logs or [], strict=True):
            k = _index(log, t)
            placements = drawn.placements(
                float(log.x[k]),
                float(log.y[k]),
                float(log.phi[k]),
                _readonly(log.q[k]),
                (float(log.wheel_angles[k, 0]), float(log.wheel_angles[k, 1])),
            )
            commands += drawn.transform_commands(placements)
        for path, times, poses in self._animated:
            k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1))
            commands.append(set_transform_command(path, poses[k]))
        return commands

    def show(self, t: float) -> None:
        """Draw everything at time ``t`` [s] (the nearest earlier log sample)."""
        for command in self._robot_commands(t):
            self._recorder.send(command)
        for pieces in self._trails:
            for path, start in pieces:
                self._recorder.send(set_property_command(path, "visible", start <= t))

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
        _check_fps(fps)
        shown = {path: False for pieces in self._trails for path, _ in pieces}
        start = time.monotonic()
        frames = _frame_times(self.duration, fps)
        for t in frames:
            if math.isfinite(speed):
                delay = start + t / speed - time.monotonic()
                if delay > 0:
                    sleep(delay)
            for command in self._robot_commands(float(t)):
                self._recorder.send(command)
            for pieces in self._trails:
                for path, begin in pieces:
                    if begin <= t and not shown[path]:
                        shown[path] = True
                        self._recorder.send(set_property_command(path, "visible", True))
        return len(frames)

    def follow(
        self,
        controller: object,
        robot: int = 0,
        *,
        fps: float = 30.0,
        speed: float | None = 1.0,
    ) -> LiveFollower:
        """A controller that draws ``robots[robot]`` as a simulation runs it.

        See :class:`LiveFollower`.
        """
        return LiveFollower(self, controller, robot, fps=fps, speed=speed)

    # ------------------------------------------------------------------ animation and export
    def animation_command(self, fps: float = 30.0, *, play: bool = True) -> dict:
        """The meshcat ``set_animation`` command of the logs, decimated to ``fps``.

        One position and one quaternion track (float32) per geometry object, a visibility
        track per piece of end-effector trail and one pair per moving extra object.
        """
        _check_fps(fps)
        if not self.logs:
            raise ViewerError("no log to animate: build the view with logs")
        times = _frame_times(self.duration, fps)
        animations = []
        for drawn, log in zip(self._drawn, self.logs, strict=True):
            n_geom = len(drawn.paths)
            positions = np.empty((n_geom, len(times), 3))
            quaternions = np.empty((n_geom, len(times), 4))
            for j, t in enumerate(times):
                k = _index(log, t)
                placements = drawn.placements(
                    float(log.x[k]),
                    float(log.y[k]),
                    float(log.phi[k]),
                    _readonly(log.q[k]),
                    (float(log.wheel_angles[k, 0]), float(log.wheel_angles[k, 1])),
                )
                for g, placement in enumerate(placements):
                    positions[g, j] = placement.translation
                    quaternions[g, j] = pin.Quaternion(placement.rotation).coeffs()
            for g, path in enumerate(drawn.paths):
                animations.append(_clip(path, times, positions[g], quaternions[g]))
        for path, obj_times, poses in self._animated:
            idx = np.clip(np.searchsorted(obj_times, times, side="right") - 1, 0, len(poses) - 1)
            sel = poses[idx]
            quats = np.array([pin.Quaternion(m[:3, :3]).coeffs() for m in sel])
            animations.append(_clip(path, times, sel[:, :3, 3], quats))
        for pieces in self._trails:
            for path, start in pieces:
                track = {
                    "name": ".visible",
                    "type": "bool",
                    "times": [0.0, float(max(start, 1e-6))],
                    "values": [False, True],
                }
                animations.append({"path": path, "clip": _clip_body([track])})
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


class LiveFollower:
    """A controller wrapper that draws its robot in a :class:`MeshcatView` while it runs.

    Pass it to :func:`~wmm_pin.sim.simulate` instead of the controller; it forwards ``reset``,
    ``command`` and every other attribute (``period``, ``diagnostics``...) to the wrapped one,
    and every ``1 / fps`` of simulated time draws the pose it is given (the true pose unless
    :class:`~wmm_pin.sim.SimOptions` add encoders or noise) with the end-effector trail so far.
    With ``speed`` set, it also waits so the run goes no faster than ``speed`` times real time.
    The simulator's loop is unchanged; the run's ``log.meta["controller"]`` names this class.

    Attributes:
        controller: The wrapped controller.
        frames: Number of frames drawn.
    """

    def __init__(
        self,
        view: MeshcatView,
        controller: object,
        robot: int = 0,
        *,
        fps: float = 30.0,
        speed: float | None = 1.0,
    ) -> None:
        """Wrap ``controller``; ``robot`` indexes ``view.robots``."""
        if not 0 <= robot < len(view.robots):
            raise InvalidParameter("robot", f"expected 0..{len(view.robots) - 1}, got {robot}")
        if speed is not None and not speed > 0:
            raise InvalidParameter("speed", f"must be positive or None, got {speed}")
        self.controller = controller
        self.frames = 0
        self._view = view
        self._drawn = view._drawn[robot]
        self._period = 1.0 / _check_fps(fps)
        self._speed = speed
        self._next = 0.0
        self._wall0 = 0.0
        self._last: tuple[float, float, float] | None = None
        self._wheels = [0.0, 0.0]
        self._trail: list[np.ndarray] = []
        self._trail_path = f"wmm/live/{self._drawn.node.rsplit('/', 1)[-1]}/ee_trail"

    def __getattr__(self, name: str) -> object:
        """Everything else comes from the wrapped controller."""
        try:
            controller = self.__dict__["controller"]
        except KeyError:
            raise AttributeError(name) from None
        return getattr(controller, name)

    def reset(self, state: State, reference: object) -> None:
        """Reset the wrapped controller and draw the first pose."""
        self.controller.reset(state, reference)  # type: ignore[attr-defined]
        self._next, self._wall0, self._last = 0.0, time.monotonic(), None
        self._wheels, self._trail = [0.0, 0.0], []
        self._draw(0.0, state)

    def command(self, t: float, state: State, reference: object) -> object:
        """The wrapped controller's command; draws first when a frame is due."""
        if t >= self._next - 1e-9:
            self._draw(t, state)
        return self.controller.command(t, state, reference)  # type: ignore[attr-defined]

    def _draw(self, t: float, state: State) -> None:
        robot = self._drawn.robot
        if self._last is not None:  # wheel angles from the base motion since the last frame
            x0, y0, phi0 = self._last
            ahead = math.cos(phi0) * (state.x - x0) + math.sin(phi0) * (state.y - y0)
            turn = state.phi - phi0
            b, r = robot.base.half_track, robot.base.wheel_radius
            self._wheels[0] += (ahead - b * turn) / r
            self._wheels[1] += (ahead + b * turn) / r
        self._last = (state.x, state.y, state.phi)
        placements = self._drawn.placements(
            state.x, state.y, state.phi, state.q, (self._wheels[0], self._wheels[1])
        )
        for command in self._drawn.transform_commands(placements):
            self._view._recorder.send(command)
        self._trail.append(self._drawn.ee_position())
        if len(self._trail) >= 2:
            self._view._vis[self._trail_path].set_object(
                mg.Line(
                    mg.PointsGeometry(np.array(self._trail).T),
                    mg.LineBasicMaterial(color=EE_TRAIL_COLOR),
                )
            )
        self.frames += 1
        while self._next <= t + 1e-9:
            self._next += self._period
        if self._speed is not None:
            delay = self._wall0 + t / self._speed - time.monotonic()
            if delay > 0:
                time.sleep(delay)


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

    For extra objects (a payload, grasp frames) build a :class:`MeshcatView`, call
    :meth:`MeshcatView.add_box` / :meth:`MeshcatView.add_frames`, then
    :meth:`MeshcatView.export_html`.

    Args:
        robots: One robot or a team.
        logs: One log per robot.
        path: The ``.html`` file to write.
        fps: Animation frame rate [1/s]; the logs are decimated to it.
        title: Page title.
        package_dirs: Folders to resolve ``package://`` meshes from.

    Returns:
        The path written.

    Raises:
        InvalidParameter: Logs that do not fit the robots, an unwritable ``path``, a
            non-positive ``fps``.
        ViewerError: Meshes that cannot be found.
    """
    _check_fps(fps)
    view = MeshcatView(robots, logs, package_dirs=package_dirs)
    return view.export_html(path, fps, title=title)


# ---------------------------------------------------------------------------- helpers
def _check_fps(fps: float) -> float:
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise InvalidParameter("fps", f"expected a number, got {fps!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise InvalidParameter("fps", f"must be positive, got {fps}")
    return value


def _check_logs(robots: list[WMM], logs: list[Log]) -> None:
    if len(logs) != len(robots):
        raise InvalidParameter("logs", f"got {len(logs)} logs for {len(robots)} robots")
    for i, (robot, log) in enumerate(zip(robots, logs, strict=True)):
        field = f"logs[{i}]"
        if not isinstance(log, Log):
            raise InvalidParameter(field, f"expected a Log, got {type(log)!r}")
        if log.t.shape[0] < 1:
            raise InvalidParameter(field, "is empty")
        if log.q.ndim != 2 or log.q.shape[1] != robot.n_arm:
            raise InvalidParameter(
                field,
                f"has {log.q.shape[1] if log.q.ndim == 2 else '?'} arm joint columns, robot "
                f"{robot.name!r} has {robot.n_arm}",
            )
        name = log.meta.get("robot")
        if name is not None and name != robot.name:
            raise InvalidParameter(field, f"is a run of {name!r}, not of {robot.name!r}")


def _dt(log: Log) -> float:
    return float(log.t[1] - log.t[0]) if log.t.shape[0] > 1 else 1.0


def _index(log: Log, t: float) -> int:
    """Index of the last sample at or before ``t``."""
    k = int(np.searchsorted(log.t, t + 1e-9, side="right")) - 1
    return min(max(k, 0), log.t.shape[0] - 1)


def _readonly(q: np.ndarray) -> np.ndarray:
    q = np.array(q, dtype=float)
    q.flags.writeable = False
    return q


def _frame_times(duration: float, fps: float) -> np.ndarray:
    count = int(math.floor(duration * fps + 1e-9)) + 1
    times = np.arange(count) / fps
    if times[-1] < duration - 1e-9:
        times = np.append(times, duration)
    return times


def _thin(points: np.ndarray, max_points: int = 2000) -> np.ndarray:
    """Every k-th point (keeping the last) so a path has at most ``max_points``."""
    stride = max(1, int(math.ceil(len(points) / max_points)))
    return np.vstack([points[::stride], points[-1:]])


def _ribbon(xy: np.ndarray, width: float, z: float) -> mg.TriangularMeshGeometry:
    """A flat strip of ``width`` [m] along the polyline ``xy`` at height ``z``."""
    steps = np.gradient(xy, axis=0)
    norms = np.linalg.norm(steps, axis=1, keepdims=True)
    normal = np.column_stack([-steps[:, 1], steps[:, 0]]) / np.where(norms > 0, norms, 1.0)
    left, right = xy + 0.5 * width * normal, xy - 0.5 * width * normal
    n = len(xy)
    vertices = np.empty((2 * n, 3))
    vertices[0::2, :2], vertices[1::2, :2] = left, right
    vertices[:, 2] = z
    i = np.arange(n - 1)
    faces = np.concatenate(
        [
            np.column_stack([2 * i, 2 * i + 1, 2 * i + 2]),
            np.column_stack([2 * i + 1, 2 * i + 3, 2 * i + 2]),
        ]
    )
    return mg.TriangularMeshGeometry(vertices, faces)


def _clip_body(tracks: list[dict]) -> dict:
    # times are in seconds: three.js divides them by fps, so fps is 1.
    return {"fps": 1, "name": "default", "tracks": tracks}


def _clip(path: str, times: np.ndarray, positions: np.ndarray, quaternions: np.ndarray) -> dict:
    tracks = [
        {"name": ".position", "type": "vector3", "times": f32(times), "values": f32(positions)},
        {
            "name": ".quaternion",
            "type": "quaternion",
            "times": f32(times),
            "values": f32(quaternions),
        },
    ]
    return {"path": path, "clip": _clip_body(tracks)}
