r"""The base path of the paper's manoeuvre: a quintic Hermite curve, curvature continuous.

.. math::

    P(u) = H_0(u) p_0 + H_1(u) k t_0 + H_4(u) k t_1 + H_5(u) p_1, \qquad u \in [0, 1]

with unit tangents :math:`t_0, t_1` along the initial and final headings and zero second
derivative at both ends, so the unicycle leaves and arrives driving forward with zero curvature.
The tangent length k is chosen to minimise the bending energy :math:`\int \kappa^2 ds`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InfeasibleTrajectory

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(6)


class QuinticPath:
    """A planar quintic Hermite curve between two oriented points (see the module docstring).

    Args:
        start: (x, y, heading) at u = 0.
        goal: (x, y, heading) at u = 1.
        tangent: Tangent length k [m]; chosen by least bending energy when ``None``.
    """

    def __init__(
        self,
        start: tuple[float, float, float],
        goal: tuple[float, float, float],
        tangent: float | None = None,
        table_size: int = 2000,
    ) -> None:
        """Build the curve and its arc-length table."""
        self.start, self.goal = start, goal
        chord = math.hypot(goal[0] - start[0], goal[1] - start[1])
        if chord < 1e-9:
            raise InfeasibleTrajectory("base start and goal coincide: no path to plan")
        if tangent is None:
            candidates = chord * np.linspace(0.3, 2.5, 45)
            energies = [self._bending_energy(k) for k in candidates]
            tangent = float(candidates[int(np.argmin(energies))])
        self.tangent = tangent
        self._coef = self._coefficients(tangent)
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
        pieces = np.array([self._arc(a, b) for a, b in zip(self._u[:-1], self._u[1:], strict=True)])
        self._s = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self._s[-1])
        x1, y1 = self.d1(self._u)
        self._heading_table = np.unwrap(np.arctan2(y1, x1))

    # polynomial coefficients, highest power first, one row per coordinate
    def _coefficients(self, k: float) -> np.ndarray:
        (x0, y0, h0), (x1, y1, h1) = self.start, self.goal
        basis = {
            "h0": [-6, 15, -10, 0, 0, 1],
            "h1": [-3, 8, -6, 0, 1, 0],
            "h4": [-3, 7, -4, 0, 0, 0],
            "h5": [6, -15, 10, 0, 0, 0],
        }
        rows = []
        for p0, m0, m1, p1 in (
            (x0, math.cos(h0), math.cos(h1), x1),
            (y0, math.sin(h0), math.sin(h1), y1),
        ):
            rows.append(
                p0 * np.array(basis["h0"], float)
                + k * m0 * np.array(basis["h1"], float)
                + k * m1 * np.array(basis["h4"], float)
                + p1 * np.array(basis["h5"], float)
            )
        return np.array(rows)

    def _bending_energy(self, k: float) -> float:
        coef = self._coefficients(k)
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
        return np.array([np.polyval(c, np.asarray(u, dtype=float)) for c in self._coef])

    def d1(self, u: npt.ArrayLike) -> np.ndarray:
        """dP/du, shape (2, ...)."""
        return np.array([np.polyval(c, np.asarray(u, dtype=float)) for c in self._d1])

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
        (x1, y1), (x2, y2) = self.d1(u), np.array([np.polyval(c, u) for c in self._d2])
        x3, y3 = np.array([np.polyval(c, u) for c in self._d3])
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
