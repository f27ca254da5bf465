"""Distances between robots and obstacles: broad phase on bounding spheres, then coal.

:func:`near_contacts` gives the pairs of one robot within a distance of an obstacle or another
robot, closest first (what a velocity damper needs); :func:`closest_distances` the smallest
robot-obstacle and robot-robot distances of a team at one instant (what is measured);
:func:`box_distances` those of a carried box (a team's object) along its poses. They
compute exact distances (``coal.distance``, signed: negative when shapes overlap) only for pairs
whose bounding spheres are close enough to matter (:mod:`wmm_pin.obstacle_shapes` bounds them);
:class:`~wmm_pin.contacts.Contacts` holds pairs as arrays.
"""

from __future__ import annotations

import heapq
import math
import operator
from collections.abc import Callable, Sequence

import coal
import numpy as np
import pinocchio as pin

from wmm_pin.collision_model import CollisionModel
from wmm_pin.contacts import Contact, Contacts
from wmm_pin.obstacle_pairs import (
    COHERENCE_MARGIN,
    DISTANCE_REQUEST,
    obstacle_pairs,
    visit_again,
    visit_obstacles,
)
from wmm_pin.obstacle_shapes import Obstacles, obstacle_shape, sphere_gaps

__all__ = [
    "COHERENCE_MARGIN",
    "Contact",
    "Contacts",
    "Obstacles",
    "box_distances",
    "closest_distances",
    "near_contacts",
    "obstacle_shape",
    "shape_distance",
]


_RESULT = coal.DistanceResult()
#: One result per candidate pair of a :func:`near_contacts` call (grown when needed), so that
#: only the pairs kept have their witness points read.
_RESULTS: list[coal.DistanceResult] = []


def _distance(
    shape_a: coal.CollisionGeometry, pose_a: pin.SE3, shape_b: coal.CollisionGeometry,
    pose_b: pin.SE3,
) -> float:  # fmt: skip
    """Signed distance [m]; its witness points and normal stay in the module's result."""
    _RESULT.clear()  # coal keeps the smallest distance seen in a result: start afresh
    return float(coal.distance(shape_a, pose_a, shape_b, pose_b, DISTANCE_REQUEST, _RESULT))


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


def _candidates(
    model: CollisionModel,
    obstacles: Obstacles | None,
    peers: Sequence[CollisionModel],
    reach: float,
) -> tuple[list[float], list[int], list[int]]:
    """Broad phase: every pair whose lower bound is below ``reach``, by lower bound.

    Obstacles: :meth:`Obstacles.lower_bounds`; other robots: their bounding spheres (with
    obstacles only, :func:`near_contacts` takes :mod:`wmm_pin.obstacle_pairs` instead).

    Returns:
        Lower bounds [m], the groups (-1 obstacles, else the peer) and the pairs (the robot's
        object times the group's size plus the other shape), in increasing bound (ties in a
        fixed order).
    """
    blocks = []
    if obstacles is not None and len(obstacles):
        bounds = obstacles.lower_bounds(model.homogeneous_centres, model.radii)
        blocks.append((-1, bounds.reshape(-1)))
    for p, peer in enumerate(peers):
        blocks.append(
            (p, sphere_gaps(model.centres, model.radii, peer.centres, peer.radii).reshape(-1))
        )
    if not blocks:
        return [], [], []
    indices = [np.flatnonzero(flat < reach) for _, flat in blocks]
    bound = np.concatenate([flat[index] for (_, flat), index in zip(blocks, indices, strict=True)])
    groups = np.concatenate(
        [np.full(index.shape, g) for (g, _), index in zip(blocks, indices, strict=True)]
    )
    pairs = np.concatenate(indices)
    order = np.argsort(bound, kind="stable")
    return bound[order].tolist(), groups[order].tolist(), pairs[order].tolist()


