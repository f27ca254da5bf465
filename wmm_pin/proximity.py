"""Distances between robots and obstacles: broad phase on bounding spheres, then coal.

:func:`near_contacts` gives the pairs of one robot within a distance of an obstacle or another
robot, closest first (what a velocity damper needs); :func:`closest_distances` the smallest
robot-obstacle and robot-robot distances of a team at one instant (what is measured). Both
compute exact distances (``coal.distance``, signed: negative when shapes overlap) only for pairs
whose bounding spheres are close enough to matter; :class:`Contacts` holds pairs as arrays.
"""

from __future__ import annotations

import bisect
import heapq
import math
from collections.abc import Callable, Iterator, Sequence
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
        spheres = _gaps(centres[:, :3], radii, self.centres, self.radii)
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


class Contacts:
    """The pairs of one robot, closest first, as arrays (no object per pair).

    A block of ``capacity`` pairs of which the first :attr:`count` are filled; the properties
    are views of the filled part. Indexing gives one pair as a :class:`Contact` (a copy).
    """

    def __init__(self, capacity: int) -> None:
        """Allocate room for ``capacity`` pairs."""
        self.capacity = int(capacity)
        self.count = 0
        #: Whether a pair is with another robot (else every pair is with an obstacle).
        self.robots = False
        self._distances = np.zeros(self.capacity)
        self._index = np.zeros((3, self.capacity), dtype=np.intp)  # own, peer, other
        #: per pair: witness point on the robot, on the other shape, normal
        self._witness = np.zeros((self.capacity, 3, 3))
        self._witness[:, 1] = np.nan  # read for pairs with robots only
        self._others_read = False

    @property
    def distances(self) -> np.ndarray:
        """Signed distances [m], shape (count,)."""
        return self._distances[: self.count]

    @property
    def own(self) -> np.ndarray:
        """The robot's geometry object of each pair, shape (count,)."""
        return self._index[0, : self.count]

    @property
    def peer(self) -> np.ndarray:
        """-1 for an obstacle, else the other robot's index in the peers, shape (count,)."""
        return self._index[1, : self.count]

    @property
    def other(self) -> np.ndarray:
        """The obstacle, or the other robot's geometry object, shape (count,)."""
        return self._index[2, : self.count]

    @property
    def points_own(self) -> np.ndarray:
        """Witness points on the robot, shape (count, 3) [m]."""
        return self._witness[: self.count, 0]

    @property
    def points_other(self) -> np.ndarray:
        """Witness points on the other shapes, shape (count, 3) [m].

        Read only when a pair is with another robot (:attr:`robots`), else NaN: no row needs
        a point on a still obstacle.
        """
        return self._witness[: self.count, 1]

    @property
    def normals(self) -> np.ndarray:
        """Unit directions from the robot's shape to the other, shape (count, 3)."""
        return self._witness[: self.count, 2]

    def __len__(self) -> int:
        """How many pairs."""
        return self.count

    def __getitem__(self, k: int) -> Contact:
        """Pair ``k`` (negative counts from the end) as a :class:`Contact`."""
        if not -self.count <= k < self.count:
            raise IndexError(f"pair {k} of {self.count}")
        k %= self.count
        own, peer, other = self._index[:, k].tolist()
        point_own, point_other, normal = self._witness[k].copy()
        return Contact(float(self._distances[k]), own, peer, other, point_own, point_other, normal)

    def __iter__(self) -> Iterator[Contact]:
        """The pairs as :class:`Contact` objects, closest first."""
        return (self[k] for k in range(self.count))


_REQUEST = coal.DistanceRequest()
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
    gaps = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    gaps -= radii_a[:, None]
    gaps -= radii_b[None, :]
    return gaps


def _within(bounds: np.ndarray, reach: float) -> tuple[list[float], list[int]]:
    """The bounds below ``reach`` in increasing order (ties by index) and their flat indices."""
    flat = bounds.reshape(-1)
    (within,) = (flat < reach).nonzero()  # ascending: a stable sort keeps ties in order
    bound = flat.take(within)
    order = bound.argsort(kind="stable")
    return bound.take(order).tolist(), within.take(order).tolist()


#: How far [m] the robot's bounding spheres may move before the obstacle pairs of the last
#: full broad phase are looked for again (:class:`_BroadPhase`).
COHERENCE_MARGIN = 0.02


class _BroadPhase:
    """The obstacle pairs of one full broad phase, valid while the spheres move little.

    Every bound b of :meth:`Obstacles.lower_bounds` is sdf(c) - r (or, where that is not
    positive, the spheres' gap), 1-Lipschitz in the sphere's centre c. So while no centre has
    moved more than delta from where it was, no pair's bound is less than it was less delta:
    the pairs whose bound was below ``reach + margin`` (kept, in increasing bound) are the only
    candidates while delta <= margin, and b - delta bounds each. That needs every kept bound
    above delta (then each sdf(c) - r stays positive, so no spheres' gap replaces it):
    otherwise the broad phase runs again, as it does every step while a sphere reaches in.
    """

    def __init__(
        self, obstacles: Obstacles, reach: float, centres: np.ndarray, bounds: list[float],
        pairs: list[int],
    ) -> None:  # fmt: skip
        self.obstacles = obstacles
        self.reach = reach
        self.centres = centres.copy()
        self.bounds = np.array(bounds)
        self.least = bounds[0] if bounds else math.inf
        self.pairs = pairs
        self._moved = np.empty_like(self.centres)

    def shifted(self, centres: np.ndarray) -> list[float] | None:
        """The kept bounds less the spheres' largest move, or ``None`` when no longer valid."""
        moved = np.subtract(centres, self.centres, out=self._moved)
        np.abs(moved, out=moved)
        delta = math.hypot(*moved.max(axis=0).tolist())  # no centre moved more
        if delta > COHERENCE_MARGIN or delta >= self.least:
            return None
        return (self.bounds - delta).tolist()


