"""Static parts of a run's scene: the desired paths, the end-effector trail, frame triads."""

from __future__ import annotations

import math

import meshcat.geometry as mg
import numpy as np

from wmm_pin.log import Log

#: Colours (0xRRGGBB) of the drawn paths.
BASE_PATH_COLOR = 0x2B6CB0
EE_PATH_COLOR = 0x2F9E44
EE_TRAIL_COLOR = 0xD62828
#: Width of the desired base path ribbon [m].
BASE_PATH_WIDTH = 0.02
#: The end-effector trail becomes visible in pieces of this duration [s].
TRAIL_PIECE = 0.25
#: Floor grid: spacing [m], margin around the run [m] and colour.
GRID_SPACING = 0.5
GRID_MARGIN = 3.0
GRID_COLOR = 0x9AA5B1


def path_objects(log: Log) -> list[tuple[str, mg.Object]]:
    """(name, object) of the desired base path (a ribbon) and end-effector path (a line)."""
    objects: list[tuple[str, mg.Object]] = []
    if log.x_d is not None and log.y_d is not None:
        xy = np.column_stack([log.x_d, log.y_d])
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if len(xy) >= 2:
            material = mg.MeshLambertMaterial(color=BASE_PATH_COLOR, opacity=0.8, transparent=True)
            strip = ribbon(thin(xy), BASE_PATH_WIDTH, 0.002)
            objects.append(("base_desired", mg.Mesh(strip, material)))
    if log.ee_d is not None:
        ee_d = log.ee_d[np.all(np.isfinite(log.ee_d), axis=1)]
        if len(ee_d) >= 2:
            line = mg.Line(
                mg.PointsGeometry(thin(ee_d).T), mg.LineBasicMaterial(color=EE_PATH_COLOR)
            )
            objects.append(("ee_desired", line))
    return objects


def trail_pieces(log: Log) -> list[tuple[mg.Line, float]]:
    """The real end-effector trail in pieces of :data:`TRAIL_PIECE`: (line, visible from [s])."""
    pieces = []
    stride = max(1, int(round(TRAIL_PIECE / max(log.dt, 1e-9))))
    for start in range(0, log.steps, stride):
        stop = min(start + stride, log.steps)
        points = np.vstack([log.ee[start : stop + 1 : max(1, stride // 8)], log.ee[stop]])
        line = mg.Line(mg.PointsGeometry(points.T), mg.LineBasicMaterial(color=EE_TRAIL_COLOR))
        pieces.append((line, float(log.t[stop])))
    return pieces


def floor_grid(xs: np.ndarray, ys: np.ndarray) -> mg.LineSegments:
    """A floor grid of :data:`GRID_SPACING` around the points (``xs``, ``ys``) [m].

    Drawn in pieces one spacing long: headless Chromium's software renderer drops a whole line
    that has an end behind the camera, which for meshcat's own 20 m grid is every line near a
    close camera.
    """
    finite = np.isfinite(xs) & np.isfinite(ys)
    xs, ys = (xs[finite], ys[finite]) if finite.any() else (np.zeros(1), np.zeros(1))
    lo = np.floor((np.array([xs.min(), ys.min()]) - GRID_MARGIN) / GRID_SPACING) * GRID_SPACING
    hi = np.ceil((np.array([xs.max(), ys.max()]) + GRID_MARGIN) / GRID_SPACING) * GRID_SPACING
    gx = np.arange(lo[0], hi[0] + 1e-9, GRID_SPACING)
    gy = np.arange(lo[1], hi[1] + 1e-9, GRID_SPACING)
    a, b = np.meshgrid(gx[:-1], gy, indexing="ij")  # pieces along x at every y
    c, d = np.meshgrid(gx, gy[:-1], indexing="ij")  # pieces along y at every x
    starts = np.vstack([np.column_stack([a.ravel(), b.ravel()]),
                        np.column_stack([c.ravel(), d.ravel()])])  # fmt: skip
    steps = np.vstack([np.tile([GRID_SPACING, 0.0], (a.size, 1)),
                       np.tile([0.0, GRID_SPACING], (c.size, 1))])  # fmt: skip
    ends = np.empty((2 * len(starts), 3))
    ends[0::2, :2], ends[1::2, :2] = starts, starts + steps
    ends[:, 2] = 0.0
    return mg.LineSegments(mg.PointsGeometry(ends.T), mg.LineBasicMaterial(color=GRID_COLOR))


def frame_triad(length: float) -> mg.LineSegments:
    """Coordinate axes of ``length`` [m]: x red, y green, z blue."""
    ends = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]], float)
    colours = np.array([[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1]], float)
    return mg.LineSegments(
        mg.PointsGeometry(position=ends.T * length, color=colours.T),
        mg.LineBasicMaterial(vertexColors=True),
    )


def thin(points: np.ndarray, max_points: int = 2000) -> np.ndarray:
    """Every k-th point (keeping the last) so a path has at most ``max_points``."""
    stride = max(1, int(math.ceil(len(points) / max_points)))
    return np.vstack([points[::stride], points[-1:]])


def ribbon(xy: np.ndarray, width: float, z: float) -> mg.TriangularMeshGeometry:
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
