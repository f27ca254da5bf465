"""The obstacle pairs of one robot: the broad phase kept across steps, coal's results per pair.

:func:`wmm_pin.proximity.near_contacts` with obstacles only visits the pairs :func:`obstacle_pairs`
gives (the last full broad phase's, while the robot has moved little: :class:`_BroadPhase`) with
:func:`visit_obstacles`, which keeps each pair's coal result while its shape has not moved;
:func:`visit_again` first, which gives the same result from the last one's pairs alone when no
other candidate can be among them (a moving base's usual step).
"""

from __future__ import annotations

import heapq
import math
import operator
from collections.abc import Callable
from typing import Any

import coal
import numpy as np

from wmm_pin.collision_model import CollisionModel
from wmm_pin.obstacle_shapes import Obstacles

#: coal's distance request of every pair (its defaults), shared with :mod:`wmm_pin.proximity`.
DISTANCE_REQUEST = coal.DistanceRequest()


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
    delta is the centres' largest move when last measured (0 at the full broad phase) plus
    the growth of :attr:`CollisionModel.centre_travel` since then (nothing placed); where that
    is too wide, the centres' move is measured again (placed then).
    """

    def __init__(
        self, obstacles: Obstacles, reach: float, model: CollisionModel, centres: np.ndarray,
        bounds: list[float], pairs: list[int],
    ) -> None:  # fmt: skip
        self.obstacles = obstacles
        self.reach = reach
        self.travel = model.centre_travel  # the model's centre travel when last measured
        self.moved = 0.0  # the centres' largest move then
        self.centres = centres.copy()
        self.bounds = bounds
        self.least = bounds[0] if bounds else math.inf
        self.pairs = pairs

    def shift(self, model: CollisionModel) -> float | None:
        """A bound on the spheres' move since the full broad phase, ``None`` when too far."""
        delta = self.moved + (model.centre_travel - self.travel)
        if not (delta <= COHERENCE_MARGIN and delta < self.least):  # (NaN: no bound)
            moved = np.subtract(model.centres, self.centres)  # too wide: the centres' move
            np.abs(moved, out=moved)
            delta = math.hypot(*moved.max(axis=0).tolist())  # no centre moved more
            if delta > COHERENCE_MARGIN or delta >= self.least:
                return None
            self.travel = model.centre_travel
            self.moved = delta
        return delta


def obstacle_pairs(
    model: CollisionModel, obstacles: Obstacles, reach: float
) -> tuple[list[float], list[int], float]:
    """Obstacle pairs by bound (within reach plus a margin) and the shift of their bounds.

    The kept pairs of the last broad phase while it holds (bounds less the shift), else a
    full broad phase (shift 0).
    """
    state = model.state
    assert state is not None, "place the model first (CollisionModel.update)"
    kept = model.broad_phase
    if kept is not None and kept.obstacles is obstacles and kept.reach == reach:
        delta = kept.shift(model)
        if delta is not None:
            return kept.bounds, kept.pairs, delta
    homogeneous, radii = model.homogeneous_centres, model.radii
    wider = reach + COHERENCE_MARGIN
    found = obstacles.centre_bounds(homogeneous, radii)
    smallest, pairs = _within(found, wider)
    # lower_bounds' test on the least bound (every bound <= 0 is below a positive reach)
    if wider <= 0.0 or (smallest and smallest[0] <= 0.0):
        obstacles.reaching_in(found, homogeneous, radii)
        smallest, pairs = _within(found, wider)
    model.broad_phase = _BroadPhase(obstacles, reach, model, homogeneous[:, :3], smallest, pairs)
    return smallest, pairs, 0.0


#: A pair as :func:`visit_obstacles` gives it: distance, rank among the candidates (ties in
#: that order), coal's result, the robot's object, the obstacle.
Pair = tuple[float, int, coal.DistanceResult, int, int]

_distance = operator.itemgetter(0)


