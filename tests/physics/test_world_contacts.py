"""Who touches whom in a MuJoCo world: robots each other, the object the obstacles, nobody itself.

A world of several robots gives every robot shape a collision bit the other robots' shapes take,
and excludes every pair of one robot's bodies; the carried object touches the obstacles only.
Checked against MuJoCo's own filter rules (bits, welded bodies and parents, exclusions) and
against what MuJoCo does: two bases driven head on stop at each other, where the kinematic plant
drives them through (coal's distance), and an object placed into an obstacle makes a contact
as deep as the closed form.
"""

from __future__ import annotations

import numpy as np
import pytest

from wmm_pin import WMM, Command
from wmm_pin.collision_model import CollisionModel
from wmm_pin.errors import PhysicsModelError
from wmm_pin.kinematics import ee_position
from wmm_pin.physics import PhysicsOptions
from wmm_pin.physics.member import WorldRobot
from wmm_pin.physics.model import robot_spec
from wmm_pin.physics.world import ObjectSpec, World
from wmm_pin.plant import KinematicPlant
from wmm_pin.proximity import closest_distances
from wmm_pin.scene import Obstacle, Scene
from wmm_pin.sim_options import SimOptions

FAR = Scene((Obstacle("box", (0.2, 0.2, 0.2), (30.0, 30.0, 0.1)),))
PLATE = ObjectSpec((0.4, 0.4, 0.02), 1.0, (0.01, 0.01, 0.02), ((0, (0.0, 0.0, 0.0)),))


@pytest.fixture(scope="module")
def panda():
    return WMM.mount("panda")


def _may_touch(model, a: int, b: int) -> bool:
    """MuJoCo's filter of a geom pair: bits, one welded body or a parent's, an exclusion."""
    contype, affinity = model.geom_contype, model.geom_conaffinity
    if not (contype[a] & affinity[b] or contype[b] & affinity[a]):
        return False
    weld_a, weld_b = (int(model.body_weldid[model.geom_bodyid[g]]) for g in (a, b))
    if weld_a == weld_b:
        return False
    parent_a, parent_b = (int(model.body_weldid[model.body_parentid[w]]) for w in (weld_a, weld_b))
    if weld_a and weld_b and (weld_a == parent_b or weld_b == parent_a):
        return False
    first, second = sorted((int(model.geom_bodyid[a]), int(model.geom_bodyid[b])))
    return (first << 16) + second not in set(model.exclude_signature.tolist())


def _kinds(world: World) -> list[str]:
    """Each geom as ``floor``, ``obstacle``, ``object``, ``r<i> arm`` or ``r<i> base``."""
    model, kinds = world.model, []
    for g in range(model.ngeom):
        name = model.geom(g).name
        root = int(model.body_rootid[model.geom_bodyid[g]])
        if name in ("floor", "object_shape") or name.startswith("obstacle"):
            kinds.append(name.rstrip("0123456789").replace("_shape", ""))
        else:
            owner = model.body(root).name.split("/")[0]
            kinds.append(f"{owner} {'arm' if '/arm_shape_' in name else 'base'}")
    return kinds


def _met(world: World) -> dict[str, set[str]]:
    """For each kind of geom, the kinds of geom MuJoCo lets it touch (own robot as ``self``)."""
    kinds, model = _kinds(world), world.model
    met: dict[str, set[str]] = {}
    for a in range(model.ngeom):
        mine = met.setdefault(kinds[a].replace("r1", "r0"), set())
        for b in range(model.ngeom):
            if b != a and _may_touch(model, a, b):
                owner = kinds[a].split()[0]
                if owner[0] != "r":  # floor, obstacle, object
                    mine.add(kinds[b])
                    continue
                other = kinds[b].replace(owner, "self")
                mine.add(other.replace("r0", "other").replace("r1", "other"))
    return met


def test_in_a_team_world_robots_touch_each_other_and_the_object_the_obstacles(panda):
    physics = PhysicsOptions()
    specs = [robot_spec(panda, physics, arm_shapes=True) for _ in range(2)]
    met = _met(World(specs, physics, PLATE, scene=FAR))
    assert met == {
        "floor": {"r0 base", "r1 base"},
        "obstacle": {"r0 base", "r1 base", "r0 arm", "r1 arm", "object"},
        "object": {"obstacle"},
        "r0 base": {"floor", "obstacle", "other base", "other arm"},
        "r0 arm": {"obstacle", "other base", "other arm"},
    }


def test_a_robot_alone_touches_the_floor_and_the_obstacles_only(panda):
    physics = PhysicsOptions()
    met = _met(World([robot_spec(panda, physics, arm_shapes=True)], physics, scene=FAR))
    assert met == {
        "floor": {"r0 base"},
        "obstacle": {"r0 base", "r0 arm"},
        "r0 base": {"floor", "obstacle"},
        "r0 arm": {"obstacle"},
    }


