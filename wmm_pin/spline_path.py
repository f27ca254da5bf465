"""A cubic spline through waypoints, parametrised by arc length, and waypoint files.

:class:`SplinePath` is the end-effector path of :func:`wmm_pin.ee_paths.spline`; a CSV file of
``x,y,z`` rows gives its waypoints (:func:`read_waypoints`). A spline that turns back on itself
(a cusp: its direction reverses at a point, as along ``A, B, A``) is refused: no finite
acceleration follows it, and its tangent there is 0 / 0.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InvalidParameter

#: Largest waypoint coordinate [m] (1000 km: anything beyond is a mistake, and overflows).
MAX_COORDINATE = 1e6
#: Largest waypoint file [bytes].
MAX_WAYPOINT_BYTES = 16 * 1024 * 1024
#: Most waypoints of a spline path (its arc-length table holds 64 points per segment).
MAX_WAYPOINTS = 10_000
#: Least |dp/du| of a spline path in its chord-length parameter u (1 on a straight segment):
#: slower, the path turns back on itself (a cusp, where its direction reverses at a point).
MIN_PARAMETRIC_SPEED = 1e-3


class SplinePath:
    """A C2 cubic spline through waypoints, reparametrised by arc length.

    The spline is a natural cubic spline in the chord-length parameter; the arc length is tabulated
    on a fine grid (Simpson's rule) and inverted by interpolation and Newton steps.
    """

    def __init__(self, waypoints: npt.ArrayLike, samples_per_segment: int = 64) -> None:
        """Build the spline.

        Args:
            waypoints: Shape (k, 3), k >= 2, consecutive points distinct [m].
            samples_per_segment: Grid resolution of the arc-length table.

        Raises:
            InvalidParameter: Fewer than two points or more than :data:`MAX_WAYPOINTS`,
                repeated points, non-finite values, or a spline that turns back on itself
                (slower than :data:`MIN_PARAMETRIC_SPEED`) (field ``waypoints``).
        """
        from scipy.interpolate import CubicSpline

        try:
            points = np.array(waypoints, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameter("waypoints", "expected a (k, 3) array of numbers") from None
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 2:
            raise InvalidParameter("waypoints", f"expected shape (k >= 2, 3), got {points.shape}")
        if points.shape[0] > MAX_WAYPOINTS:
            raise InvalidParameter(
                "waypoints", f"{points.shape[0]} points, more than {MAX_WAYPOINTS}"
            )
        if not np.all(np.abs(points) <= MAX_COORDINATE):
            raise InvalidParameter("waypoints", f"must be finite and within {MAX_COORDINATE:g} m")
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if np.any(chords < 1e-9):
            raise InvalidParameter("waypoints", "two consecutive waypoints are equal")
        self.waypoints = points
        knots = np.concatenate([[0.0], np.cumsum(chords)])
        bc = "natural" if points.shape[0] > 2 else "not-a-knot"
        self._spline = CubicSpline(knots, points, bc_type=bc)
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        grid = np.concatenate(
            [
                np.linspace(a, b, samples_per_segment, endpoint=False)
                for a, b in zip(knots[:-1], knots[1:], strict=True)
            ]
            + [knots[-1:]]
        )
        speed = np.linalg.norm(self._d1(grid), axis=1)
        mids = 0.5 * (grid[:-1] + grid[1:])
        mid_speed = np.linalg.norm(self._d1(mids), axis=1)
        slowest, at = _least_speed(self._d1, grid, speed)
        if slowest < MIN_PARAMETRIC_SPEED:
            near = int(np.argmin(np.abs(knots - at)))
            raise InvalidParameter(
                "waypoints",
                f"the path turns back on itself near waypoint {near} (counting from 0): its "
                "direction reverses at a point, which no finite acceleration follows",
            )
        pieces = np.diff(grid) / 6.0 * (speed[:-1] + 4.0 * mid_speed + speed[1:])
        self._grid = grid
        self._arc = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self._arc[-1])

    def _arc_at(self, u: float) -> float:
        """Arc length at parameter u: the table up to the grid point below, then Simpson."""
        i = int(np.clip(np.searchsorted(self._grid, u) - 1, 0, self._grid.size - 2))
        a = self._grid[i]
        nodes = np.array([a, 0.5 * (a + u), u])
        speeds = np.linalg.norm(self._d1(nodes), axis=1)
        return float(self._arc[i] + (u - a) / 6.0 * (speeds[0] + 4.0 * speeds[1] + speeds[2]))

    def point(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :class:`Path3`."""
        s = min(max(s, 0.0), self.length)
        u = float(np.interp(s, self._arc, self._grid))
        for _ in range(3):  # Newton on arc(u) = s
            speed = float(np.linalg.norm(self._d1(u)))
            u = float(np.clip(u + (s - self._arc_at(u)) / speed, self._grid[0], self._grid[-1]))
        d1, d2 = self._d1(u), self._d2(u)
        speed = float(np.linalg.norm(d1))
        tangent = d1 / speed
        curvature = (d2 - d2.dot(tangent) * tangent) / speed**2
        return self._spline(u), tangent, curvature


#: Most local minima of a spline's speed refined when looking for a cusp (the least ones).
MINIMA_REFINED = 256


def _least_speed(d1: Any, grid: np.ndarray, speed: np.ndarray) -> tuple[float, float]:
    """The least |dp/du| of a spline (``d1`` its derivative) and the u where it is.

    Each local minimum of ``speed`` (|d1| on ``grid``) is refined by a golden-section search
    between its neighbours, all at once: a cusp between grid points is found too. Only the
    :data:`MINIMA_REFINED` least are (a straight line at constant speed made every point a
    minimum: 7 s for 10,000 waypoints), and a plateau counts once (strictly lower on its left).
    """
    inner = 1 + np.flatnonzero((speed[1:-1] < speed[:-2]) & (speed[1:-1] <= speed[2:]))
    if inner.size > MINIMA_REFINED:
        inner = inner[np.argpartition(speed[inner], MINIMA_REFINED)[:MINIMA_REFINED]]
    index = np.concatenate([[0], inner, [grid.size - 1]])
    lo = grid[np.maximum(index - 1, 0)]
    hi = grid[np.minimum(index + 1, grid.size - 1)]
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(60):  # 0.618^60: a bracket of 1e-13 of a grid step
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        left = np.linalg.norm(d1(a), axis=1) < np.linalg.norm(d1(b), axis=1)
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
    u = np.concatenate([0.5 * (lo + hi), grid])
    speeds = np.linalg.norm(d1(u), axis=1)
    k = int(np.argmin(speeds))
    return float(speeds[k]), float(u[k])


def read_waypoints(path: str | Path) -> np.ndarray:
    """Waypoints from a CSV file: one ``x,y,z`` row each [m]; a header row is skipped.

    Raises:
        InvalidParameter: Missing file, a row that is not three numbers, more than
            :data:`MAX_WAYPOINTS` rows (field ``waypoints``).
    """
    file = Path(path)
    if not os.path.isfile(file):  # False, not OSError, for a name too long
        raise InvalidParameter("waypoints", f"file not found: {file}")
    rows: list[list[float]] = []
    try:
        if file.stat().st_size > MAX_WAYPOINT_BYTES:
            raise InvalidParameter(
                "waypoints", f"{file}: larger than {MAX_WAYPOINT_BYTES} bytes, not a waypoint file"
            )
        text = file.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidParameter("waypoints", f"{file}: not UTF-8 text") from None
    except OSError as exc:
        raise InvalidParameter("waypoints", f"{file}: cannot read ({exc.strerror})") from None
    try:
        table = list(csv.reader(text.splitlines()))
    except csv.Error:  # a NUL byte, a field over the csv module's limit
        raise InvalidParameter("waypoints", f"{file}: not a CSV text file") from None
    for number, row in enumerate(table, start=1):
        cells = [c.strip() for c in row if c.strip()]
        if not cells or cells[0].startswith("#"):
            continue
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not rows and number == 1:
                continue  # header
            raise InvalidParameter(
                "waypoints", f"{file}:{number}: expected x,y,z numbers (the row is not shown)"
            ) from None
        if len(values) != 3:
            raise InvalidParameter(
                "waypoints", f"{file}:{number}: expected x,y,z, got {len(values)} values"
            )
        if len(rows) == MAX_WAYPOINTS:
            raise InvalidParameter("waypoints", f"{file}: more than {MAX_WAYPOINTS} points")
        rows.append(values)
    return np.array(rows, dtype=float).reshape(-1, 3)