def _obstacle_candidates(
    model: CollisionModel, obstacles: Obstacles, reach: float
) -> tuple[list[float], list[int], list[int]]:
    """:func:`_candidates` with obstacles only: from the last broad phase while it holds."""
    centres = model.centres
    kept = model.broad_phase
    if kept is not None and kept.obstacles is obstacles and kept.reach == reach:
        bounds = kept.shifted(centres)
        if bounds is not None:
            count = bisect.bisect_left(bounds, reach)
            return bounds[:count], [-1] * count, kept.pairs[:count]
    homogeneous, radii = model.homogeneous_centres, model.radii
    wider = reach + COHERENCE_MARGIN
    found = obstacles.centre_bounds(homogeneous, radii)
    smallest, pairs = _within(found, wider)
    # lower_bounds' test on the least bound (every bound <= 0 is below a positive reach)
    if wider <= 0.0 or (smallest and smallest[0] <= 0.0):
        obstacles.reaching_in(found, homogeneous, radii)
        smallest, pairs = _within(found, wider)
    model.broad_phase = _BroadPhase(obstacles, reach, centres, smallest, pairs)
    count = bisect.bisect_left(smallest, reach)
    return smallest[:count], [-1] * count, pairs[:count]


def _candidates(
    model: CollisionModel,
    obstacles: Obstacles | None,
    peers: Sequence[CollisionModel],
    reach: float,
) -> tuple[list[float], list[int], list[int]]:
    """Broad phase: every pair whose lower bound is below ``reach``, by lower bound.

    Obstacles: :meth:`Obstacles.lower_bounds` (obstacles only: :func:`_obstacle_candidates`);
    other robots: their bounding spheres.

    Returns:
        Lower bounds [m], the groups (-1 obstacles, else the peer) and the pairs (the robot's
        object times the group's size plus the other shape), in increasing bound (ties in a
        fixed order).
    """
    if obstacles is not None and len(obstacles) and not peers:
        return _obstacle_candidates(model, obstacles, reach)
    blocks = []
    if obstacles is not None and len(obstacles):
        bounds = obstacles.lower_bounds(model.homogeneous_centres, model.radii)
        blocks.append((-1, bounds.reshape(-1)))
    for p, peer in enumerate(peers):
        blocks.append((p, _gaps(model.centres, model.radii, peer.centres, peer.radii).reshape(-1)))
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
    than :data:`COHERENCE_MARGIN`, see :class:`_BroadPhase`); the candidates are visited by
    their lower bound, one coal call each (its own preallocated result), and none is computed
    once ``limit`` pairs closer than its bound are found. Only the pairs kept have their
    witness points read, into arrays. Every model must have been placed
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
    found.count = 0
    found.robots = False
    bounds, groups, pairs = _candidates(model, obstacles, peers, reach)
    if not bounds:
        return found
    while len(_RESULTS) < len(bounds):
        _RESULTS.append(coal.DistanceResult())
    own_shapes, own_poses = model.shapes, model.poses
    # per group (obstacles first, then each peer): its shapes, their poses, its size
    targets = [
        (obstacles.shapes, obstacles.transforms, len(obstacles)) if obstacles else ((), (), 0)
    ]
    targets += [(peer.shapes, peer.poses, len(peer)) for peer in peers]
    worst: list[float] = []  # the ``limit`` smallest distances so far, negated (a heap)
    kept: list[tuple[float, int, int, int, int]] = []  # (distance, candidate, group, own, other)
    distance, request, results = coal.distance, _REQUEST, _RESULTS
    for k, (lower, p, pair) in enumerate(zip(bounds, groups, pairs, strict=True)):
        if len(worst) >= limit and lower >= -worst[0]:
            break  # no pair left can be among the closest ``limit``
        shapes, poses, size = targets[p + 1]
        own, other = divmod(pair, size)
        result = results[k]
        result.clear()  # coal keeps the smallest distance seen in a result: start afresh
        d = distance(own_shapes[own], own_poses[own], shapes[other], poses[other], request, result)
        if d < reach:
            kept.append((d, k, p, own, other))
            if len(worst) < limit:
                heapq.heappush(worst, -d)
            elif d < -worst[0]:
                heapq.heapreplace(worst, -d)
    if not kept:
        return found
    kept.sort(key=_first)  # stable: ties stay in the order visited
    del kept[limit:]
    m = found.count = len(kept)
    distances, ks, group, owns, others = zip(*kept, strict=True)
    found._distances[:m] = distances
    found._index[:, :m] = (owns, group, others)
    witness: list[np.ndarray] = []
    for k in ks:  # witness points and normals of the kept pairs only
        result = results[k]
        witness += (result.getNearestPoint1(), result.normal)
    found._witness[:m, ::2] = np.array(witness).reshape(m, 2, 3)
    found.robots = max(group) >= 0
    if found.robots:  # the other robot's witness point enters its rows
        found._witness[:m, 1] = [results[k].getNearestPoint2() for k in ks]
        found._others_read = True
    elif found._others_read:
        found._witness[:, 1] = np.nan
        found._others_read = False
    return found


def _first(pair: tuple[float, int, int, int, int]) -> float:
    return pair[0]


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
            gaps = obstacles.lower_bounds(model.centres, model.radii)

            def exact(own: int, other: int, model: CollisionModel = model) -> float:
                return _distance(
                    model.shapes[own], model.poses[own],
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
                return _distance(a.shapes[own], a.poses[own], b.shapes[other], b.poses[other])

            to_robot = _smallest(gaps, between, to_robot)
    return to_obstacle, to_robot