def near_contacts(
    model: CollisionModel,
    obstacles: Obstacles | None,
    peers: Sequence[CollisionModel],
    reach: float,
    limit: int,
    out: Contacts | None = None,
) -> Contacts:
    """The robot's pairs closer than ``reach``, closest first, at most ``limit`` of them.

    One pair per (shape of the robot, other shape). (Keeping only the closest shape of each
    rigid body is not enough: while one shape of the base is closest, another may be the one
    turning towards the obstacle.) The broad phase is numpy over the bounding spheres (with
    obstacles only, the pairs of the last one are reused while the spheres have moved less
    than :data:`COHERENCE_MARGIN`, see :mod:`wmm_pin.obstacle_pairs`); the candidates are visited by
    their lower bound, one coal call each, and none is computed once ``limit`` pairs closer
    than its bound are found. With obstacles only, each pair keeps its coal result while its
    shape's joints have not moved (then ``out`` is left as it is when it holds the same
    pairs: its :attr:`~wmm_pin.contacts.Contacts.writes` does not change). Only the pairs
    kept have their witness points read, into arrays. Every model must have been placed
    (:meth:`CollisionModel.update`).

    Args:
        model: The robot's geometry.
        obstacles: The static obstacles (``None``: none).
        peers: Other robots' geometry.
        reach: Distance beyond which pairs are left out [m].
        limit: Most pairs returned.
        out: Where to write them (its capacity at least ``limit``); a new block when ``None``.
    """
    found = out if out is not None else Contacts(limit)
    if obstacles is not None and obstacles.shapes and not peers:
        bounds, pairs, delta = obstacle_pairs(model, obstacles, reach)
        closest, computed = visit_again(model, obstacles, pairs, reach, limit)
        if closest is None:  # (its computed distances kept: it tells whether there were any)
            closest, fresh = visit_obstacles(model, obstacles, bounds, pairs, delta, reach, limit)
            computed = computed or fresh
        if not computed and found.holds(model, list(map(_result, closest))):
            return found  # the same pairs, kept from before: nothing to write
        found.clear()
        if closest:
            found.write_obstacles(model, closest)
        return found
    kept = _visit(model, obstacles, peers, reach, limit)
    _closest(kept, limit)
    found.clear()
    if kept:
        _write(found, kept)
        if not found.robots:  # each pair has its own result: the block is named by them
            found.source = (model, [entry[1] for entry in kept])
    return found


def _results(count: int) -> list[coal.DistanceResult]:
    while len(_RESULTS) < count:
        _RESULTS.append(coal.DistanceResult())
    return _RESULTS


def _visit(
    model: CollisionModel, obstacles: Obstacles | None, peers: Sequence[CollisionModel],
    reach: float, limit: int,
) -> list[tuple[float, coal.DistanceResult, int, int, int]]:  # fmt: skip
    """The pairs within ``reach`` visited by lower bound till ``limit`` closer ones are found.

    Each (distance, coal's result, group, own, other).
    """
    bounds, groups, pairs = _candidates(model, obstacles, peers, reach)
    if not bounds:
        return []
    results = _results(len(bounds))
    own_shapes, own_poses = model.shapes, model.poses
    # per group (obstacles first, then each peer): its shapes, their poses, its size
    targets = [
        (obstacles.shapes, obstacles.transforms, len(obstacles)) if obstacles else ((), (), 0)
    ]
    targets += [(peer.shapes, peer.poses, len(peer)) for peer in peers]
    worst: list[float] = []
    kept: list[tuple[float, coal.DistanceResult, int, int, int]] = []
    distance, request = coal.distance, DISTANCE_REQUEST
    for k, (lower, p, pair) in enumerate(zip(bounds, groups, pairs, strict=True)):
        if len(worst) >= limit and lower >= -worst[0]:
            break  # no pair left can be among the closest ``limit``
        shapes, poses, size = targets[p + 1]
        own, other = divmod(pair, size)
        result = results[k]
        result.clear()
        d = distance(own_shapes[own], own_poses[own], shapes[other], poses[other], request, result)
        if d < reach:
            kept.append((d, result, p, own, other))
            if len(worst) < limit:
                heapq.heappush(worst, -d)
            elif d < -worst[0]:
                heapq.heapreplace(worst, -d)
    return kept