class _PairTable:
    """Per (object, obstacle) pair of one model: coal's distance function and its last result.

    ``coal.ComputeDistance`` of a pair of shapes is ``coal.distance`` with the choice of the
    algorithm for the two shapes made once (the same distance, a cheaper call).
    Each pair keeps its own result, its distance, the step it was computed at and its joint's
    :attr:`~CollisionModel.joint_travel` then: the obstacles are still, so while the object's
    joint has not moved since (:attr:`CollisionModel.moved_at`) the same poses give the same
    result, which is kept; after a move, no point of the shape has come nearer than the growth
    of that travel since, so the distance less that growth is a lower bound of it now.
    """

    def __init__(self, obstacles: Obstacles, pairs: int) -> None:
        self.obstacles = obstacles
        self.functions: list[coal.ComputeDistance | None] = [None] * pairs
        self.results: list[coal.DistanceResult | None] = [None] * pairs
        self.distances = [math.nan] * pairs
        self.steps = [-1] * pairs
        self.travels = [math.inf] * pairs
        #: The visit in which a pair was visited ahead of the candidates, and visits so far.
        self.ahead = [-1] * pairs
        self.visits = 0
        #: The last visit's result (its pairs and their ranks read), the candidates (a list)
        #: they came from, and a lower bound of the distance of every other candidate then,
        #: with the model's travel then.
        self.closest: list[Pair] = []
        self.candidates: list[int] | None = None
        self.floor = (-math.inf, 0.0)
        self.eager = True
        #: What :func:`visit_again` reads of each pair of :attr:`closest` (fixed while they
        #: are the same pairs), and the :attr:`closest` it was taken from.
        self.again: list[tuple[Any, ...]] = []
        self.again_for: list[Pair] | None = None


def _pair_table(model: CollisionModel, obstacles: Obstacles) -> _PairTable:
    table = model.pair_table
    if table is None or table.obstacles is not obstacles:
        table = model.pair_table = _PairTable(obstacles, len(model) * len(obstacles))
    return table


def visit_again(
    model: CollisionModel, obstacles: Obstacles, pairs: list[int], reach: float, limit: int
) -> tuple[list[Pair] | None, bool]:
    """:func:`visit_obstacles`' result when its last result's pairs are the result again.

    The pairs of the last visit (of the same candidates, while it took them first) computed
    again where their shapes moved (a moving base's every step): when no other candidate can
    be among the ``limit`` closest (the bound kept of every one left out, less the travel
    since), those pairs are the result, sorted by (distance, rank): what
    :func:`visit_obstacles` returns, with no other candidate looked at; else ``None`` (the
    pairs' distances computed here are kept for it). Also whether any distance was computed.
    The same distances: each pair's own coal function and result, as :func:`visit_obstacles`.
    """
    table = model.pair_table
    if table is None or table.obstacles is not obstacles or table.candidates is not pairs:
        return None, False
    if not table.eager:
        return None, False
    again = table.again
    if table.again_for is not table.closest:  # the pairs' fixed parts, once per set of pairs
        again = table.again = _again(model, table)
        table.again_for = table.closest
    distances, steps, travels = table.distances, table.steps, table.travels
    moved_at, joint_travel, step, request = (
        model.moved_at, model.joint_travel, model.step, DISTANCE_REQUEST
    )  # fmt: skip
    kept: list[Pair] = []
    computed = False
    floor, worst = math.inf, -math.inf  # the least distance out of reach; the largest within
    for rank, result, own, other, pair, joint, distance, own_pose, pose in again:
        if steps[pair] < moved_at[joint]:  # the object moved since: compute (as _computer)
            result.clear()  # coal keeps the smallest distance seen in a result: start afresh
            d = distances[pair] = distance(own_pose, pose, request, result)
            steps[pair], travels[pair], computed = step, joint_travel[joint], True
        else:
            d = distances[pair]
        if d < reach:
            kept.append((d, rank, result, own, other))
            if d > worst:
                worst = d
        elif d < floor:
            floor = d
    last, since = table.floor  # every other candidate's bound then, less the travel
    others = last - (model.travel - since)
    if not (others >= reach or (len(kept) >= limit and others > worst)):
        return None, computed
    kept.sort()  # (distance, rank): ranks differ, so no result is compared
    _keep(table, kept, len(obstacles.shapes), pairs, min(floor, others), model.travel, True)
    if len(kept) == len(again):  # the same pairs (in another order): their fixed parts hold
        table.again_for = kept
    return kept, computed


def _again(model: CollisionModel, table: _PairTable) -> list[tuple[Any, ...]]:
    """Per pair of the last visit's result: what :func:`visit_again` reads that never changes.

    (rank, coal's result, own, obstacle, pair, own's joint, coal's function, own's pose,
    the obstacle's pose); the poses are the objects placed in place.
    """
    size, own_poses, joint_of = len(table.obstacles), model.poses, model.joint_of
    functions, poses = table.functions, table.obstacles.transforms
    return [
        (rank, result, own, other, pair, joint_of[own], functions[pair], own_poses[own],
         poses[other])
        for _, rank, result, own, other in table.closest
        for pair in (own * size + other,)
    ]  # fmt: skip


