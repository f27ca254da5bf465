r"""The base path of the paper's manoeuvre: a quintic Hermite curve, curvature continuous.

.. math::

    P(u) = H_0 p_0 + H_1 k_0 t_0 + H_2 \kappa_0 k_0^2 n_0 + H_3 \kappa_1 k_1^2 n_1
           + H_4 k_1 t_1 + H_5 p_1, \qquad u \in [0, 1]

(the quintic Hermite basis: :math:`H_0, H_5` carry the end points, :math:`H_1, H_4` the end
tangents, :math:`H_2, H_3` the end second derivatives) with unit tangents :math:`t_0, t_1` along
the initial and final headings and normals :math:`n_0, n_1`, so the unicycle leaves and arrives
driving forward, with curvatures :math:`\kappa_0, \kappa_1` at the ends (0 by default). With
one tangent length k and straight ends, k is chosen to minimise the bending energy
:math:`\int \kappa^2 ds` (the default path); :mod:`wmm_pin.path_shapes` chooses all four
(:math:`k_0, k_1, \kappa_0, \kappa_1`) for a lower peak curvature.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InfeasibleTrajectory

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(6)


def _horner(rows: np.ndarray, u: npt.ArrayLike) -> np.ndarray:
    """Each row's polynomial (coefficients highest power first) at ``u``, shape (rows, ...).

    Horner's rule in place, one buffer per row: the same products and sums, in the same order,
    as ``np.polyval`` (the same floats), without its temporary arrays.
    """
    u = np.asarray(u, dtype=float)
    flat = u.reshape(-1)
    out = np.empty((len(rows), flat.shape[0]))
    for value, coefficients in zip(out, rows, strict=True):  # each a view of a row of out
        value[:] = coefficients[0]
        for c in coefficients[1:]:
            value *= flat
            value += c
    return out.reshape(len(rows), *u.shape)


#: The quintic Hermite basis H_0 .. H_5 (rows), coefficients highest power first: H_0, H_5 weigh
#: the end points, H_1, H_4 the end first derivatives, H_2, H_3 the end second derivatives.
HERMITE_BASIS = np.array(
    [
        [-6.0, 15.0, -10.0, 0.0, 0.0, 1.0],
        [-3.0, 8.0, -6.0, 0.0, 1.0, 0.0],
        [-0.5, 1.5, -1.5, 0.5, 0.0, 0.0],
        [0.5, -1.0, 0.5, 0.0, 0.0, 0.0],
        [-3.0, 7.0, -4.0, 0.0, 0.0, 0.0],
        [6.0, -15.0, 10.0, 0.0, 0.0, 0.0],
    ]
)


def control_points(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    k0: float,
    k1: float,
    kappa0: float,
    kappa1: float,
) -> np.ndarray:
    """The Hermite data (p_0, P'(0), P''(0), P''(1), P'(1), p_1), shape (6, 2).

    P''(u) is along the normal at both ends, so the speed |P'| is stationary there and the
    curvature is kappa (P' x P'' / |P'|^3 = k kappa k^2 / k^3).
    """
    (x0, y0, h0), (x1, y1, h1) = start, goal
    c0, s0, c1, s1 = math.cos(h0), math.sin(h0), math.cos(h1), math.sin(h1)
    a0, a1 = kappa0 * k0 * k0, kappa1 * k1 * k1
    return np.array(
        [
            [x0, y0],
            [k0 * c0, k0 * s0],
            [-a0 * s0, a0 * c0],
            [-a1 * s1, a1 * c1],
            [k1 * c1, k1 * s1],
            [x1, y1],
        ]
    )


class QuinticPath:
    """A planar quintic Hermite curve between two oriented points (see the module docstring).

    Args:
        start: (x, y, heading) at u = 0.
        goal: (x, y, heading) at u = 1.
        tangents: Tangent lengths (k_0, k_1) [m]; with ``None``, one length for both ends,
            chosen by least bending energy.
        end_curvatures: Curvatures (kappa_0, kappa_1) at the ends [1/m].
        table_size: Intervals of the arc-length table.

    Attributes:
        tangents: (k_0, k_1) [m].
        end_curvatures: (kappa_0, kappa_1) [1/m].
        length: Arc length [m].
    """

    def __init__(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        tangents: tuple[float, float] | None = None,
        end_curvatures: tuple[float, float] = (0.0, 0.0),
        table_size: int = 2000,
    ) -> None:
        """Build the curve and its arc-length table."""
        self.start, self.goal = start, goal
        chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
        if chord < 1e-9:
            raise InfeasibleTrajectory("base start and goal coincide: no path to plan")
        self.end_curvatures = (float(end_curvatures[0]), float(end_curvatures[1]))
        if tangents is None:
            candidates = chord * np.linspace(0.3, 2.5, 45)
            energies = [self._bending_energy(k) for k in candidates]
            best = float(candidates[int(np.argmin(energies))])
            tangents = (best, best)
        self.tangents = (float(tangents[0]), float(tangents[1]))
        self._coef = self._coefficients(*self.tangents)
        self._d1 = np.array([np.polyder(c) for c in self._coef])
        self._d2 = np.array([np.polyder(c, 2) for c in self._coef])
        self._d3 = np.array([np.polyder(c, 3) for c in self._coef])
        self._u = np.linspace(0.0, 1.0, table_size + 1)
        speed = np.hypot(*self.d1(self._u))
        if speed.min() < 1e-6 * chord:
            raise InfeasibleTrajectory(
                "the base path has a cusp (its tangent vanishes): the headings at start and goal "
                "cannot be joined by a forward-driving curve of this family"
            )
        pieces = self._arc(self._u[:-1], self._u[1:])  # the table's intervals at once
        self._s = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self._s[-1])
        x1, y1 = self.d1(self._u)
        self._heading_table = np.unwrap(np.arctan2(y1, x1))

    # polynomial coefficients, highest power first, one row per coordinate
    def _coefficients(self, k0: float, k1: float) -> np.ndarray:
        data = control_points(self.start, self.goal, k0, k1, *self.end_curvatures)
        return (HERMITE_BASIS.T @ data).T

    def _bending_energy(self, k: float) -> float:
        coef = self._coefficients(k, k)
        u = np.linspace(0.0, 1.0, 401)
        d1 = np.array([np.polyval(np.polyder(c), u) for c in coef])
        d2 = np.array([np.polyval(np.polyder(c, 2), u) for c in coef])
        speed = np.hypot(*d1)
        if speed.min() < 1e-9:
            return math.inf
        kappa = (d1[0] * d2[1] - d1[1] * d2[0]) / speed**3
        return float(np.trapezoid(kappa**2 * speed, u))

    def point(self, u: npt.ArrayLike) -> np.ndarray:
        """P(u), shape (2, ...)."""
        return _horner(self._coef, u)

    def d1(self, u: npt.ArrayLike) -> np.ndarray:
        """dP/du, shape (2, ...)."""
        return _horner(self._d1, u)

    def _arc(self, a: float | np.ndarray, b: float | np.ndarray) -> np.ndarray:
        """Arc length from u = a to u = b (Gauss-Legendre), the shape of ``a``."""
        half, mid = 0.5 * (np.asarray(b) - a), 0.5 * (np.asarray(b) + a)
        nodes = mid[..., None] + half[..., None] * _GL_NODES
        speed = np.hypot(*self.d1(nodes))
        return half * (speed @ _GL_WEIGHTS)

    def parameter(self, arc: npt.ArrayLike) -> np.ndarray:
        """The curve parameter u at arc length ``s`` [m] (Newton on the exact arc length)."""
        s = np.clip(np.asarray(arc, dtype=float), 0.0, self.length)
        i = np.clip(np.searchsorted(self._s, s, side="right") - 1, 0, len(self._u) - 2)
        u0, s0 = self._u[i], self._s[i]
        h = self._u[i + 1] - u0
        u = u0 + h * (s - s0) / np.maximum(self._s[i + 1] - s0, 1e-300)
        for _ in range(4):
            u = u - (s0 + self._arc(u0, u) - s) / np.hypot(*self.d1(u))
        return u

    def geometry(self, u: npt.ArrayLike) -> tuple[np.ndarray, ...]:
        """Position, heading, curvature and d(curvature)/ds at parameter u.

        Returns:
            (x, y, heading, kappa [1/m], dkappa_ds [1/m^2]), each shaped like ``u``.
        """
        u = np.asarray(u, dtype=float)
        x, y = self.point(u)
        (x1, y1), (x2, y2) = self.d1(u), _horner(self._d2, u)
        x3, y3 = _horner(self._d3, u)
        speed2 = x1 * x1 + y1 * y1
        speed = np.sqrt(speed2)
        cross = x1 * y2 - y1 * x2
        kappa = cross / speed**3
        dcross = x1 * y3 - y1 * x3
        dspeed2 = 2.0 * (x1 * x2 + y1 * y2)
        dkappa_du = dcross / speed**3 - 1.5 * cross * dspeed2 / speed**5
        raw = np.arctan2(y1, x1)
        # continuous heading: the raw angle moved by the 2 pi multiple the table says
        table = np.interp(u, self._u, self._heading_table)
        heading = raw + 2.0 * np.pi * np.round((table - raw) / (2.0 * np.pi))
        return x, y, heading, kappa, dkappa_du / speed

    def max_curvature(self) -> float:
        """Largest |kappa| over the path, from the arc-length table [1/m]."""
        return float(np.abs(self.geometry(self._u)[3]).max())