def _closest(kept: list[tuple[float, coal.DistanceResult, int, int, int]], limit: int) -> None:
    """The closest ``limit`` of ``kept``, in place (stable: ties stay in the order visited)."""
    kept.sort(key=_first)
    del kept[limit:]


def _write(found: Contacts, kept: list[tuple[float, coal.DistanceResult, int, int, int]]) -> None:
    """``kept`` into ``found`` (cleared): only their witness points are read."""
    distances, results, group, owns, others = zip(*kept, strict=True)
    found.write(distances, owns, group, others, results)


_first = operator.itemgetter(0)
_result = operator.itemgetter(2)


def _smallest(gaps: np.ndarray, exact: Callable[..., float], best: float) -> tuple[float, int]:
    """The smaller of ``best`` and the exact distances, pairs visited by their lower bound.

    Also the flat index in ``gaps`` of the pair that gave it (-1: none was below ``best``).
    """
    which = -1
    if not gaps.size or float(gaps.min()) >= best:
        return best, which
    flat = gaps.reshape(-1)
    for index in np.argsort(flat):
        if flat[index] >= best:
            break
        d = exact(*np.unravel_index(index, gaps.shape))
        if d < best:
            best, which = d, int(index)
    return best, which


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
            gaps = obstacles.lower_bounds(model.centres, model.radii)

            def exact(own: int, other: int, model: CollisionModel = model) -> float:
                return _distance(
                    model.shapes[own], model.poses[own],
                    obstacles.shapes[other], obstacles.placements[other],
                )  # fmt: skip

            to_obstacle, _ = _smallest(gaps, exact, to_obstacle)
    to_robot = below[1]
    for i, a in enumerate(models):
        for b in models[i + 1 :]:
            gaps = sphere_gaps(a.centres, a.radii, b.centres, b.radii)

            def between(
                own: int, other: int, a: CollisionModel = a, b: CollisionModel = b
            ) -> float:
                return _distance(a.shapes[own], a.poses[own], b.shapes[other], b.poses[other])

            to_robot, _ = _smallest(gaps, between, to_robot)
    return to_obstacle, to_robot


def box_distances(
    size: Sequence[float], poses: np.ndarray, obstacles: Obstacles | None
) -> tuple[np.ndarray, np.ndarray]:
    """The least signed distance of a box at each pose to the obstacles, and to which one.

    Exact (coal), obstacles visited by the lower bound of the box's bounding sphere
    (:meth:`Obstacles.lower_bounds`) until it exceeds the best distance found.

    Args:
        size: The box's extents along its x, y, z axes [m] (centred on its origin).
        poses: (x, y, z, psi) of each placement, psi about the world z axis, shape (n, 4).
        obstacles: The obstacles (``None``: none).

    Returns:
        The distances [m], shape (n,) (inf without obstacles, NaN at a pose that is not
        finite), and the closest obstacle of each, shape (n,) (-1 without).
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 4)
    distances = np.full(poses.shape[0], math.inf)
    closest = np.full(poses.shape[0], -1, dtype=np.intp)
    if obstacles is None or not len(obstacles):
        return distances, closest
    box = coal.Box(*(float(v) for v in size))
    radius = np.full(poses.shape[0], 0.5 * math.hypot(*size))
    bounds = obstacles.lower_bounds(poses[:, :3], radius)
    for k, (x, y, z, psi) in enumerate(poses.tolist()):
        if not math.isfinite(x + y + z + psi):
            distances[k] = math.nan  # (no bound: it would read as clear)
            continue
        c, s = math.cos(psi), math.sin(psi)
        pose = pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, z]))

        def exact(j: int, pose: pin.SE3 = pose) -> float:
            return _distance(box, pose, obstacles.shapes[j], obstacles.placements[j])

        distances[k], closest[k] = _smallest(bounds[k], exact, math.inf)
    return distances, closest
