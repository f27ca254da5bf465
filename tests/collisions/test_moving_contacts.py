"""The moving base's path through the collision step gives what an independent computation gives.

:func:`wmm_pin.obstacle_pairs.visit_again` (the last result's pairs computed again, no other
candidate looked at) against coal's distance of every pair of placed shapes, and against
:func:`~wmm_pin.obstacle_pairs.visit_obstacles` on a second model driven alike;
:meth:`Contacts.write_obstacles` against :meth:`Contacts.write`; the dampers' float bounds and
repulsion shares against :meth:`AvoidanceGains.lower` and :meth:`CollisionAvoidance.repulsion`.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest

import wmm_pin.proximity as proximity
from controllers.distance_limit import AvoidanceGains, CollisionAvoidance
from wmm_pin.collision_model import CollisionModel
from wmm_pin.contacts import Contacts
from wmm_pin.obstacle_pairs import DISTANCE_REQUEST, obstacle_pairs, visit_again
from wmm_pin.proximity import Obstacles, near_contacts
from wmm_pin.scene import Obstacle, Scene


def ring(count: int = 4) -> Scene:
    """Short posts on a ring round the base (the benchmark's scene: pairs at equal distances)."""
    angles = math.pi / 4 + 2.0 * math.pi * np.arange(count) / count
    return Scene(
        tuple(
            Obstacle("cylinder", (0.05, 0.2), (0.5 * math.cos(a), 0.5 * math.sin(a), 0.1))
            for a in angles
        )
    )


def brute_force(model: CollisionModel, obstacles: Obstacles, reach: float, limit: int) -> list:
    """(distance, own, obstacle) of the ``limit`` closest pairs within reach, by coal alone."""
    found = []
    for own, (shape, pose) in enumerate(zip(model.shapes, model.poses, strict=True)):
        for other, (obstacle, placement) in enumerate(
            zip(obstacles.shapes, obstacles.placements, strict=True)
        ):
            result = coal.DistanceResult()
            d = coal.distance(shape, pose, obstacle, placement, DISTANCE_REQUEST, result)
            if d < reach:
                found.append((d, own, other))
    found.sort(key=lambda entry: entry[0])
    return found[:limit]


@pytest.mark.parametrize(("turning", "least"), [(False, 30), (True, 5)])
def test_a_moving_base_takes_the_last_pairs_again_and_finds_the_closest(
    turning, least, mounted_robots, monkeypatch
):
    robot = mounted_robots["panda"]
    scene = ring()
    model, obstacles, found = CollisionModel(robot), Obstacles(scene), Contacts(4)
    twin, twin_obstacles = CollisionModel(robot), Obstacles(scene)
    answers = []

    def counted(*args):
        answer = visit_again(*args)
        if args[0] is model:
            answers.append(answer[0] is not None)
        return answer

    monkeypatch.setattr(proximity, "visit_again", counted)
    state = robot.ready_state().replace(x=-0.06, y=0.01, phi=0.0)
    for k in range(80):
        parked = k % 10 == 9  # now and then a step with the base parked (the arm moving)
        state = state.replace(
            x=state.x + (0.0 if parked else 1.5e-3),
            phi=state.phi + (3e-3 if turning and not parked else 0.0),
            q=state.q + 1e-4,
        )
        model.update(state)
        near_contacts(model, obstacles, [], 0.3, 4, out=found)
        expected = brute_force(model, obstacles, 0.3, 4)
        assert [(c.own, c.other) for c in found] == [(own, other) for _, own, other in expected]
        assert found.distances.tolist() == [d for d, _, _ in expected]  # bit for bit
        # the same as a twin model's full visit (its table dropped: never visited again)
        twin.update(state)
        twin.pair_table = None
        full = near_contacts(twin, twin_obstacles, [], 0.3, 4)
        np.testing.assert_array_equal(found.lines, full.lines)
        np.testing.assert_array_equal(found.normals, full.normals)
        np.testing.assert_array_equal(found.points_own, full.points_own)
        assert list(found.values) == full.distances.tolist()
        assert list(found.owners) == full.own.tolist()
    # the pairs taken again (turning, the travel's bound soon lets other candidates in), and not
    # always: both paths are checked
    assert sum(answers) >= least and not all(answers)


def test_visit_again_leaves_what_it_cannot_decide_to_the_full_visit(mounted_robots):
    # candidates of another broad phase, or none kept yet: no answer, nothing computed
    robot = mounted_robots["panda"]
    model, obstacles = CollisionModel(robot), Obstacles(ring())
    model.update(robot.ready_state().replace(x=0.0, y=0.0, phi=0.0))
    _, pairs, _ = obstacle_pairs(model, obstacles, 0.3)
    assert visit_again(model, obstacles, pairs, 0.3, 4) == (None, False)
    near_contacts(model, obstacles, [], 0.3, 4)
    assert visit_again(model, obstacles, list(pairs), 0.3, 4) == (None, False)
    closest, computed = visit_again(model, obstacles, pairs, 0.3, 4)  # the same state
    assert closest is not None and not computed
    assert [(own, other) for _, _, _, own, other in closest] == [
        (own, other) for _, own, other in brute_force(model, obstacles, 0.3, 4)
    ]


def test_write_obstacles_writes_what_write_does(mounted_robots):
    robot = mounted_robots["panda"]
    model, obstacles = CollisionModel(robot), Obstacles(ring())
    model.update(robot.ready_state().replace(x=0.02, y=-0.01, phi=0.1))
    near_contacts(model, obstacles, [], 0.3, 4)
    closest = model.pair_table.closest
    a, b = Contacts(4), Contacts(4)
    a.clear()
    a.write_obstacles(model, closest)
    distances, _, results, owns, others = zip(*closest, strict=True)
    b.clear()
    b.write(distances, owns, (-1,) * len(owns), others, results)
    assert a.count == b.count == 4 and not a.robots and not b.robots
    for name in ("distances", "own", "peer", "other", "lines", "points_own", "normals"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert np.isnan(a.points_other).all()
    assert a.holds(model, list(results)) and not b.holds(model, list(results))


def test_the_float_bounds_and_shares_are_those_of_the_array_formulas(mounted_robots):
    robot = mounted_robots["panda"]
    gains = AvoidanceGains(max_pairs=16)
    limit = CollisionAvoidance(robot, ring(), gains)
    d_s, d_i = gains.safety_distance, gains.influence_distance
    distances = [-0.01, 0.0, d_s, 0.05000000000000001, 0.1, 0.17, 0.2999999, d_i, 0.31, 0.4]
    distances += np.random.default_rng(5).uniform(-0.05, 0.35, 6).tolist()
    lows, shares = limit._floats(distances)
    array = np.array(distances)
    assert lows == gains.lower(array).tolist()  # bit for bit
    expected = limit.repulsion(
        [proximity.Contact(d, 0, -1, 0, *[np.zeros(3)] * 3) for d in distances], array
    )
    assert shares == expected.tolist()
    assert 0.0 in shares and gains.repulsion in shares  # both clips reached
