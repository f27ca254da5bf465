"""Distances between robots and obstacles: broad phase on bounding spheres, then coal.

:func:`near_contacts` gives the pairs of one robot within a distance of an obstacle or another
robot, closest first (what a velocity damper needs); :func:`closest_distances` the smallest
robot-obstacle and robot-robot distances of a team at one instant (what is measured). Both
compute exact distances (``coal.distance``, signed: negative when shapes overlap) only for pairs
whose bounding spheres are close enough to matter.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from wmm_pin.collision_model import CollisionModel
from wmm_pin.scene import Obstacle, Scene


class Contact(NamedTuple):
    """One pair of shapes and their distance.

    Attributes:
        distance: Signed distance [m] (negative when they overlap).
        own: The robot's geometry object.
        peer: -1 for an obstacle, else the other robot (its index in the peers given).
        other: The obstacle's index, or the other robot's geometry object.
        point_own: Witness point on the robot, shape (3,) [m].
        point_other: Witness point on the other shape, shape (3,) [m].
        normal: Unit direction from the robot's shape to the other, shape (3,).
    """

    distance: float
    own: int
    peer: int
    other: int
    point_own: np.ndarray
    point_other: np.ndarray
    normal: np.ndarray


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
        self.centres = np.array([o.position for o in scene.obstacles], dtype=float).reshape(-1, 3)
        self.radii = np.array(
            [0.5 * math.hypot(*o.size) if o.shape == "box" else math.hypot(*o.size[:1],
             0.5 * o.size[1]) for o in scene.obstacles], dtype=float,
        )  # fmt: skip

    def __len__(self) -> int:
        """How many obstacles."""
        return len(self.shapes)


_REQUEST = coal.DistanceRequest()
_RESULT = coal.DistanceResult()


def _distance(
    shape_a: coal.CollisionGeometry, pose_a: pin.SE3, shape_b: coal.CollisionGeometry,
    pose_b: pin.SE3,
) -> float:  # fmt: skip
    """Signed distance [m]; its witness points and normal stay in the module's result."""
    _RESULT.clear()  # coal keeps the smallest distance seen in a result: start afresh
    return float(coal.distance(shape_a, pose_a, shape_b, pose_b, _REQUEST, _RESULT))


def _witness() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Witness points on a and b and the unit normal from a to b of the last distance."""
    point_a = np.array(_RESULT.getNearestPoint1())
    point_b = np.array(_RESULT.getNearestPoint2())
    gap = point_b - point_a
    length = math.sqrt(float(gap @ gap))
    if _RESULT.min_distance > 1e-9 and length > 0.0:  # exact when apart
        return point_a, point_b, gap / length
    return point_a, point_b, np.array(_RESULT.normal)


def shape_distance(
    shape_a: coal.CollisionGeometry,
    pose_a: pin.SE3,
    shape_b: coal.CollisionGeometry,
    pose_b: pin.SE3,
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance, witness points on a and b and the unit normal from a to b (world)."""
    distance = _distance(shape_a, pose_a, shape_b, pose_b)
    return (distance, *_witness())


def _gaps(
    centres_a: np.ndarray, radii_a: np.ndarray, centres_b: np.ndarray, radii_b: np.ndarray
) -> np.ndarray:
    """Lower bounds of the distances between every pair of bounding spheres, (k_a, k_b)."""
    diff = centres_a[:, None, :] - centres_b[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff)) - radii_a[:, None] - radii_b[None, :]


