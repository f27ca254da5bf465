"""The arm's collision shapes in the MuJoCo world: where Pinocchio puts them, touching obstacles.

In a world with obstacles, every arm link carries the shapes of the robot's collision model
(:mod:`wmm_pin.physics.arm_shapes`). They are checked against Pinocchio's own placement of the
same shapes (the hulls' vertices, point for point), and against MuJoCo's contact forces and
coal's distances: an arm swung into a post meets it, where the kinematic plant swings it
through.
"""

from __future__ import annotations

import coal
import mujoco
import numpy as np
import pytest

from wmm_pin import WMM, Command, State, urdf_path
from wmm_pin.collision_model import CollisionModel
from wmm_pin.errors import InvalidURDF, PhysicsModelError
from wmm_pin.kinematics import ee_position
from wmm_pin.physics import MujocoPlant, PhysicsOptions
from wmm_pin.physics.model import robot_spec
from wmm_pin.physics.world import World
from wmm_pin.plant import KinematicPlant
from wmm_pin.proximity import Obstacles, closest_distances
from wmm_pin.scene import Obstacle, Scene

FAR = Scene((Obstacle("box", (0.2, 0.2, 0.2), (30.0, 30.0, 0.1)),))


@pytest.fixture(scope="module")
def panda():
    return WMM.mount("panda")


def _world_vertices(model, data, geom):
    """A mesh geom's vertices in the world, shape (n, 3)."""
    mesh = model.geom_dataid[geom]
    start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    local = model.mesh_vert[start : start + count]
    return data.geom_xpos[geom] + local @ data.geom_xmat[geom].reshape(3, 3).T


def test_the_arm_shapes_are_where_pinocchio_places_them(panda):
    physics = PhysicsOptions()
    world = World([robot_spec(panda, physics, arm_shapes=True)], physics, scene=FAR)
    model, data = world.model, world.data
    geoms = [g for g in range(model.ngeom) if model.geom(g).name.startswith("r0/arm_shape_")]
    collision = CollisionModel(panda)
    arm = {panda.model.getJointId(name) for name in panda.arm_joints}
    objects = [o for o in collision.geometry.geometryObjects if o.parentJoint in arm]
    assert len(geoms) == len(objects) == 16  # 7 links and the hand as hulls, 8 finger boxes
    rng = np.random.default_rng(7)
    for _ in range(3):
        state = State(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3),
                      rng.uniform(panda.q_lower, panda.q_upper))  # fmt: skip
        world.place_robot(0, state.pose, np.array(state.q))
        world.forward()
        collision.update(state)
        for geom, obj in zip(geoms, objects, strict=True):
            pose = collision.poses[collision.names.index(obj.name)]
            assert model.geom_contype[geom] == 4 and model.geom_conaffinity[geom] == 0
            if isinstance(obj.geometry, coal.Box):
                np.testing.assert_allclose(data.geom_xpos[geom], pose.translation, atol=1e-9)
                np.testing.assert_allclose(
                    data.geom_xmat[geom].reshape(3, 3), pose.rotation, atol=1e-9
                )
                np.testing.assert_allclose(model.geom_size[geom], obj.geometry.halfSide)
                continue
            ours = np.asarray(obj.geometry.points()) @ pose.rotation.T + pose.translation
            theirs = _world_vertices(model, data, geom)
            gaps = np.linalg.norm(theirs[:, None, :] - ours[None, :, :], axis=2)
            assert gaps.min(axis=1).max() < 1e-6  # each of MuJoCo's vertices is one of ours
            assert gaps.min(axis=0).max() < 1e-6  # and each of ours is one of MuJoCo's


def test_without_obstacles_the_arm_has_no_shapes_and_with_them_touches_nothing_else(panda):
    plain = MujocoPlant(panda)
    assert not any("arm_shape" in plain.world.model.geom(g).name
                   for g in range(plain.world.model.ngeom))  # fmt: skip
    plant = MujocoPlant(panda, scene=FAR)
    plant.reset(panda.ready_state())
    rest = Command(0.0, 0.0, np.zeros(panda.n_arm))
    for _ in range(300):
        plant.step(rest, 1e-3)
    model, data = plant.world.model, plant.world.data
    for i in range(data.ncon):  # the floor under the wheels and casters only
        for geom in (data.contact[i].geom1, data.contact[i].geom2):
            assert not model.geom(geom).name.startswith("r0/arm_shape_")


