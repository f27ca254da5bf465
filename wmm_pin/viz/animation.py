"""The pieces of a Meshcat animation: frame times, tracks of the robots, objects and trails."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from wmm_pin.errors import InvalidParameter
from wmm_pin.log import Log
from wmm_pin.robot import WMM
from wmm_pin.viz.drawn_robot import DrawnRobot
from wmm_pin.viz.meshcat_scene import f32


def sample_index(log: Log, t: float) -> int:
    """Index of the last sample of ``log`` at or before ``t`` [s]."""
    k = int(np.searchsorted(log.t, t + 1e-9, side="right")) - 1
    return min(max(k, 0), log.t.shape[0] - 1)


#: Highest frame rate of an animation or a live view [1/s].
MAX_FPS = 240.0
#: Most frames in one animation.
MAX_FRAMES = 200_000


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Times of an animation of ``duration`` [s] at ``fps``, the end included [s].

    Raises:
        InvalidParameter: More than :data:`MAX_FRAMES` frames (field ``fps``).
    """
    frames = duration * fps
    if not frames <= MAX_FRAMES:
        raise InvalidParameter(
            "fps",
            f"{fps:g} frames per second over {duration:g} s make more than {MAX_FRAMES} frames; "
            "lower the frame rate",
        )
    count = int(math.floor(frames + 1e-9)) + 1
    times = np.arange(count) / fps
    if times[-1] < duration - 1e-9:
        times = np.append(times, duration)
    return times


def robot_clips(drawn: DrawnRobot, log: Log, times: np.ndarray) -> list[dict]:
    """One position and one quaternion track (float32) per geometry object of a robot."""
    n_geom = len(drawn.paths)
    positions = np.empty((n_geom, len(times), 3))
    quaternions = np.empty((n_geom, len(times), 4))
    for j, t in enumerate(times):
        k = sample_index(log, t)
        placements = drawn.placements(
            float(log.x[k]),
            float(log.y[k]),
            float(log.phi[k]),
            readonly(log.q[k]),
            (float(log.wheel_angles[k, 0]), float(log.wheel_angles[k, 1])),
        )
        for g, placement in enumerate(placements):
            positions[g, j] = placement.translation
            quaternions[g, j] = pin.Quaternion(placement.rotation).coeffs()
    return [clip(path, times, positions[g], quaternions[g]) for g, path in enumerate(drawn.paths)]


def object_clips(
    animated: list[tuple[str, np.ndarray, np.ndarray]], times: np.ndarray
) -> list[dict]:
    """Tracks of the moving extra objects: (scene path, their times, ``object_to_world``)."""
    clips = []
    for path, obj_times, poses in animated:
        idx = np.clip(np.searchsorted(obj_times, times, side="right") - 1, 0, len(poses) - 1)
        sel = poses[idx]
        quats = np.array([pin.Quaternion(m[:3, :3]).coeffs() for m in sel])
        clips.append(clip(path, times, sel[:, :3, 3], quats))
    return clips


def trail_clips(trails: list[list[tuple[str, float]]]) -> list[dict]:
    """A visibility track per piece of end-effector trail: (scene path, visible from [s])."""
    clips = []
    for pieces in trails:
        for path, start in pieces:
            track = {
                "name": ".visible",
                "type": "bool",
                "times": [0.0, float(max(start, 1e-6))],
                "values": [False, True],
            }
            clips.append({"path": path, "clip": clip_body([track])})
    return clips


def clip_body(tracks: list[dict]) -> dict:
    """A meshcat animation clip of ``tracks``.

    Times are in seconds: three.js divides them by fps, so fps is 1.
    """
    return {"fps": 1, "name": "default", "tracks": tracks}


def clip(path: str, times: np.ndarray, positions: np.ndarray, quaternions: np.ndarray) -> dict:
    """The clip moving the scene node ``path`` through ``positions`` and ``quaternions``."""
    tracks = [
        {"name": ".position", "type": "vector3", "times": f32(times), "values": f32(positions)},
        {
            "name": ".quaternion",
            "type": "quaternion",
            "times": f32(times),
            "values": f32(quaternions),
        },
    ]
    return {"path": path, "clip": clip_body(tracks)}


def check_fps(fps: float) -> float:
    """``fps`` as a float in (0, :data:`MAX_FPS`], or :class:`InvalidParameter` naming ``fps``."""
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise InvalidParameter("fps", f"expected a number, got {fps!r}") from None
    if not (math.isfinite(value) and 0 < value <= MAX_FPS):
        raise InvalidParameter("fps", f"must be in (0, {MAX_FPS}], got {fps}")
    return value


def check_logs(robots: list[WMM], logs: list[Log]) -> None:
    """Raise :class:`InvalidParameter` unless there is one log per robot that fits it."""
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
        poses = (log.t, log.x, log.y, log.phi, log.q)
        if not all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in poses):
            raise InvalidParameter(field, "has non-finite times, poses or joint positions")
        name = log.meta.get("robot")
        if name is not None and name != robot.name:
            raise InvalidParameter(field, f"is a run of {name!r}, not of {robot.name!r}")


def readonly(q: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``q``."""
    q = np.array(q, dtype=float)
    q.flags.writeable = False
    return q
