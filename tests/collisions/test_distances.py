"""Distances against closed forms, and the damper rows against finite differences.

The shipped base (``urdf/mobile_base.urdf``) has a 0.56 m x 0.34 m chassis box centred on the
axle, 0.06 m to 0.26 m above the ground; its wheels and casters lie inside that footprint along
x, so behind the base its closest shape is the chassis' rear face at x = -0.28 m.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from controllers.distance_limit import AvoidanceGains, CollisionAvoidance, point_rows
from wmm_pin.collision_model import CollisionModel
from wmm_pin.errors import CollisionError, InvalidParameter, InvalidURDF
from wmm_pin.kinematics import body_velocity
from wmm_pin.proximity import Obstacles, closest_distances, near_contacts, shape_distance
from wmm_pin.resources import urdf_path
from wmm_pin.robot import WMM
from wmm_pin.scene import Obstacle, Scene
from wmm_pin.state import Command, State

HALF_LENGTH = 0.28  # half the chassis length of urdf/mobile_base.urdf [m]


@pytest.fixture(scope="module")
def compact() -> WMM:
    return WMM.mount(urdf_path("compact_arm"))


@pytest.fixture(scope="module")
def model(compact) -> CollisionModel:
    return CollisionModel(compact)


def closest_to(model: CollisionModel, obstacle: Obstacle, state: State) -> float:
    model.state = None
    model.update(state)
    return closest_distances([model], Obstacles(Scene((obstacle,))))[0]


def test_geometry_comes_from_the_urdf_collision_elements(model):
    assert not model.fallback
    assert "base_link_0" in model.names
    assert {"left_wheel_0", "right_wheel_0"} <= set(model.names)


UNREADABLE = (
    # first, as urdfdom stops reading a link's shapes at the first it cannot read: a visual
    # whose material has no name, then one whose colour is not numbers
    "<visual><geometry><box size='0.01 0.01 0.01'/></geometry><material/></visual>"
    "<visual><geometry><box size='0.01 0.01 0.01'/></geometry>"
    "<material name='m'><color rgba='a b c d'/></material></visual>"
    '<collision><geometry><capsule radius="0.05" length="0.2"/></geometry></collision>'
    "<collision><geometry/></collision>"
    "<visual><geometry><sphere/></geometry></visual>"
    "<collision><origin xyz='0 0 0'/></collision>"
)
#: The robot's own materials urdfdom cannot read: no name, no colour nor texture, one twice.
UNREADABLE_MATERIALS = (
    "<material><color rgba='1 0 0 1'/></material><material name='bare'/>"
    "<material name='twice'><color rgba='1 0 0 1'/></material>"
    "<material name='twice'><color rgba='0 1 0 1'/></material>"
)


def test_shapes_urdf_cannot_describe_are_left_out_and_the_others_load(tmp_path):
    """urdfdom printed an error line per link for them and Pinocchio loaded no shape at all."""
    import re
    import subprocess
    import sys

    text = urdf_path("paper_wmm").read_text()
    hostile = re.sub(r"(<link name=\"[^\"]+\"\s*>)", r"\1" + UNREADABLE, text)
    assert hostile.count("<capsule") == text.count("<link ")
    hostile = hostile.replace(
        '<robot name="paper_wmm">', '<robot name="paper_wmm">' + UNREADABLE_MATERIALS
    )
    assert UNREADABLE_MATERIALS in hostile
    path = tmp_path / "robot.urdf"
    path.write_text(hostile)
    loaded, plain = CollisionModel(WMM.from_urdf(path)), CollisionModel(WMM.paper())
    assert not loaded.fallback and loaded.names == plain.names
    command = [sys.executable, "-m", "wmm_pin.cli", "inspect", str(path)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0 and "Error" not in done.stderr, done.stderr
    assert done.stderr.count("element(s) that URDF cannot describe are left out") == 1
    path.write_text(
        text.replace('<robot name="paper_wmm">', '<robot name="paper_wmm" version="2.0">')
    )
    with pytest.raises(InvalidURDF, match="version must be 1.0, 1.1 or 1.2"):
        WMM.from_urdf(path)


@pytest.mark.parametrize("phi", [0.0, 0.5 * math.pi, 2.0])
def test_box_behind_the_base_closed_form(compact, model, phi):
    # a 0.4 m box whose near face is parallel to the chassis' rear face, 1 m behind its centre
    c, s = math.cos(phi), math.sin(phi)
    state = compact.ready_state().replace(x=0.3, y=-0.2, phi=phi)
    centre = (0.3 - 1.0 * c, -0.2 - 1.0 * s, 0.5)
    box = Obstacle("box", (0.4, 0.4, 1.0), centre, yaw=phi)
    assert closest_to(model, box, state) == pytest.approx(1.0 - 0.2 - HALF_LENGTH, abs=1e-6)


def test_cylinder_and_turned_box_closed_forms(compact, model):
    state = compact.ready_state().replace(x=0.0, y=0.0, phi=0.0)
    pillar = Obstacle("cylinder", (0.15, 1.0), (-1.0, 0.0, 0.5))
    assert closest_to(model, pillar, state) == pytest.approx(1.0 - 0.15 - HALF_LENGTH, abs=1e-6)
    # turned by 45 degrees, the box shows the base its vertical edge, a / sqrt(2) from its centre
    corner = Obstacle("box", (0.4, 0.4, 1.0), (-1.0, 0.0, 0.5), yaw=math.pi / 4)
    expected = 1.0 - 0.4 / math.sqrt(2.0) - HALF_LENGTH
    assert closest_to(model, corner, state) == pytest.approx(expected, abs=1e-6)


def test_overlap_is_a_negative_distance(compact, model):
    state = compact.ready_state().replace(x=0.0, y=0.0, phi=0.0)
    box = Obstacle("box", (0.4, 0.4, 1.0), (-0.4, 0.0, 0.5))  # 0.08 m into the chassis
    assert closest_to(model, box, state) == pytest.approx(-0.08, abs=1e-6)


def test_robot_robot_distance_closed_form(compact):
    # two bases back to back on the x axis, 1.2 m apart: rear faces 1.2 - 2 * 0.28 apart
    a, b = CollisionModel(compact), CollisionModel(WMM.mount(urdf_path("compact_arm")))
    a.update(compact.ready_state().replace(x=0.0, y=0.0, phi=0.0))
    b.update(compact.ready_state().replace(x=-1.2, y=0.0, phi=math.pi))
    assert closest_distances([a, b], None)[1] == pytest.approx(1.2 - 2 * HALF_LENGTH, abs=1e-6)


def test_shape_distance_witness_points_and_normal():
    import coal

    one = coal.Box(1.0, 1.0, 1.0)
    d, pa, pb, n = shape_distance(
        one, pin.SE3.Identity(), coal.Cylinder(0.2, 1.0), pin.SE3(np.eye(3), np.array([1.0, 0, 0]))
    )
    assert d == pytest.approx(0.3, abs=1e-9)
    assert pa[0] == pytest.approx(0.5) and pb[0] == pytest.approx(0.8)
    np.testing.assert_allclose(n, [1.0, 0.0, 0.0], atol=1e-9)


def robot_and_box(name: str, mounted_robots):
    robot = mounted_robots[name]
    rng = np.random.default_rng(3)
    state = robot.ready_state().replace(q=robot.ready_state().q + rng.normal(0.0, 0.3, robot.n_arm))
    state = state.replace(x=0.1, y=-0.2, phi=0.4)
    box = Obstacle("box", (0.3, 0.3, 1.5), (0.55, 0.2, 0.75), yaw=0.2)
    return robot, state, box


@pytest.mark.parametrize("name", ["panda", "compact"])
def test_damper_rows_match_finite_differences_of_the_distance(name, mounted_robots):
    robot, state, box = robot_and_box(name, mounted_robots)
    model = CollisionModel(robot)
    obstacles = Obstacles(Scene((box,)))
    model.update(state)
    contacts = near_contacts(model, obstacles, [], 0.8, 12)
    assert len(contacts) >= (
        3 if name == "panda" else 1
    )  # the compact arm has no collision elements
    limit = CollisionAvoidance(robot, model=model)
    objects = np.array([c.own for c in contacts])
    rows = point_rows(
        model, limit.masks, objects, np.array([c.point_own for c in contacts]),
        np.array([c.normal for c in contacts]),
    )  # fmt: skip
    config, h = robot.configuration(state), 1e-5
    for i in range(robot.n_inputs):
        unit = np.zeros(robot.n_inputs)
        unit[i] = 1.0
        step = body_velocity(robot, Command(unit[0], unit[1], unit[2:])) * h
        moved = []
        for sign in (1.0, -1.0):  # stepped on the manifold, the base along its wheels only
            model.state = None
            model.update(robot.state(pin.integrate(robot.model, config, sign * step)))
            moved.append(
                [
                    shape_distance(
                        model.shapes[c.own], model.placement(c.own), obstacles.shapes[c.other],
                        obstacles.placements[c.other],
                    )[0]
                    for c in contacts
                ]
            )  # fmt: skip
        rate = (np.array(moved[0]) - np.array(moved[1])) / (2.0 * h)
        # d' = -n^T J(p_own) u for a still obstacle
        np.testing.assert_allclose(-rows[:, i], rate, rtol=1e-4, atol=1e-6)


def test_fill_writes_the_damper_rows_and_bounds(mounted_robots):
    robot, state, box = robot_and_box("compact", mounted_robots)
    gains = AvoidanceGains(max_pairs=4)
    limit = CollisionAvoidance(robot, Scene((box,)), gains)
    rows, lower, upper = np.ones((4, robot.n_inputs)), np.zeros(4), np.zeros(4)
    gradient = np.zeros(robot.n_inputs)
    limit.fill(0.0, state, rows, lower, upper, gradient)
    m = len(limit.contacts)
    assert 1 <= m <= 4
    d = np.array([c.distance for c in limit.contacts])
    np.testing.assert_allclose(lower[:m], -gains.damping * (d - 0.05) / (0.3 - 0.05))
    assert np.all(lower[m:] <= -1e29) and np.all(upper >= 1e29) and not rows[m:].any()
    # the repulsion rewards the rates that open the closest pairs
    assert float(gradient @ rows[0]) < 0.0


def test_overlap_with_avoidance_on_is_a_named_error(mounted_robots):
    robot = mounted_robots["compact"]
    state = robot.ready_state().replace(x=0.0, y=0.0, phi=0.0)
    limit = CollisionAvoidance(robot, Scene((Obstacle("box", (0.4, 0.4, 1.0), (-0.4, 0, 0.5)),)))
    n, pairs = robot.n_inputs, limit.rows
    with pytest.raises(CollisionError) as info:
        limit.fill(1.5, state, np.zeros((pairs, n)), np.zeros(pairs), np.zeros(pairs))
    assert info.value.t == 1.5 and info.value.distance == pytest.approx(-0.08, abs=1e-6)
    assert "base_link_0" in info.value.pair and "1.500 s" in str(info.value)


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"safety_distance": -0.1}, "safety_distance"),
        ({"influence_distance": 0.05}, "influence_distance"),
        ({"damping": 0.0}, "damping"),
        ({"max_pairs": 0}, "max_pairs"),
        ({"repulsion": math.nan}, "repulsion"),
    ],
)
def test_avoidance_gains_name_the_field(values, field):
    with pytest.raises(InvalidParameter) as info:
        AvoidanceGains(**values)
    assert info.value.field == field


def test_only_obstacles_repel(mounted_robots):
    robot = mounted_robots["compact"]
    limit = CollisionAvoidance(robot)
    contacts = [
        limit_contact(peer, d) for peer, d in ((-1, 0.1), (0, 0.1), (-1, 0.4))
    ]  # an obstacle, a robot, an obstacle beyond d_i
    share = limit.repulsion(contacts, np.array([c.distance for c in contacts]))
    gains = limit.gains
    expected = gains.repulsion * (0.3 - 0.1) / (0.3 - 0.05)
    np.testing.assert_allclose(share, [expected, 0.0, 0.0])


def limit_contact(peer: int, distance: float):
    from wmm_pin.proximity import Contact

    zero = np.zeros(3)
    return Contact(distance, 0, peer, 0, zero, zero, np.array([1.0, 0.0, 0.0]))


def test_obstacle_bounds_are_the_distances_of_spheres():
    # each obstacle's own distance function, less the radius: exact for a sphere outside the
    # obstacle, never above coal's distance (the broad phase may not drop a pair it needs)
    import coal

    obstacles = Obstacles(
        Scene(
            (
                Obstacle("box", (0.4, 0.6, 1.0), (1.0, 0.5, 0.5), yaw=0.7),
                Obstacle("cylinder", (0.2, 1.2), (-0.5, 0.3, 0.6)),
            )
        )
    )
    rng = np.random.default_rng(5)
    centres, radii = rng.uniform(-2.0, 2.0, (200, 3)), rng.uniform(0.01, 0.4, 200)
    bounds = obstacles.lower_bounds(centres, radii)
    for k in range(200):
        for j in range(2):
            exact = shape_distance(
                coal.Sphere(radii[k]), pin.SE3(np.eye(3), centres[k]), obstacles.shapes[j],
                obstacles.placements[j],
            )[0]  # fmt: skip
            if exact > 0.0:
                assert bounds[k, j] == pytest.approx(exact, abs=1e-6)
            else:  # reaching in: the bounding spheres' gap, as before
                assert bounds[k, j] <= 1e-9


@pytest.mark.parametrize("limit", [1, 4, 12])
def test_near_contacts_are_the_closest_pairs_of_all(limit, mounted_robots):
    # against every pair computed with coal, no broad phase
    robot, state, box = robot_and_box("panda", mounted_robots)
    scene = Scene((box, Obstacle("cylinder", (0.1, 1.0), (-0.3, -0.6, 0.5))))
    model, obstacles = CollisionModel(robot), Obstacles(scene)
    model.update(state)
    every = sorted(
        (
            shape_distance(
                model.shapes[own], model.placement(own), obstacles.shapes[other],
                obstacles.placements[other],
            )[0],
            own,
            other,
        )
        for own in range(len(model))
        for other in range(len(obstacles))
    )  # fmt: skip
    expected = [pair for pair in every if pair[0] < 0.8][:limit]
    found = near_contacts(model, obstacles, [], 0.8, limit)
    assert len(found) == len(expected) >= 1
    np.testing.assert_allclose(found.distances, [d for d, _, _ in expected], atol=1e-9)
    for c in found:  # unit normals along the witness points' gap, points on their shapes
        np.testing.assert_allclose(np.linalg.norm(c.normal), 1.0, atol=1e-9)
        d, point_own, _, normal = shape_distance(
            model.shapes[c.own], model.placement(c.own), obstacles.shapes[c.other],
            obstacles.placements[c.other],
        )  # fmt: skip
        assert c.distance == pytest.approx(d, abs=1e-12)
        np.testing.assert_allclose(c.point_own, point_own, atol=1e-9)
        np.testing.assert_allclose(c.normal, normal, atol=1e-9)


def test_near_contacts_while_the_last_broad_phase_is_reused(mounted_robots):
    # small steps (the obstacle pairs of the last broad phase reused, their bounds less the
    # spheres' move) and jumps (found again) give the closest pairs of every pair with coal
    from wmm_pin.proximity import COHERENCE_MARGIN

    robot, start, box = robot_and_box("panda", mounted_robots)
    start = start.replace(x=-0.1, y=0.0)  # clear of the box, the 4th pair near 0.25 m
    scene = Scene((box, Obstacle("cylinder", (0.1, 1.0), (-0.3, -0.6, 0.5))))
    model, obstacles = CollisionModel(robot), Obstacles(scene)
    rng = np.random.default_rng(11)
    reused, state = 0, start
    for k in range(60):
        origin, scale = (start, 0.05) if k % 15 == 0 else (state, 0.02 * COHERENCE_MARGIN)
        state = origin.replace(
            x=origin.x + rng.normal(0.0, scale), y=origin.y + rng.normal(0.0, scale),
            phi=origin.phi + rng.normal(0.0, scale),
            q=origin.q + rng.normal(0.0, scale, robot.n_arm),
        )  # fmt: skip
        before = model.broad_phase
        model.update(state)
        found = near_contacts(model, obstacles, [], 0.25, 4)
        reused += before is not None and model.broad_phase is before
        every = sorted(
            shape_distance(
                model.shapes[own], model.placement(own), obstacles.shapes[other],
                obstacles.placements[other],
            )[0]
            for own in range(len(model))
            for other in range(len(obstacles))
        )  # fmt: skip
        expected = [d for d in every if d < 0.25][:4]
        np.testing.assert_allclose(found.distances, expected, atol=1e-9)
    assert 10 <= reused < 60  # both paths were taken
