"""The MuJoCo plant against closed forms: wheel kinematics, rest, a held object's weight, slip.

Each check drives the plant open loop (commands straight to the plant, no controller) and reads
what MuJoCo did from the plant's true state and wheel angles; the closed forms are the
unicycle's v = r w and w_z = r (w_R - w_L) / (2 b) (eq. 15 inverted), and m g for the weight.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from _robots import shifted_paper_robot
from real_robots import FIXTURES

from multi.mujoco_team_plant import MujocoTeamPlant
from multi.object_path import LinePath2, ObjectTrajectory
from multi.payload import Payload
from multi.team import Team
from wmm_pin import WMM, Command, WheelEncoder, urdf_path
from wmm_pin.kinematics import ee_position
from wmm_pin.physics import MujocoPlant, PhysicsOptions
from wmm_pin.plant import Plant
from wmm_pin.sim_options import SimOptions

GRAVITY = 9.81


@pytest.fixture(scope="module")
def robots():
    """The paper's robot, the compact arm on the default mobile base, the shifted paper robot."""
    return {
        "paper": WMM.paper(),
        "mobile": WMM.mount(urdf_path("compact_arm")),
        "shifted": shifted_paper_robot(),
        "create3": WMM.from_urdf(FIXTURES / "locobot" / "locobot_wx250s_create3.urdf"),
        "stretch": WMM.from_urdf(
            FIXTURES / "stretch3" / "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf"
        ),
        "husky": WMM.from_urdf(FIXTURES / "husky_ur5" / "husky_ur5.urdf"),
        "husky mirrored": _mirrored_husky(),
    }


def _mirrored_husky():
    """The Husky with its right wheels' axes turned round (a positive rotation drives backwards)."""
    xml = (FIXTURES / "husky_ur5" / "husky_ur5.urdf").read_text()
    for joint in ("front_right_wheel_joint", "rear_right_wheel_joint"):
        start = xml.index(f'<joint name="{joint}"')
        end = xml.index("</joint>", start)
        xml = xml[:start] + xml[start:end].replace('xyz="0 1 0"', 'xyz="0 -1 0"') + xml[end:]
    robot = WMM.from_urdf_string(xml)
    assert [w.sign for w in robot.wheels] == [1.0, 1.0, -1.0, -1.0]
    return robot


def hold(plant, command, seconds, dt=1e-3):
    for _ in range(round(seconds / dt)):
        plant.step(command, dt)


@pytest.mark.parametrize("name", ["paper", "mobile", "shifted"])
def test_is_a_plant_and_starts_at_rest_where_placed(robots, name):
    robot = robots[name]
    plant = MujocoPlant(robot)
    assert isinstance(plant, Plant)
    start = robot.ready_state().replace(x=0.3, y=-0.2, phi=2.0)
    plant.reset(start)
    assert plant.wheel_angles == (0.0, 0.0)
    assert math.hypot(plant.state.x - 0.3, plant.state.y + 0.2) < 1e-5  # settled in place
    assert abs(plant.state.phi - 2.0) < 1e-4
    np.testing.assert_allclose(plant.state.q, start.q, atol=1e-3)
    assert plant.describe()["plant"] == "mujoco"


@pytest.mark.parametrize(
    "name", ["paper", "mobile", "create3", "stretch", "husky", "husky mirrored"]
)
def test_equal_wheel_speeds_drive_at_r_w(robots, name):
    robot = robots[name]
    r = robot.base.wheel_radius
    wheel = 0.4 / r  # 0.4 m/s
    plant = MujocoPlant(robot)
    plant.reset(robot.ready_state())
    command = Command(r * wheel, 0.0, np.zeros(robot.n_arm))
    hold(plant, command, 1.0)
    before, angles = plant.state, plant.wheel_angles
    hold(plant, command, 0.5)
    after = plant.state
    speed = math.hypot(after.x - before.x, after.y - before.y) / 0.5
    turned = np.subtract(plant.wheel_angles, angles) / 0.5
    assert speed == pytest.approx(r * wheel, rel=0.01)  # the 1 %
    assert speed == pytest.approx(r * turned.mean(), rel=0.01)  # and from the wheels' own turn
    assert abs(after.phi - before.phi) < 1e-3


@pytest.mark.parametrize("name", ["paper", "mobile", "shifted"])
def test_opposite_wheel_speeds_turn_at_r_w_over_b(robots, name):
    robot = robots[name]
    r, b = robot.base.wheel_radius, robot.base.half_track
    wheel = 1.0 * b / r  # yaw 1 rad/s
    plant = MujocoPlant(robot)
    plant.reset(robot.ready_state())
    command = Command(0.0, r * wheel / b, np.zeros(robot.n_arm))
    hold(plant, command, 1.0)
    before = plant.state
    hold(plant, command, 0.5)
    rate = (plant.state.phi - before.phi) / 0.5
    assert rate == pytest.approx(r * wheel / b, rel=0.02)  # the 2 %
    # the base frame, under the axle centre, turns on the spot (the shifted robot's root link
    # swings on a 0.1 m circle round it)
    assert math.hypot(plant.state.x - before.x, plant.state.y - before.y) < 0.01


