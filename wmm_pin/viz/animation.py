"""The pieces of a Meshcat animation: frame times, tracks of the robots, objects and trails."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from wmm_pin.errors import InvalidParameter
from wmm_pin.log import Log
from wmm_pin.robot import WMM
from wmm_pin.viz.meshcat_scene import f32

if TYPE_CHECKING:  # (the viewer's modules load only for a view: a run checks --fps here)
    from wmm_pin.viz.drawn_robot import DrawnRobot

#: Largest error [m] of a position interpolated between kept keyframes.
POSITION_TOL = 1e-3
#: Largest rotation error [rad] of an orientation interpolated between kept keyframes.
ANGLE_TOL = 5e-3
#: Largest rotation [rad] between two kept keyframes (slerp takes the short way).
MAX_KEY_ANGLE = 1.0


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
    """One position and one quaternion track (float32, keyframes only where needed) per body."""
    n_body = len(drawn.paths)
    positions = np.empty((n_body, len(times), 3))
    quaternions = np.empty((n_body, len(times), 4))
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


def object_clips(animated: list[Moving], times: np.ndarray) -> list[dict]:
    """Tracks of the moving extra objects."""
    clips = []
    for obj in animated:
        sel = obj.poses[obj.indices(times)]
        quats = np.array([pin.Quaternion(m[:3, :3]).coeffs() for m in sel])
        clips.append(clip(obj.path, times, sel[:, :3, 3], quats))
    return clips


def spheres_at(
    drawn: list[DrawnRobot], logs: list[Log], animated: list[Moving], t: float
) -> tuple[np.ndarray, np.ndarray]:
    """Spheres bounding every robot and moving object at time ``t`` [s]: centres (K, 3), radii."""
    centres, radii = [], []
    for robot, log in zip(drawn, logs, strict=True):
        k = sample_index(log, t)
        placements = robot.placements(
            float(log.x[k]),
            float(log.y[k]),
            float(log.phi[k]),
            readonly(log.q[k]),
            (float(log.wheel_angles[k, 0]), float(log.wheel_angles[k, 1])),
        )
        c, r = robot.spheres(placements)
        centres.append(c)
        radii.append(r)
    for obj in animated:
        pose = obj.pose_at(t)
        centres.append(pose[None, :3, 3])
        radii.append(np.array([obj.radius]))
    return np.vstack(centres), np.concatenate(radii)


@dataclass(frozen=True)
class Moving:
    """A moving extra object of a view.

    Attributes:
        path: Its scene path.
        times: Shape (N,) [s].
        poses: ``object_to_world`` at ``times``, shape (N, 4, 4).
        radius: A sphere about its origin of this radius [m] holds it.
    """

    path: str
    times: np.ndarray
    poses: np.ndarray
    radius: float

    def indices(self, times: np.ndarray) -> np.ndarray:
        """Index of the pose shown at each of ``times`` [s] (the last at or before)."""
        k = np.searchsorted(self.times, np.asarray(times) + 1e-9, side="right") - 1
        return np.clip(k, 0, len(self.poses) - 1)

    def pose_at(self, t: float) -> np.ndarray:
        """``object_to_world`` (4, 4) shown at time ``t`` [s]."""
        return self.poses[self.indices(np.array([t]))[0]]


def continuous(quaternions: np.ndarray) -> np.ndarray:
    """Quaternions (N, 4) with signs flipped so that neighbours are on the same hemisphere."""
    q = np.array(quaternions, dtype=float)
    flips = np.cumsum(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0) % 2
    q[1:][flips == 1] *= -1.0
    return q


def slerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Row-wise spherical interpolation from ``q0`` to ``q1`` (K, 4) at ``s`` (K,), as three.js.

    The short way round: ``q1`` is negated where the two are on opposite hemispheres.
    """
    dot = np.einsum("ij,ij->i", q0, q1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.clip(np.abs(dot), -1.0, 1.0)
    angle = np.arccos(dot)
    small = angle < 1e-6
    sin = np.where(small, 1.0, np.sin(angle))
    w0 = np.where(small, 1 - s, np.sin((1 - s) * angle) / sin)
    w1 = np.where(small, s, np.sin(s * angle) / sin)
    return w0[:, None] * q0 + w1[:, None] * q1


def keyframes(
    times: np.ndarray,
    positions: np.ndarray,
    quaternions: np.ndarray,
    *,
    position_tol: float = POSITION_TOL,
    angle_tol: float = ANGLE_TOL,
) -> np.ndarray:
    """Indices of the samples a track needs: the others are interpolated from them.

    Between two kept samples three.js interpolates positions linearly and quaternions by
    slerp; a sample is dropped only if that interpolation is within ``position_tol`` [m] and
    ``angle_tol`` [rad] of it. Spans that fail are halved until every span passes (all spans
    of one level checked at once); kept samples are never more than :data:`MAX_KEY_ANGLE` of
    rotation apart.

    Args:
        times: Shape (N,) [s], increasing.
        positions: Shape (N, 3) [m].
        quaternions: Shape (N, 4), (x, y, z, w).
        position_tol: Largest position error [m].
        angle_tol: Largest rotation error [rad].

    Returns:
        Increasing indices, the first and last sample included.
    """
    n = len(times)
    quats = continuous(quaternions)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    starts, ends = np.array([0]), np.array([n - 1])
    while len(starts):
        wide = ends - starts >= 2
        starts, ends = starts[wide], ends[wide]
        if not len(starts):
            break
        lengths = ends - starts - 1
        owner = np.repeat(np.arange(len(starts)), lengths)
        inner = np.arange(lengths.sum()) - np.repeat(np.cumsum(lengths) - lengths, lengths)
        inner += starts[owner] + 1
        a, b = starts[owner], ends[owner]
        s = (times[inner] - times[a]) / np.maximum(times[b] - times[a], 1e-12)
        line = positions[a] + s[:, None] * (positions[b] - positions[a])
        error = np.linalg.norm(positions[inner] - line, axis=1) / position_tol
        dots = np.abs(np.einsum("ij,ij->i", slerp(quats[a], quats[b], s), quats[inner]))
        norms = np.linalg.norm(quats[inner], axis=1)
        error = np.maximum(error, 2 * np.arccos(np.clip(dots / norms, 0.0, 1.0)) / angle_tol)
        worst = np.maximum.reduceat(error, np.cumsum(lengths) - lengths)
        ends_dot = np.abs(np.einsum("ij,ij->i", quats[starts], quats[ends]))
        span = 2 * np.arccos(np.clip(ends_dot, 0.0, 1.0))
        fail = (worst > 1.0) | (span > MAX_KEY_ANGLE)
        middle = (starts[fail] + ends[fail]) // 2
        keep[middle] = True
        starts = np.concatenate([starts[fail], middle])
        ends = np.concatenate([middle, ends[fail]])
    return np.flatnonzero(keep)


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
    """The clip moving the scene node ``path`` through ``positions`` and ``quaternions``.

    Only the samples :func:`keyframes` keeps are stored (one set of times for both tracks).
    """
    kept = keyframes(times, positions, quaternions)
    key_times = f32(times[kept])
    tracks = [
        {
            "name": ".position",
            "type": "vector3",
            "times": key_times,
            "values": f32(positions[kept]),
        },
        {
            "name": ".quaternion",
            "type": "quaternion",
            "times": key_times,
            "values": f32(continuous(quaternions)[kept]),
        },
    ]
    return {"path": path, "clip": clip_body(tracks)}


def position_clip(path: str, times: np.ndarray, positions: np.ndarray) -> dict:
    """The clip moving the scene node ``path`` through ``positions`` [m], its rotation kept."""
    kept = keyframes(times, positions, np.tile([0.0, 0.0, 0.0, 1.0], (len(times), 1)))
    track = {
        "name": ".position",
        "type": "vector3",
        "times": f32(times[kept]),
        "values": f32(positions[kept]),
    }
    return {"path": path, "clip": clip_body([track])}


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
        if max(np.abs(np.asarray(a, dtype=float)).max(initial=0.0) for a in poses[1:]) > 1e6:
            raise InvalidParameter(  # the viewers draw in float32: beyond, poses are coarse or inf
                field, "has poses or joint positions beyond 1e+06 (m or rad)"
            )
        name = log.meta.get("robot")
        if name is not None and name != robot.name:
            raise InvalidParameter(field, f"is a run of {name!r}, not of {robot.name!r}")


def readonly(q: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``q``."""
    q = np.array(q, dtype=float)
    q.flags.writeable = False
    return q
