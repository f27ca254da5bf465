"""What the collision step keeps between steps is what it would compute afresh.

The bound on the sphere centres' move (:attr:`CollisionModel.centre_travel`) against the
centres Pinocchio places, and the travel of every point of a shape against points Pinocchio
places; the pairs kept while their shapes have not moved (a parked base, an
arm at rest) against a model that computes every pair again; the damper rows of a fill that
kept its block against those of a fresh limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.distance_limit import AvoidanceGains, CollisionAvoidance
from wmm_pin.collision_model import CollisionModel
from wmm_pin.contacts import Contacts
from wmm_pin.proximity import Obstacles, near_contacts
from wmm_pin.scene import Obstacle, Scene
from wmm_pin.state import State


def posts() -> Scene:
    """Short posts round the base at unequal distances (no ties), and a tall one by the arm."""
    ring = [
        Obstacle("cylinder", (0.05, 0.2), (r * math.cos(a), r * math.sin(a), 0.1))
        for r, a in zip((0.5, 0.52, 0.55, 0.58), (0.8, 2.3, 3.9, 5.5), strict=True)
    ]
    return Scene((*ring, Obstacle("box", (0.1, 0.1, 1.6), (0.75, 0.3, 0.8), yaw=0.3)))


def moved(state: State, rng: np.random.Generator, base: bool, arm: bool) -> State:
    step = 0.004
    if base:
        state = state.replace(
            x=state.x + rng.normal(0.0, step), y=state.y + rng.normal(0.0, step),
            phi=state.phi + rng.normal(0.0, step),
        )  # fmt: skip
    if arm:
        state = state.replace(q=state.q + rng.normal(0.0, step, state.q.shape[0]))
    return state


@pytest.mark.parametrize("name", ["panda", "compact"])
def test_no_sphere_centre_moves_farther_than_the_bound(name, mounted_robots):
    robot = mounted_robots[name]
    model, rng = CollisionModel(robot), np.random.default_rng(5)
    for scale in (1e-3, 0.05, 1.0):
        for _ in range(20):
            a = robot.ready_state().replace(
                x=rng.normal(), y=rng.normal(), phi=rng.uniform(-3.0, 3.0),
                q=robot.ready_state().q + rng.normal(0.0, 0.5, robot.n_arm),
            )  # fmt: skip
            b = a.replace(
                x=a.x + rng.normal(0.0, scale), y=a.y + rng.normal(0.0, scale),
                phi=a.phi + rng.normal(0.0, scale), q=a.q + rng.normal(0.0, scale, robot.n_arm),
            )  # fmt: skip
            model.update(a)
            before, travel = model.centres.copy(), model.centre_travel
            model.update(b)
            farthest = float(np.linalg.norm(model.centres - before, axis=1).max())
            bound = model.centre_travel - travel
            assert farthest <= bound + 1e-12
            assert bound < 20.0 * farthest + 1e-9  # a bound, not a refusal


@pytest.mark.parametrize("name", ["panda", "compact"])
def test_no_point_of_a_shape_moves_farther_than_the_travel(name, mounted_robots):
    # points on each bounding sphere (in its object's frame), placed by Pinocchio at every
    # state of a walk of a few steps, against the growth of CollisionModel.travel over it
    robot = mounted_robots[name]
    model, rng = CollisionModel(robot), np.random.default_rng(7)
    shapes = list(model.geometry.geometryObjects)
    local = []  # per object: points on its bounding sphere, in its own frame, (8, 3)
    for k, obj in enumerate(shapes):
        directions = rng.normal(size=(8, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        local.append(np.asarray(obj.geometry.aabb_center) + model.radii[k] * directions)

    def points() -> np.ndarray:
        return np.array([[model.placement(k).act(p) for p in pts] for k, pts in enumerate(local)])

    for scale in (1e-3, 0.05, 0.5):
        state = robot.ready_state().replace(
            x=rng.normal(), y=rng.normal(), phi=rng.uniform(-3.0, 3.0),
            q=robot.ready_state().q + rng.normal(0.0, 0.5, robot.n_arm),
        )  # fmt: skip
        model.update(state)
        before, travel, centre_travel = points(), model.travel, model.centre_travel
        base_travel = model.joint_travel[1]
        centres = model.centres.copy()
        for _ in range(4):  # a walk: the bound is the sum of the steps' bounds
            state = state.replace(
                x=state.x + rng.normal(0.0, scale), y=state.y + rng.normal(0.0, scale),
                phi=state.phi + rng.normal(0.0, scale),
                q=state.q + rng.normal(0.0, scale, robot.n_arm),
            )  # fmt: skip
            model.update(state)
        assert math.isfinite(model.travel)
        farthest = float(np.linalg.norm(points() - before, axis=2).max())
        assert farthest <= model.travel - travel + 1e-12
        assert model.travel - travel < 40.0 * farthest + 1e-9  # a bound, not a refusal
        moved = float(np.linalg.norm(model.centres - centres, axis=1).max())
        assert moved <= model.centre_travel - centre_travel + 1e-12
        assert model.centre_travel - centre_travel <= model.travel - travel
        on_base = [k for k, joint in enumerate(model.joint_of) if joint == 1]
        base = float(np.linalg.norm(points()[on_base] - before[on_base], axis=2).max())
        assert base <= model.joint_travel[1] - base_travel + 1e-12
        assert model.joint_travel[1] - base_travel <= model.travel - travel


def _pairs(found: Contacts) -> dict[tuple[int, int], np.ndarray]:
    return {(c.own, c.other): np.array([c.distance, *c.point_own, *c.normal]) for c in found}


@pytest.mark.parametrize(("base", "arm"), [(False, True), (True, False), (True, True)])
def test_pairs_kept_while_their_shapes_rest_are_those_computed_afresh(base, arm, mounted_robots):
    robot = mounted_robots["panda"]
    scene, rng = posts(), np.random.default_rng(9)
    model, obstacles, found = CollisionModel(robot), Obstacles(scene), Contacts(4)
    fresh, fresh_obstacles = CollisionModel(robot), Obstacles(scene)
    state = robot.ready_state().replace(x=0.0, y=0.0, phi=0.0)
    kept = 0
    for _ in range(40):
        state = moved(state, rng, base, arm)
        model.update(state)
        writes = found.writes
        near_contacts(model, obstacles, [], 0.3, 4, out=found)
        kept += found.writes == writes
        fresh.state, fresh.broad_phase, fresh.pair_table = None, None, None
        fresh.update(state)
        expected = _pairs(near_contacts(fresh, fresh_obstacles, [], 0.3, 4))
        got = _pairs(found)
        assert got.keys() == expected.keys() and len(got) == 4
        for pair, values in expected.items():  # the same numbers, bit for bit
            np.testing.assert_array_equal(got[pair], values)
    # with the base parked the base's pairs are kept, and so is the block
    assert (kept > 0) == (not base)


def test_a_moving_base_computes_little_more_than_its_closest_pairs(mounted_robots):
    # a symmetric ring of posts (pairs at equal distances: ties) and a base driving and
    # turning slowly through it, the arm moving: the pairs found, in their order, are those of
    # a model that computes every candidate afresh, and most steps compute the 4 closest only
    # (48 of 60 when written)
    robot = mounted_robots["panda"]
    ring = [
        Obstacle("cylinder", (0.05, 0.2), (0.5 * math.cos(a), 0.5 * math.sin(a), 0.1))
        for a in math.pi / 4 + np.arange(4) * math.pi / 2
    ]
    model, obstacles, found = CollisionModel(robot), Obstacles(Scene(tuple(ring))), Contacts(4)
    state = robot.ready_state().replace(x=-0.05, y=0.0, phi=0.0)
    few = 0
    for _ in range(60):
        state = state.replace(x=state.x + 1e-3, phi=state.phi + 2e-4, q=state.q + 5e-4)
        model.update(state)
        near_contacts(model, obstacles, [], 0.3, 4, out=found)
        few += sum(s == model.step for s in model.pair_table.steps) <= 4
        fresh = CollisionModel(robot)
        fresh.update(state)
        expected = near_contacts(fresh, Obstacles(Scene(tuple(ring))), [], 0.3, 4)
        assert [(c.own, c.other) for c in found] == [(c.own, c.other) for c in expected]
        np.testing.assert_array_equal(found.distances, expected.distances)
        np.testing.assert_array_equal(found.lines, expected.lines)
        normals, points = found.normals, found.points_own  # (n, p x n), the rows' lines
        np.testing.assert_allclose(
            found.lines, np.hstack([normals, np.cross(points, normals)]), rtol=0.0, atol=1e-15
        )
    assert few >= 40


def test_a_fill_that_keeps_its_block_leaves_what_a_fresh_fill_writes(mounted_robots):
    robot = mounted_robots["panda"]
    scene, gains, rng = posts(), AvoidanceGains(max_pairs=4), np.random.default_rng(2)
    limit = CollisionAvoidance(robot, scene, gains)
    n = robot.n_inputs
    rows, lower, upper = np.zeros((4, n)), np.full(4, -1e30), np.full(4, 1e30)
    state = robot.ready_state().replace(x=0.0, y=0.0, phi=0.0)
    unchanged = 0
    for k in range(12):
        state = moved(state, rng, base=k % 4 == 3, arm=True)  # parked, then a base step
        gradient = np.zeros(n)
        limit.fill(0.01 * k, state, rows, lower, upper, gradient)
        unchanged += not limit.changed
        fresh = CollisionAvoidance(robot, scene, gains, model=CollisionModel(robot))
        rows_f, lower_f, upper_f = np.zeros((4, n)), np.full(4, -1e30), np.full(4, 1e30)
        gradient_f = np.zeros(n)
        fresh.fill(0.01 * k, state, rows_f, lower_f, upper_f, gradient_f)
        np.testing.assert_array_equal(rows, rows_f)
        np.testing.assert_array_equal(lower, lower_f)
        np.testing.assert_array_equal(upper, upper_f)
        np.testing.assert_array_equal(gradient, gradient_f)
    assert unchanged >= 3  # steps with the base parked kept the block