def wheel_loads(plant) -> list[float]:
    """The floor's normal force on each drive wheel now [N] (MuJoCo's contact forces)."""
    import mujoco

    model, data = plant.world.model, plant.world.data
    wheels = {f"r0/{plant.robot.info.joints[w.joint].child}" for w in plant.robot.wheels}
    loads = dict.fromkeys(sorted(wheels), 0.0)
    force = np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        for geom in (contact.geom1, contact.geom2):
            body = model.body(model.geom_bodyid[geom]).name
            if body in loads:
                mujoco.mj_contactForce(model, data, i, force)
                loads[body] += force[0]
    return list(loads.values())


@pytest.mark.parametrize("name", ["create3", "stretch"])
def test_real_robots_stand_on_their_drive_wheels(robots, name):
    """As published, a Create 3's front caster reaches 2.2 mm below the wheels and lifts them;
    Stretch carries a 100 kg ground plate fixed beside its base, which tips it onto one wheel.
    The physics model shrinks the caster to the floor and leaves the plate's mass out."""
    robot = robots[name]
    plant = MujocoPlant(robot)
    plant.reset(robot.ready_state())
    weight = float(plant.world.model.body_mass.sum()) * GRAVITY
    assert plant.tilt() < 0.01
    assert min(wheel_loads(plant)) > 0.1 * weight  # each wheel carries a share of the weight
    if name == "stretch":  # the published masses less the plate's (and MuJoCo's lower bounds)
        published = sum(float(m) for m in re.findall(r'<mass value="([^"]+)"', robot.info.xml))
        assert weight / GRAVITY == pytest.approx(published - 100.0, abs=0.05)


def test_a_skid_steer_base_stands_on_all_four_wheels_and_turns_by_scrubbing(robots):
    """The Husky: its rear wheels are tied to the front ones (a side's wheels are driven alike);
    turning on the spot makes every wheel slide sideways, so it turns slower than the
    differential drive's r (w_R - w_L) / (2 b), as a skid-steer base does."""
    import mujoco

    robot = robots["husky"]
    plant = MujocoPlant(robot)
    plant.reset(robot.ready_state())
    weight = float(plant.world.model.body_mass.sum()) * GRAVITY
    loads = wheel_loads(plant)
    # four contacts share the weight unevenly (statically indeterminate, the arm off-centre),
    # each a part of it, and nothing else touches the floor (no caster, no chassis)
    assert len(loads) == 4 and min(loads) > 0.02 * weight
    assert sum(loads) == pytest.approx(weight, rel=0.02)
    yaw = 0.5  # rad/s commanded
    hold(plant, Command(0.0, yaw, np.zeros(robot.n_arm)), 1.0)
    before = plant.state
    hold(plant, Command(0.0, yaw, np.zeros(robot.n_arm)), 1.0)
    rate = plant.state.phi - before.phi
    assert 0.1 * yaw < rate < 0.95 * yaw  # it turns, slower than a differential drive
    model, data = plant.world.model, plant.world.data
    angle = {w.joint: float(data.qpos[model.jnt_qposadr[model.joint(f"r0/{w.joint}").id]])
             for w in robot.wheels}  # fmt: skip
    front, rear = angle["front_left_wheel_joint"], angle["rear_left_wheel_joint"]
    assert rear == pytest.approx(front, abs=0.01) and front < -0.5  # the left side backwards
    right = angle["front_right_wheel_joint"]
    assert angle["rear_right_wheel_joint"] == pytest.approx(right, abs=0.01) and right > 0.5
    assert mujoco.mjtEq.mjEQ_JOINT in set(plant.world.model.eq_type.tolist())


@pytest.mark.parametrize("name", ["paper", "mobile"])
def test_at_rest_the_robot_drifts_under_a_millimetre_in_10_s(robots, name):
    robot = robots[name]
    plant = MujocoPlant(robot)
    plant.reset(robot.ready_state())
    start = plant.state
    hold(plant, Command(0.0, 0.0, np.zeros(robot.n_arm)), 10.0, dt=0.01)
    end = plant.state
    assert math.hypot(end.x - start.x, end.y - start.y) < 1e-3
    assert abs(end.phi - start.phi) < 1e-3
    assert plant.wheel_angles == pytest.approx((0.0, 0.0), abs=1e-3)