def _pair(panda, gap: float, arm_shapes: bool = False):
    """Two Pandas on one line facing each other, ``gap`` [m] between their bases' origins."""
    physics = PhysicsOptions()
    specs = [robot_spec(panda, physics, arm_shapes) for _ in range(2)]
    world = World(specs, physics, scene=FAR if arm_shapes else None)
    robots = [WorldRobot(world, i, panda, SimOptions()) for i in range(2)]
    ready = panda.ready_state()
    states = [ready.replace(x=0.0, y=0.0, phi=0.0), ready.replace(x=gap, y=0.0, phi=np.pi)]
    world.reset()
    for robot, state in zip(robots, states, strict=True):
        robot.place(state)
    world.forward()
    return world, robots, states


def test_robots_placed_inside_each_other_are_refused(panda):
    _, robots, _ = _pair(panda, 0.3)
    message = r"^robot 0 .* starts inside robot 1 .* clear of the other robots"
    with pytest.raises(PhysicsModelError, match=message):
        robots[0].check_clear()


def test_two_bases_driven_head_on_stop_at_each_other(panda):
    """On the kinematic plant they drive through each other (coal's distance between their shapes
    down to -0.2 m); on MuJoCo their shapes meet, hands first: contacts, no deeper than 1 cm
    (the arms' shapes matter: without them the bases stop, and the hands, reaching forward,
    pass 0.1 m into each other)."""
    world, robots, states = _pair(panda, 1.2, arm_shapes=True)  # (as a team plant has them)
    world.advance(200)  # settle
    for robot in robots:
        robot.start(0, np.random.default_rng(0))
    forward = Command(0.3, 0.0, np.zeros(panda.n_arm))
    models = [CollisionModel(panda) for _ in range(2)]
    kinematic = [KinematicPlant(panda) for _ in range(2)]
    for plant, state in zip(kinematic, states, strict=True):
        plant.reset(state)
    least = {"mujoco": np.inf, "kinematic": np.inf}
    pushed = 0.0
    for _ in range(300):  # 3 s at 0.3 m/s each: 1.8 m of closing on a 1.2 m gap
        for robot in robots:
            robot.command(forward, 0.01)
        world.advance(10)
        for plant_name, now in (
            ("mujoco", [robot.update(0.01) for robot in robots]),
            ("kinematic", [plant.step(forward, 0.01) for plant in kinematic]),
        ):
            for model, state in zip(models, now, strict=True):
                model.update(state)
            least[plant_name] = min(least[plant_name], closest_distances(models, None)[1])
        touching = world.contact_with(0)
        if touching is not None and touching[0] == "robot 1":
            pushed = max(pushed, touching[1])
    assert least["kinematic"] < -0.1
    assert -0.01 < least["mujoco"] < 0.02 and pushed > 0.0


def test_the_object_placed_into_an_obstacle_touches_it_as_deep_as_the_closed_form(panda):
    """The plate's underside 8 mm below a box's top: MuJoCo's contact between them is 8 mm deep
    (it used to pass through every obstacle)."""
    physics = PhysicsOptions()
    box = Scene((Obstacle("box", (0.3, 0.3, 0.5), (2.0, 0.0, 0.25), name="crate"),))
    world = World([robot_spec(panda, physics, True)], physics, PLATE, scene=box)
    world.reset()
    world.place_robot(0, (0.0, 0.0, 0.0), panda.ready_state().q)
    world.place_object((2.0, 0.05, 0.5 + 0.01 - 0.008, 0.3))
    world.forward()
    model, data = world.model, world.data
    depths = [
        -data.contact[k].dist
        for k in range(data.ncon)
        if {model.geom(data.contact[k].geom1).name, model.geom(data.contact[k].geom2).name}
        == {"object_shape", "obstacle0"}
    ]
    assert depths and max(depths) == pytest.approx(0.008, abs=1e-6)
    assert float(ee_position(panda, panda.ready_state())[0]) < 1.0  # the robot is far from it


def test_beyond_one_bit_per_robot_they_share_one_and_exclude_their_own_pairs():
    """27 robots: more than the 26 bits of their own (MuJoCo's contype is 32 bits)."""
    physics = PhysicsOptions()
    paper = WMM.paper()
    world = World([robot_spec(paper, physics) for _ in range(27)], physics)
    model, kinds = world.model, _kinds(world)
    assert model.nexclude > 0
    robots = [g for g, kind in enumerate(kinds) if kind.endswith(" base")]
    for a in robots[:: len(robots) // 9]:
        owner = kinds[a].split()[0]
        met = {
            kinds[b].split()[0] for b in range(model.ngeom) if b != a and _may_touch(model, a, b)
        }
        assert owner not in met and met == {"floor"} | {f"r{i}" for i in range(27)} - {owner}