def visit_obstacles(
    model: CollisionModel, obstacles: Obstacles, bounds: list[float], pairs: list[int],
    delta: float, reach: float, limit: int,
) -> tuple[list[Pair], bool]:  # fmt: skip
    """The ``limit`` closest pairs within ``reach``, closest first (ties in candidate order).

    Each (distance, rank, coal's result, own, obstacle) (see the module's note); also whether
    any distance was computed (else every one was kept from a step before). Called when
    :func:`visit_again` could not decide: the last result's pairs then only seed the bound.
    """
    table = _pair_table(model, obstacles)
    results, distances, steps, travels, ahead = (
        table.results, table.distances, table.steps, table.travels, table.ahead
    )  # fmt: skip
    size, joint_of, moved_at = len(obstacles), model.joint_of, model.moved_at
    travel, joint_travel, compute = model.travel, model.joint_travel, _computer(model, table)
    table.visits += 1
    visit = table.visits
    worst: list[float] = []  # the ``limit`` smallest distances so far, negated (a heap)
    computed = False
    floor = math.inf  # a lower bound of the distance of every candidate left out
    kept: list[Pair] = []
    if table.candidates is pairs and table.eager:  # the last result's pairs: ``worst`` tight
        # (when they are the result alone, visit_again, called first, has returned it)
        for _, _, _, own, other in table.closest:
            pair = own * size + other
            ahead[pair] = visit
            if steps[pair] < moved_at[joint_of[own]]:  # the object moved since: compute
                d, computed = compute(pair, own, other), True
            else:
                d = distances[pair]
            if d < reach:
                heapq.heappush(worst, -d)
            elif d < floor:
                floor = d
    for rank, (bound, pair) in enumerate(zip(bounds, pairs, strict=True)):
        lower = bound - delta
        if lower >= reach or (len(worst) >= limit and lower > -worst[0]):
            floor = min(floor, lower)
            break  # beyond reach, or no pair left can be among the closest ``limit``
        own, other = divmod(pair, size)
        d = distances[pair]
        if ahead[pair] == visit:  # visited ahead: in ``worst`` already
            if d < reach:
                kept.append((d, rank, results[pair], own, other))
            continue
        joint = joint_of[own]
        if steps[pair] < moved_at[joint]:  # the object moved since
            least = d - (joint_travel[joint] - travels[pair])
            if len(worst) >= limit and least > -worst[0]:
                floor = min(floor, least)
                continue  # it cannot have come near enough to be among the closest
            d, computed = compute(pair, own, other), True
        if d < reach:
            kept.append((d, rank, results[pair], own, other))
            if len(worst) < limit:
                heapq.heappush(worst, -d)
            elif d < -worst[0]:
                heapq.heapreplace(worst, -d)
        elif d < floor:
            floor = d
    kept.sort(key=_distance)  # stable: ties stay in the candidates' order (by rank)
    if len(kept) > limit:
        floor = min(floor, kept[limit][0])
        del kept[limit:]
    _keep(table, kept, size, pairs, floor, travel, computed)
    return kept, computed


def _computer(model: CollisionModel, table: _PairTable) -> Callable[[int, int, int], float]:
    """A function computing pair (pair, own, obstacle) of ``table`` now, and noting when."""
    functions, results, distances, steps, travels = (
        table.functions, table.results, table.distances, table.steps, table.travels
    )  # fmt: skip
    own_shapes, own_poses, joint_of, joint_travel = (
        model.shapes, model.poses, model.joint_of, model.joint_travel
    )  # fmt: skip
    shapes, poses, step, request = (
        table.obstacles.shapes, table.obstacles.transforms, model.step, DISTANCE_REQUEST
    )  # fmt: skip

    def compute(pair: int, own: int, other: int) -> float:
        distance, result = functions[pair], results[pair]
        if distance is None or result is None:
            distance = functions[pair] = coal.ComputeDistance(own_shapes[own], shapes[other])
            result = results[pair] = coal.DistanceResult()
        result.clear()  # coal keeps the smallest distance seen in a result: start afresh
        d = distances[pair] = distance(own_poses[own], poses[other], request, result)
        steps[pair], travels[pair] = step, joint_travel[joint_of[own]]
        return d

    return compute


def _keep(
    table: _PairTable, kept: list[Pair], size: int, pairs: list[int], floor: float,
    travel: float, eager: bool,
) -> None:  # fmt: skip
    """A visit's result for the next: its pairs, their ranks, the others' bound, eagerness.

    ``eager``: whether the next visit takes the pairs first (while that spares work: pairs
    were computed, or the others shown out of reach; else, with shapes at rest and ties, the
    candidates in order are cheaper).
    """
    table.closest = kept
    table.candidates = pairs
    table.floor = (floor, travel)
    table.eager = eager