def test_a_held_object_weighs_on_its_grasps_as_m_g():
    robots = [WMM.mount(urdf_path("compact_arm")) for _ in range(2)]
    payload = Payload.bar(1.2, mass=2.0)
    height = float(ee_position(robots[0], robots[0].ready_state())[2])
    team = Team(robots, payload, ObjectTrajectory(LinePath2(1.0), height))
    plant = MujocoTeamPlant(team)
    plant.reset(team.start)
    zero = [Command(0.0, 0.0, np.zeros(r.n_arm)) for r in robots]
    for _ in range(100):
        plant.step(zero, 0.01)
    state = plant.object_state()
    whole = np.array(state.grasp_forces)
    assert whole[:, 2].sum() == pytest.approx(2.0 * GRAVITY, rel=0.01)  # the 1 %
    np.testing.assert_allclose(whole[:, :2].sum(axis=0), 0.0, atol=0.02)
    internal = np.array(state.forces)
    np.testing.assert_allclose(internal.sum(axis=0), 0.0, atol=1e-9)  # internal: zero sum
    assert abs(state.pose[2] - height) < 0.05  # held up (open loop: the arms give a little)
    # a grasp let go (its equality off) carries nothing; the other's rows are still its own
    world = plant.world
    world.data.eq_active[world.model.equality("grasp0").id] = 0
    world.forward()
    loose = world.grasp_forces()
    np.testing.assert_array_equal(loose[0], 0.0)
    assert np.linalg.norm(loose[1]) > 0.1 * GRAVITY


def test_on_a_slippery_floor_a_hard_start_parts_odometry_from_truth(robots):
    """Slip is measured: the wheel encoders' odometry runs ahead of the true base."""
    robot = robots["paper"]
    encoder = SimOptions(encoder=WheelEncoder(4096))
    gaps = {}
    for friction, accel in ((1.0, 0.3), (0.05, math.inf)):
        plant = MujocoPlant(robot, PhysicsOptions(friction=friction), encoder)
        plant.reset(robot.ready_state())
        for k in range(1000):  # to 0.3 m/s: a ramp at 0.3 m/s^2, or a step
            speed = min(0.3, accel * (k + 1) * 1e-3)
            plant.step(Command(speed, 0.0, np.zeros(robot.n_arm)), 1e-3)
        truth, odometry = plant.state, plant.measure()
        gaps[friction, accel] = math.hypot(odometry.x - truth.x, odometry.y - truth.y)
    assert gaps[1.0, 0.3] < 2e-3  # a gentle start on a grippy floor: the wheels roll
    assert gaps[0.05, math.inf] > 0.05  # a hard start there: the wheels spin


@pytest.mark.parametrize("name", ["paper", "mobile"])
def test_the_servos_mujoco_runs_get_the_commanded_rates_and_a_state_never_changes(robots, name):
    """The plant writes its setpoints into MuJoCo's ctrl in place; read them back by name."""
    robot = robots[name]
    r, b = robot.base.wheel_radius, robot.base.half_track
    plant = MujocoPlant(robot, options=SimOptions(joint_rate_limit=0.04))
    plant.reset(robot.ready_state())
    model, data = plant.world.model, plant.world.data
    rates = np.linspace(-0.1, 0.1, robot.n_arm)
    first = plant.step(Command(0.2, 0.5, rates), 1e-3)
    kept = first.q.copy()
    for _ in range(20):
        plant.step(Command(0.2, 0.5, rates), 1e-3)
    # eq. 15, each wheel turned by its joint's sign, then the clipped joint rates
    wheels = [(0.2 - b * 0.5) / r, (0.2 + b * 0.5) / r]
    expected = [w.sign * speed for w, speed in zip(robot.wheels, wheels, strict=True)]
    expected += np.clip(rates, -0.04, 0.04).tolist()
    joints = [w.joint for w in robot.wheels] + list(robot.arm_joints)
    for joint, rate in zip(joints, expected, strict=True):
        first_input = model.actuator_ctrladr[model.actuator(f"r0/{joint}_servo").id]
        # a servo's inputs: position, velocity, feed-forward setpoints
        assert data.ctrl[first_input + 1] == pytest.approx(rate, rel=1e-12)
    assert not first.q.flags.writeable
    np.testing.assert_array_equal(first.q, kept)  # later steps leave an earlier state alone
    np.testing.assert_array_equal(
        plant.state.q, data.qpos[[model.joint(f"r0/{n}").qposadr[0] for n in robot.arm_joints]]
    )


