"""A scene's obstacles as coal shapes, with bounds on their distance to many spheres at once.

The broad phase of :mod:`wmm_pin.proximity` keeps only the pairs that these bounds put within
reach, before coal computes an exact distance for them.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin

from wmm_pin.scene import Obstacle, Scene


def sphere_gaps(
    centres_a: np.ndarray, radii_a: np.ndarray, centres_b: np.ndarray, radii_b: np.ndarray
) -> np.ndarray:
    """Lower bounds of the distances between every pair of bounding spheres, (k_a, k_b)."""
    diff = centres_a[:, None, :] - centres_b[None, :, :]
    gaps = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    gaps -= radii_a[:, None]
    gaps -= radii_b[None, :]
    return gaps


def obstacle_shape(obstacle: Obstacle) -> coal.CollisionGeometry:
    """The coal shape of an obstacle (a cylinder's axis is its z axis)."""
    if obstacle.shape == "box":
        return coal.Box(*obstacle.size)
    radius, height = obstacle.size
    return coal.Cylinder(radius, height)


class Obstacles:
    """A scene's obstacles as coal shapes, with their placements and bounding spheres.

    Attributes:
        scene: The scene.
        shapes: One coal shape per obstacle.
        placements: ``obstacle_to_world`` of each, a ``pin.SE3``.
        centres: Bounding-sphere centres, shape (m, 3) [m].
        radii: Bounding-sphere radii, shape (m,) [m].
    """

    def __init__(self, scene: Scene) -> None:
        """Make the shapes."""
        self.scene = scene
        self.shapes = [obstacle_shape(o) for o in scene.obstacles]
        self.placements = [pin.SE3(o.placement) for o in scene.obstacles]
        #: The placements as coal transforms (what ``coal.distance`` takes, made once).
        self.transforms = [coal.Transform3s(p.rotation, p.translation) for p in self.placements]
        self.centres = np.array([o.position for o in scene.obstacles], dtype=float).reshape(-1, 3)
        self.radii = np.array(
            [0.5 * math.hypot(*o.size) if o.shape == "box" else math.hypot(*o.size[:1],
             0.5 * o.size[1]) for o in scene.obstacles], dtype=float,
        )  # fmt: skip
        # for lower_bounds: the world -> obstacle maps side by side ((c, 1) times it gives every
        # obstacle's local coordinates of c at once), half extents, which are cylinders
        m = len(self.shapes)
        rotations = np.array([np.asarray(p.rotation) for p in self.placements]).reshape(m, 3, 3)
        to_local = np.zeros((4, 3, m))  # [world axis j, local axis i, obstacle]
        to_local[:3] = rotations.transpose(1, 2, 0)  # R_k[j, i] = (R_k^T)[i, j]
        to_local[3] = -np.einsum("kji,kj->ik", rotations, self.centres)
        self._to_local = to_local.reshape(4, 3 * m)  # local axes first: x of all, y, z
        half = np.zeros((m, 3))
        round_ = np.zeros(m)
        for k, o in enumerate(scene.obstacles):
            if o.shape == "box":
                half[k] = 0.5 * np.asarray(o.size, dtype=float)
            else:  # the radial distance in the first column, the second never counts
                half[k] = (o.size[0], 1e30, 0.5 * o.size[1])
                round_[k] = 1.0
        self._half = half.T.copy()  # (3, m)
        self._round = round_
        self._any_round = bool(round_.any())

    def __len__(self) -> int:
        """How many obstacles."""
        return len(self.shapes)

    def lower_bounds(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        r"""Lower bounds of the signed distances of shapes in spheres to each obstacle, (k, m).

        The obstacle's own distance function at each sphere's centre, less its radius: with
        q = |R^T (c - o)| - h (a cylinder's first entry its radial distance less its radius),
        sdf(c) = \|max(q, 0)\| outside, exact for boxes and upright cylinders. It is
        1-Lipschitz and the obstacle convex, so no shape inside the sphere is closer than
        sdf(c) - r: far tighter than the obstacle's bounding sphere for tall pillars and long
        walls. Where that bound is negative (the sphere reaches into the obstacle) the
        bounding spheres' gap is taken instead: coal's penetration depth of overlapping shapes
        is not always the least one, and the spheres' gap bounds it as before.

        Args:
            centres: Sphere centres, shape (k, 3) [m], or (k, 4) with ones in the last column.
            radii: Their radii, shape (k,) [m].
        """
        bounds = self.centre_bounds(centres, radii)
        if float(bounds.min()) <= 0.0:  # reaching in: coal's depth is not always the least one
            self.reaching_in(bounds, centres, radii)
        return bounds

    def reaching_in(self, bounds: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> None:
        """Where a bound of :meth:`centre_bounds` is not positive, the spheres' gap instead."""
        spheres = sphere_gaps(centres[:, :3], radii, self.centres, self.radii)
        np.copyto(bounds, spheres, where=bounds <= 0.0)

    def centre_bounds(self, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """sdf(c) - r of :meth:`lower_bounds`, before the spheres reaching in are replaced."""
        k, m = centres.shape[0], len(self.shapes)
        if centres.shape[1] == 4:
            local = centres @ self._to_local
        else:
            local = centres @ self._to_local[:3]
            local += self._to_local[3]
        local = local.reshape(k, 3, m)
        np.abs(local, out=local)
        if self._any_round:  # cylinders: the radial distance in the first column
            np.hypot(local[:, 0], local[:, 1] * self._round, out=local[:, 0])
        local -= self._half
        np.maximum(local, 0.0, out=local)
        local *= local
        bounds = local[:, 0] + local[:, 1]
        bounds += local[:, 2]
        np.sqrt(bounds, out=bounds)
        bounds -= radii[:, None]
        return bounds