def _swing(panda, plant, seconds=1.4):
    """Turn the Panda's first joint at 0.6 rad/s from the ready posture, the base held.

    Returns the least signed distance between the robot and the scene's post over the run
    (coal, on the robot's true joint positions) and the largest contact force [N] MuJoCo
    reports between the arm's shapes and the post (0 on a plant without contacts).
    """
    scene = Scene((Obstacle("cylinder", (0.03, 2.0), POST, name="post"),))
    collision, obstacles = CollisionModel(panda), Obstacles(scene)
    plant.reset(panda.ready_state())
    qdot = np.zeros(panda.n_arm)
    qdot[0] = 0.6
    least, strongest, push = np.inf, 0.0, np.zeros(6)
    world = getattr(plant, "world", None)
    for _ in range(round(seconds / 1e-3)):
        plant.step(Command(0.0, 0.0, qdot), 1e-3)
        collision.update(plant.state)
        least = min(least, closest_distances([collision], obstacles)[0])
        if world is None:
            continue
        model, data = world.model, world.data
        for i in range(data.ncon):
            contact = data.contact[i]
            names = {model.geom(contact.geom1).name, model.geom(contact.geom2).name}
            if "obstacle0" in names and any(n.startswith("r0/arm_shape_") for n in names):
                mujoco.mj_contactForce(model, data, i, push)
                strongest = max(strongest, abs(push[0]))
    return least, strongest


#: A thin post 0.7 rad round the Panda's first joint from its hand in the ready posture.
POST = (0.4147, 0.1977, 1.0)


def test_an_arm_swung_into_a_post_is_held_out_of_it(panda):
    """The kinematic plant swings the arm through the post (coal's distance goes well below
    zero); on MuJoCo the arm's shapes meet it: contact forces, and the arm yields round it
    (its other joints give way) without going in."""
    ready = panda.ready_state()
    hand, turned = ee_position(panda, ready), ee_position(panda, ready.replace(
        q=ready.q + np.eye(panda.n_arm)[0] * 0.7))  # fmt: skip
    np.testing.assert_allclose(turned[:2], POST[:2], atol=1e-3)
    assert np.linalg.norm(hand[:2] - np.array(POST[:2])) > 0.11  # the hand starts clear
    scene = Scene((Obstacle("cylinder", (0.03, 2.0), POST, name="post"),))
    through, _ = _swing(panda, KinematicPlant(panda))
    held, force = _swing(panda, MujocoPlant(panda, scene=scene))
    assert through < -0.02  # [m]: 2 cm and more inside the post
    assert held > -0.002 and force > 10.0  # [m], [N]


def test_an_arm_that_starts_inside_an_obstacle_is_refused(panda):
    hand = ee_position(panda, panda.ready_state())
    crate = Scene((Obstacle("box", (0.1, 0.1, 0.1), tuple(hand), name="crate"),))
    with pytest.raises(PhysicsModelError, match="starts inside 'crate'"):
        MujocoPlant(panda, scene=crate).reset(panda.ready_state())


def _cube_obj(path):
    """A cube of half-side 1 as an OBJ file (8 vertices, 6 quads)."""
    corners = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    quads = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    lines = [f"v {x} {y} {z}" for x, y, z in corners] + [
        f"f {a} {b} {c} {d}" for a, b, c, d in quads
    ]
    path.write_text("\n".join(lines) + "\n")


def _arm_shapes(tmp_path, geometry):
    """The types of the arm shapes MuJoCo gets, with a scene, for ``geometry`` on link2."""
    collision = f"<collision><geometry>{geometry}</geometry></collision>"
    text = urdf_path("paper_wmm").read_text()
    new = text.replace('<link name="link2">', '<link name="link2">' + collision, 1)
    assert new != text
    (tmp_path / "robot.urdf").write_text(new)
    robot = WMM.from_urdf(tmp_path / "robot.urdf", "ee_link")
    plant = MujocoPlant(robot, scene=FAR)
    plant.reset(State(0.0, 0.0, 0.0, np.zeros(robot.n_arm)))
    model = plant.world.model
    names = [model.geom(g).name for g in range(model.ngeom)]
    return [model.geom_type[g] for g, n in enumerate(names) if n.startswith("r0/arm_shape_")]