def test_a_wall_of_the_scene_stops_the_base_in_mujoco(robots):
    """Obstacles were no bodies of the MuJoCo world: a base driven at a wall went through it,
    only the measured clearance saying so (red team 3). Now the wall stops it where its front
    caster (0.285 m ahead of the axle) meets the face, and MuJoCo's own contact forces show
    the wall pushing back."""
    import mujoco

    from wmm_pin.scene import Obstacle, Scene

    robot = robots["paper"]
    face = 0.9  # the wall's near face [m]; the base starts at x = 0 heading +x
    wall = Scene((Obstacle("box", (0.2, 2.0, 0.5), (face + 0.1, 0.0, 0.25)),))
    command = Command(0.3, 0.0, np.zeros(robot.n_arm))
    free = MujocoPlant(robot)
    free.reset(robot.ready_state())
    hold(free, command, 6.0)
    assert free.state.x > 1.6  # without the wall: 0.3 m/s for 6 s
    plant = MujocoPlant(robot, scene=wall)
    plant.reset(robot.ready_state())
    hold(plant, command, 5.0)
    model, data = plant.world.model, plant.world.data
    base = model.body("r0/base_link").id  # the casters are its spheres
    wall_geom = model.geom("obstacle0").id
    push, pushes = np.zeros(6), []
    for _ in range(1000):  # the last second: the caster held at the face
        plant.step(command, 1e-3)
        force = 0.0
        for i in range(data.ncon):
            contact = data.contact[i]
            if wall_geom in (contact.geom1, contact.geom2):
                other = contact.geom2 if contact.geom1 == wall_geom else contact.geom1
                assert model.geom_bodyid[other] == base
                mujoco.mj_contactForce(model, data, i, push)
                force += push[0]
        pushes.append(force)
        assert plant.state.x < face - 0.28  # the caster's sphere never through the face
    assert max(pushes) > 1.0  # [N]: the wall holds the base against its wheels' push
    assert plant.describe()["model"]["obstacles"] == 1


def test_an_experiments_scene_is_in_its_physics_world(tmp_path):
    from wmm_pin.experiments import experiment_from_dict
    from wmm_pin.experiments.plants import robot_plant
    from wmm_pin.sim_options import SimOptions

    scene = tmp_path / "scene.toml"
    scene.write_text(
        '[[obstacles]]\nshape = "box"\nsize = [0.2, 0.2, 1.0]\nposition = [2.0, 1.0, 0.5]\n'
        '[[obstacles]]\nshape = "cylinder"\nsize = [0.1, 1.0]\nposition = [3.0, 0.0, 0.5]\n'
    )
    exp = experiment_from_dict(
        {"sim": {"plant": "mujoco"}, "collisions": {"scene": str(scene)}}, "track"
    )
    plant = robot_plant(exp, WMM.paper(), SimOptions())
    model = plant.world.model
    np.testing.assert_allclose(model.geom("obstacle0").size, [0.1, 0.1, 0.5])
    np.testing.assert_allclose(model.geom("obstacle1").size[:2], [0.1, 0.5])
    np.testing.assert_allclose(model.geom_pos[model.geom("obstacle1").id], [3.0, 0.0, 0.5])


def test_a_robot_starting_inside_an_obstacle_is_refused_by_name(robots):
    """A box over the robot's start: the base sank 4 cm into the floor and stayed jammed, the
    run reporting a 1.49 m error with exit 0 (found by the review). Now a named error."""
    from wmm_pin.errors import InvalidParameter, PhysicsModelError
    from wmm_pin.scene import Obstacle, Scene

    robot = robots["paper"]
    scene = Scene((Obstacle("box", (0.6, 0.6, 0.5), (0.0, 0.0, 0.25), name="crate"),))
    plant = MujocoPlant(robot, scene=scene)
    with pytest.raises(PhysicsModelError, match=r"^'paper_wmm' starts inside 'crate' \(by \d+ mm"):
        plant.reset(robot.ready_state())
    clear = Scene((Obstacle("box", (0.6, 0.6, 0.5), (2.0, 0.0, 0.25), name="crate"),))
    MujocoPlant(robot, scene=clear).reset(robot.ready_state())  # clear of it: no error
    with pytest.raises(InvalidParameter, match="^scene: expected a Scene, got str"):
        MujocoPlant(robot, scene="examples/pillar.toml")  # type: ignore[arg-type]


def test_a_team_robot_pushed_over_by_an_obstacle_is_named_with_the_cause(tmp_path):
    """Three Pandas past the wall of examples/team_obstacles.toml without avoidance: one base
    runs into it and tips over; the message blamed the casters and the load, and named none
    of the three identically named robots (found by the review)."""
    from wmm_pin.cli import main

    args = ["team", "--robots", "3", "--payload", "plate", "--path", "s-curve", "--scene",
            "examples/team_obstacles.toml", "--plant", "mujoco", "--no-avoidance"]  # fmt: skip
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(args)
    assert code == 2
    assert re.search(r"robot \d \('mobile_base_panda'\) tipped over: .* it touches 'pillar'",
                     err.getvalue())  # fmt: skip
