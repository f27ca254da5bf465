r"""Grasps as stiff springs: the object's equilibrium pose and the internal forces.

Each grasp i is a translational spring of stiffness k_i [N/m] between the end effector's
position p_i and the grasp point g_i(o, psi) = o + R_z(psi) r_i of the object. The object is light
and the robots, position-controlled, are far stiffer than the springs, so the object sits where
the springs balance (quasi-static): at the minimum of their energy

.. math::

    E(o, \psi) = \tfrac12 \sum_i k_i \, \| p_i - o - R_z(\psi) r_i \|^2 ,

which is a weighted least-squares rigid fit with a closed form. With w_i = k_i / \sum k and the
weighted centroids \bar p, \bar r, the centred points a_i = p_i - \bar p, b_i = r_i - \bar r,

.. math::

    \psi = \operatorname{atan2}\Big(\sum_i w_i (a_{i,y} b_{i,x} - a_{i,x} b_{i,y}),
                                    \sum_i w_i (a_{i,x} b_{i,x} + a_{i,y} b_{i,y})\Big),
    \qquad o = \bar p - R_z(\psi) \bar r .

At the equilibrium the spring forces on the object, f_i = k_i (p_i - g_i), have zero sum and zero
moment about the vertical (dE/do = 0, dE/dpsi = 0): they are all internal, what the grasps exert
against each other (the moments about horizontal axes are taken by the level object and are not
modelled). Their component along the outward direction from the object's origin to the grasp,
f_i . u_i, is the stretch (positive: the robot pulls the object outwards; negative: squeeze).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InvalidTeam

#: Default grasp stiffness [N/m].
DEFAULT_STIFFNESS = 1e4


def stiffness_array(stiffness: float | npt.ArrayLike, count: int) -> np.ndarray:
    """The stiffness of each of ``count`` grasps, shape (count,) [N/m].

    Raises:
        InvalidTeam: Not positive and finite, or the wrong size (field ``stiffness``).
    """
    try:
        values = np.broadcast_to(np.asarray(stiffness, dtype=float), (count,)).copy()
    except (TypeError, ValueError):
        raise InvalidTeam("stiffness", f"expected a number or {count} numbers") from None
    if not np.all(np.isfinite(values) & (values > 0)):
        raise InvalidTeam("stiffness", f"must be positive and finite, got {values}")
    return values


class GraspSprings:
    """The springs of one team's grasps: equilibrium pose and forces, in a few float operations.

    Attributes:
        offsets: ``grasp_in_object`` of each held grasp, shape (n, 3) [m].
        stiffness: k_i, shape (n,) [N/m].
    """

    def __init__(
        self, offsets: npt.ArrayLike, stiffness: float | npt.ArrayLike = DEFAULT_STIFFNESS
    ):
        """Set up for the held grasps' offsets (n, 3) and their stiffness (scalar or (n,))."""
        self.offsets = np.array(offsets, dtype=float).reshape(-1, 3)
        n = self.offsets.shape[0]
        if n == 0:
            raise InvalidTeam("grasps", "no grasp is held")
        self.stiffness = stiffness_array(stiffness, n)
        weights = self.stiffness / self.stiffness.sum()
        self._w = weights.tolist()
        self._k = self.stiffness.tolist()
        centroid = weights @ self.offsets
        self._r_bar = centroid.tolist()
        self._b = (self.offsets - centroid).tolist()
        self._r = self.offsets.tolist()
        #: The grasps' distances in the object (what the plants compare each step with).
        self.distances = GraspDistances(self.offsets)

    def equilibrium(self, points: list[list[float]]) -> tuple[float, float, float, float]:
        """The object pose (x, y, z, psi) where the springs balance, for EE positions ``points``.

        Args:
            points: End-effector positions, n rows of (x, y, z) [m] (lists of floats).

        Returns:
            (x, y, z [m], psi [rad]) with psi in (-pi, pi].
        """
        w = self._w
        px = py = pz = 0.0
        for wi, p in zip(w, points, strict=True):
            px += wi * p[0]
            py += wi * p[1]
            pz += wi * p[2]
        dot = cross = 0.0
        for wi, p, b in zip(w, points, self._b, strict=True):
            ax, ay = p[0] - px, p[1] - py
            dot += wi * (ax * b[0] + ay * b[1])
            cross += wi * (ay * b[0] - ax * b[1])
        psi = math.atan2(cross, dot)
        c, s = math.cos(psi), math.sin(psi)
        rx, ry, rz = self._r_bar
        return px - (c * rx - s * ry), py - (s * rx + c * ry), pz - rz, psi

    def forces(
        self, points: list[list[float]], pose: tuple[float, float, float, float]
    ) -> list[tuple[float, float, float]]:
        """Spring force of each grasp on the object, f_i = k_i (p_i - g_i) [N], for ``pose``."""
        x, y, z, psi = pose
        c, s = math.cos(psi), math.sin(psi)
        out = []
        for k, p, r in zip(self._k, points, self._r, strict=True):
            out.append(
                (
                    k * (p[0] - x - c * r[0] + s * r[1]),
                    k * (p[1] - y - s * r[0] - c * r[1]),
                    k * (p[2] - z - r[2]),
                )
            )
        return out

    def stretch(
        self, forces: list[tuple[float, float, float]], pose: tuple[float, float, float, float]
    ) -> list[float]:
        """Each force's component along the object's outward direction to its grasp [N].

        Positive: the grasp pulls the object apart (stretch); negative: squeeze. Zero for a grasp
        at the object's origin.
        """
        psi = pose[3]
        c, s = math.cos(psi), math.sin(psi)
        out = []
        for f, r in zip(forces, self._r, strict=True):
            ux, uy, uz = c * r[0] - s * r[1], s * r[0] + c * r[1], r[2]
            norm = math.sqrt(ux * ux + uy * uy + uz * uz)
            out.append(0.0 if norm < 1e-12 else (f[0] * ux + f[1] * uy + f[2] * uz) / norm)
        return out


class GraspDistances:
    """The distances between a team's grasps in the object, to compare end effectors' with.

    Args:
        offsets: The grasps' positions in the object, shape (n, 3) [m].
    """

    def __init__(self, offsets: npt.ArrayLike) -> None:
        """Each pair's distance in the object, once."""
        grasps = np.asarray(offsets, dtype=float).reshape(-1, 3).tolist()
        n, dist = len(grasps), math.dist
        self._pairs = [
            (i, j, dist(grasps[i], grasps[j])) for i in range(n) for j in range(i + 1, n)
        ]

    def deviation(self, points: list[list[float]]) -> float:
        """Largest | |p_i - p_j| - |r_i - r_j| | over pairs [m] (0 for one grasp).

        Args:
            points: End-effector positions, n rows of (x, y, z) [m] (lists of floats).
        """
        dist, worst = math.dist, 0.0
        for i, j, rest in self._pairs:
            gap = abs(dist(points[i], points[j]) - rest)
            if gap > worst:
                worst = gap
        return worst


def grasp_distance_deviation(points: npt.ArrayLike, offsets: npt.ArrayLike) -> float:
    """Largest | |p_i - p_j| - |r_i - r_j| | over pairs of grasps [m] (0 for one grasp).

    Args:
        points: End-effector positions, shape (n, 3) [m].
        offsets: The grasps' positions in the object, shape (n, 3) [m].
    """
    ends = np.asarray(points, dtype=float).reshape(-1, 3).tolist()
    return GraspDistances(offsets).deviation(ends)