@pytest.mark.parametrize(
    ("scale", "shapes"),
    [("1e-5 1e-5 1e-5", 0), ("1e-4 1e-4 4e-10", 1)],
    ids=["a speck, left out", "a sliver under MuJoCo's least volume, kept"],
)
def test_a_tiny_or_thin_hull_on_the_arm_compiles(tmp_path, scale, shapes):
    """MuJoCo refused to compile the world ("mesh volume is too small") with a scene, where the
    same robot compiled without one: a hull of 2e-5 m, or one of 2e-4 m by 8e-10 m."""
    _cube_obj(tmp_path / "cube.obj")
    kinds = _arm_shapes(tmp_path, f'<mesh filename="cube.obj" scale="{scale}"/>')
    assert kinds == [mujoco.mjtGeom.mjGEOM_MESH] * shapes


@pytest.mark.parametrize(
    ("geometry", "shapes"),
    [('<sphere radius="0"/>', 0), ('<box size="0.1 0 0.1"/>', 0),
     ('<cylinder radius="0.01" length="0"/>', 0), ('<cylinder radius="0" length="0.1"/>', 0),
     ('<box size="0.1 0.02 0.1"/>', 1)],
)  # fmt: skip
def test_a_primitive_of_zero_size_on_the_arm_is_left_out(tmp_path, geometry, shapes):
    """coal takes a sphere, box or cylinder with a size of zero; MuJoCo refused to compile the
    world with a scene ("size must be positive"), where the robot compiled without one."""
    kinds = _arm_shapes(tmp_path, geometry)
    assert len(kinds) == shapes


def test_a_collision_mesh_that_cannot_load_is_named_with_a_scene_only(tmp_path):
    """The arm's shapes come from the collision model: with a scene, an unreadable mesh is the
    collision model's named error (the plant builds without a scene, the arm then touching
    nothing); not a crash, nor MuJoCo's compiler."""
    (tmp_path / "broken.stl").write_bytes(b"solid broken\n facet normal 0 0 1\n nonsense\n")
    with pytest.raises(InvalidURDF, match=r"cannot load the collision geometry .*'broken\.stl'"):
        _arm_shapes(tmp_path, '<mesh filename="broken.stl"/>')
    robot = WMM.from_urdf(tmp_path / "robot.urdf", "ee_link")
    MujocoPlant(robot).reset(State(0.0, 0.0, 0.0, np.zeros(robot.n_arm)))


def test_a_team_robot_whose_arm_is_placed_in_an_obstacle_is_refused(panda):
    """The team plant: each robot's arm has its shapes, and each robot is checked as placed
    (untested before: without that check the crate pushed the arm out while the team settled,
    and the run started)."""
    from multi.mujoco_team_plant import MujocoTeamPlant
    from multi.object_path import LinePath2, ObjectTrajectory
    from multi.payload import Payload
    from multi.team import Team

    height = float(ee_position(panda, panda.ready_state())[2])
    team = Team(
        [panda, panda], Payload.bar(1.2, mass=2.0), ObjectTrajectory(LinePath2(1.0), height)
    )
    model = MujocoTeamPlant(team, scene=FAR).world.model
    owners = [model.geom(g).name.split("/")[0] for g in range(model.ngeom)
              if "/arm_shape_" in model.geom(g).name]  # fmt: skip
    assert owners.count("r0") == owners.count("r1") == 16
    hand = ee_position(panda, team.start[1])
    crate = Scene((Obstacle("box", (0.1, 0.1, 0.1), tuple(hand), name="crate"),))
    with pytest.raises(PhysicsModelError, match=r"^robot 1 .* starts inside 'crate' .* as placed"):
        MujocoTeamPlant(team, scene=crate).reset(team.start)