def near_contacts(
    model: CollisionModel,
    obstacles: Obstacles | None,
    peers: Sequence[CollisionModel],
    reach: float,
    limit: int,
) -> list[Contact]:
    """The robot's pairs closer than ``reach``, closest first, at most ``limit`` of them.

    One pair per (shape of the robot, other shape). (Keeping only the closest shape of each
    rigid body is not enough: while one shape of the base is closest, another may be the one
    turning towards the obstacle.) Candidates are visited by their bounding spheres' lower
    bound, and none is computed once ``limit`` pairs closer than its bound are found. Every
    model must have been placed (:meth:`CollisionModel.update`).

    Args:
        model: The robot's geometry.
        obstacles: The static obstacles (``None``: none).
        peers: Other robots' geometry.
        reach: Distance beyond which pairs are left out [m].
        limit: Most pairs returned.
    """
    bounds, owns, groups, others = [], [], [], []
    if obstacles is not None and len(obstacles):
        gaps = _gaps(model.centres, model.radii, obstacles.centres, obstacles.radii)
        own, other = np.nonzero(gaps < reach)
        bounds.append(gaps[own, other])
        owns.append(own)
        groups.append(np.full(own.shape, -1))
        others.append(other)
    for p, peer in enumerate(peers):
        gaps = _gaps(model.centres, model.radii, peer.centres, peer.radii)
        own, other = np.nonzero(gaps < reach)
        bounds.append(gaps[own, other])
        owns.append(own)
        groups.append(np.full(own.shape, p))
        others.append(other)
    if not bounds:
        return []
    bound = np.concatenate(bounds)
    order = np.argsort(bound, kind="stable")
    rows = zip(
        bound[order].tolist(),
        np.concatenate(owns)[order].tolist(),
        np.concatenate(groups)[order].tolist(),
        np.concatenate(others)[order].tolist(),
        strict=True,
    )
    found: list[Contact] = []
    for lower, own, p, other in rows:
        if len(found) >= limit and lower >= found[limit - 1].distance:
            break  # no pair left can be among the closest ``limit``
        if p < 0:
            assert obstacles is not None
            shape, pose = obstacles.shapes[other], obstacles.placements[other]
        else:
            shape, pose = peers[p].shapes[other], peers[p].placement(other)
        d = _distance(model.shapes[own], model.placement(own), shape, pose)
        if d < reach:
            found.append(Contact(d, own, p, other, *_witness()))
            found.sort(key=lambda c: c.distance)
    return found[:limit]


def _smallest(gaps: np.ndarray, exact: Callable[..., float], best: float) -> float:
    """The smaller of ``best`` and the exact distances, pairs visited by their lower bound."""
    if not gaps.size or float(gaps.min()) >= best:
        return best
    flat = gaps.reshape(-1)
    for index in np.argsort(flat):
        if flat[index] >= best:
            break
        best = min(best, exact(*np.unravel_index(index, gaps.shape)))
    return best


def closest_distances(
    models: Sequence[CollisionModel],
    obstacles: Obstacles | None,
    below: tuple[float, float] = (math.inf, math.inf),
) -> tuple[float, float]:
    """The smallest robot-obstacle and robot-robot distances [m] (inf when there is none).

    Every model must have been placed (:meth:`CollisionModel.update`). Exact: pairs are
    visited by their bounding spheres' lower bound until it exceeds the best distance found.

    Args:
        models: The robots' geometry.
        obstacles: The obstacles (``None``: none).
        below: Bounds (obstacle, robot) [m]: a distance at or above its bound is not looked
            for and the bound is returned instead (what a running minimum needs).
    """
    to_obstacle = below[0]
    if obstacles is not None and len(obstacles):
        for model in models:
            gaps = _gaps(model.centres, model.radii, obstacles.centres, obstacles.radii)

            def exact(own: int, other: int, model: CollisionModel = model) -> float:
                return _distance(
                    model.shapes[own], model.placement(own),
                    obstacles.shapes[other], obstacles.placements[other],
                )  # fmt: skip

            to_obstacle = _smallest(gaps, exact, to_obstacle)
    to_robot = below[1]
    for i, a in enumerate(models):
        for b in models[i + 1 :]:
            gaps = _gaps(a.centres, a.radii, b.centres, b.radii)

            def between(
                own: int, other: int, a: CollisionModel = a, b: CollisionModel = b
            ) -> float:
                return _distance(
                    a.shapes[own], a.placement(own), b.shapes[other], b.placement(other)
                )

            to_robot = _smallest(gaps, between, to_robot)
    return to_obstacle, to_robot
