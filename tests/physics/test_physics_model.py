"""The physics model built from a URDF: kinematics against Pinocchio, casters, inertias, meshes."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from _robots import shifted_paper_robot

from wmm_pin import WMM, Command, State, urdf_path
from wmm_pin.errors import InvalidParameter, PhysicsModelError
from wmm_pin.kinematics import ee_position
from wmm_pin.physics import MujocoPlant, PhysicsOptions, support
from wmm_pin.physics.member import TIPPED_DEG
from wmm_pin.physics.model import MIN_INERTIA, MIN_MASS, robot_spec
from wmm_pin.physics.world import World


def world_of(robot, physics=None):
    physics = physics or PhysicsOptions()
    return World([robot_spec(robot, physics)], physics)


@pytest.mark.parametrize("name", ["paper", "panda", "shifted"])
def test_the_end_effector_is_where_pinocchio_puts_it(name):
    """Same URDF, two engines: MuJoCo's end-effector site against Pinocchio's frame.

    The shifted robot's root link is 0.1 m behind its base frame: the world places the root body
    so that the base frame is at the state's pose.
    """
    if name == "panda":
        robot = WMM.mount("panda", locked={"panda_finger_joint1": 0.03})
    else:
        robot = WMM.paper() if name == "paper" else shifted_paper_robot()
    world = world_of(robot)
    rng = np.random.default_rng(3)
    lower = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    upper = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    for _ in range(5):
        state = State(
            rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3), rng.uniform(lower, upper)
        )
        world.place_robot(0, state.pose, np.array(state.q))
        world.forward()
        np.testing.assert_allclose(world.ee_position(0), ee_position(robot, state), atol=1e-9)
    if name == "panda":  # locked joints are welded where the robot holds them
        model, data = world.model, world.data
        full, full_data = robot.full_model, robot.full_model.createData()
        import pinocchio as pin

        pin.framesForwardKinematics(full, full_data, robot.full_configuration(state))
        for link in ("panda_leftfinger", "panda_rightfinger"):
            expected = full_data.oMf[full.getFrameId(link)].translation
            np.testing.assert_allclose(data.xpos[model.body(f"r0/{link}").id], expected, atol=1e-9)
        assert model.njnt == 1 + 2 + 7  # free base, wheels, arm: the fingers' joints are gone


def test_the_mass_is_the_urdf_s():
    for robot in (WMM.paper(), WMM.mount("panda")):
        model = world_of(robot).model
        urdf_mass = sum(inertia.mass for inertia in robot.full_model.inertias)
        bounded = int(np.sum(model.body_mass[1:] == MIN_MASS))  # links without a mass
        assert model.body_mass.sum() == pytest.approx(urdf_mass + bounded * MIN_MASS, abs=1e-9)


def test_casters_come_from_the_urdf_or_the_paper_robot_s_support():
    mobile = robot_spec(WMM.mount("compact_arm"), PhysicsOptions())[1]
    assert mobile.casters.startswith("4 caster links")
    paper = robot_spec(WMM.paper(), PhysicsOptions())[1]
    assert paper.casters.startswith("2 frictionless")
    small_base = WMM.mount("compact_arm", base=urdf_path("diff_drive_base"))
    assert [c.x for c in support.added_casters(small_base)] == [0.27]  # its one drawn caster


def test_the_paper_robot_tips_on_its_one_caster_and_stands_on_two(monkeypatch):
    """Arm out to the side: on one caster (the drawn one) the 8 cm track tips over while it
    settles, which is refused (MuJoCo's own orientation of the base says how far it leans)."""
    robot = WMM.paper()
    sideways = State(0.0, 0.0, 0.0, [math.pi / 2, 0.0])
    plant = MujocoPlant(robot, PhysicsOptions(settle=1.0))
    plant.reset(sideways)
    assert plant.tilt() < 0.01
    monkeypatch.setattr(support, "SUPPORT", {})
    plant = MujocoPlant(robot, PhysicsOptions(settle=1.0))
    with pytest.raises(PhysicsModelError, match=r"'paper_wmm' tipped over: its base leans \d+ deg"):
        plant.reset(sideways)
    assert plant.tilt() > math.radians(TIPPED_DEG)  # as MuJoCo left it: on its side


INERTIAL = (
    '<inertial><mass value="{m}"/>'
    '<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
)
WHEEL = """
  <link name="{side}_wheel">
    <collision><origin rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
    {inertial}
  </link>
  <joint name="{side}_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="{side}_wheel"/>
    <origin xyz="0 {y} 0.05"/><axis xyz="0 1 0"/><limit effort="2" velocity="10"/>
  </joint>"""
#: A small robot whose base draws a mesh and a texture outside its folder, and whose caster and
#: arm link collide as missing mesh files; the arm link has no ``<inertial>``.
ROBOT_WITH_FILES = (
    """<robot name="hostile">
  <link name="base_link">
    <visual><geometry><mesh filename="{outside}"/></geometry>
      <material name="m"><texture filename="{outside_png}"/></material></visual>
    <collision><geometry><mesh filename="{missing}"/></geometry></collision>
    <inertial><origin xyz="0.1 0 0.05"/><mass value="5"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>"""
    + WHEEL.format(side="left", y=0.1, inertial=INERTIAL.format(m=0.5, i=0.001))
    + WHEEL.format(side="right", y=-0.1, inertial=INERTIAL.format(m=0.5, i=0.001))
    + """
  <link name="caster"><collision><geometry><mesh filename="{missing}"/></geometry></collision>
  </link>
  <joint name="caster_joint" type="fixed"><parent link="base_link"/><child link="caster"/>
    <origin xyz="0.2 0 0.02"/></joint>
  <link name="link1"><collision><geometry><mesh filename="{missing}"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0.1 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed"><parent link="link1"/><child link="tool"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
"""
)


def test_no_file_a_robot_names_is_opened_and_a_link_without_inertial_gets_the_bounds(tmp_path):
    outside = tmp_path.parent / "outside.stl"  # exists, outside the robot's folder
    outside.write_bytes(b"\0" * 84)
    xml = ROBOT_WITH_FILES.format(
        outside=outside, outside_png=tmp_path.parent / "outside.png",
        missing=tmp_path / "no_such_mesh.stl",
    )  # fmt: skip
    robot = WMM.from_urdf_string(xml, "tool")
    plant = MujocoPlant(robot)  # compiles: every mesh and texture was deleted, none was read
    model = plant.world.model
    assert model.nmesh == 0 and model.ntex == 0
    link1 = model.body("r0/link1").id  # no <inertial>: MuJoCo's lower bounds
    assert model.body_mass[link1] == pytest.approx(MIN_MASS)
    assert model.body_inertia[link1] == pytest.approx([MIN_INERTIA] * 3)
    caster = [g for g in range(model.ngeom) if model.geom_bodyid[g] == model.body("r0/caster").id]
    assert len(caster) == 1 and model.geom_type[caster[0]] == mujoco.mjtGeom.mjGEOM_SPHERE
    assert model.geom_size[caster[0]][0] == pytest.approx(0.02)  # touching the ground
    plant.reset(robot.neutral_state())
    assert plant.tilt() < 0.01


def test_a_robot_with_nothing_but_wheels_is_a_named_error():
    xml = ROBOT_WITH_FILES.format(outside="a.stl", outside_png="a.png", missing="b.stl")
    xml = xml.replace('<link name="caster">', '<link name="lamp">').replace(
        '"caster"/>', '"lamp"/>'
    )
    with pytest.raises(PhysicsModelError, match="no caster to stand on"):
        MujocoPlant(WMM.from_urdf_string(xml, "tool"))


#: Four casters for Fetch, whose published file has none (its base is one mesh): 0.2 m ahead
#: of and behind the axle, 0.12 m to each side, 0.03 m in radius (a choice for the test).
FETCH_CASTERS = ((0.2, 0.12, 0.03), (0.2, -0.12, 0.03), (-0.2, 0.12, 0.03), (-0.2, -0.12, 0.03))


def test_casters_given_replace_the_file_s_and_stand_fetch_on_its_wheels():
    from real_robots import FIXTURES

    fetch = WMM.from_urdf(FIXTURES / "fetch" / "fetch.urdf")
    with pytest.raises(PhysicsModelError, match="give physics.casters"):
        MujocoPlant(fetch)
    plant = MujocoPlant(fetch, PhysicsOptions(casters=FETCH_CASTERS))
    assert plant.describe()["casters"] == "4 frictionless caster spheres added (given)"
    plant.reset(fetch.ready_state().replace(x=0.5, y=-0.3, phi=0.7))
    assert plant.tilt() < 0.01
    # MuJoCo's own world positions of the frictionless spheres, in the base frame: the casters
    # given, resting on the floor (their centres a radius up)
    model, data, state = plant.world.model, plant.world.data, plant.state
    c, s = math.cos(state.phi), math.sin(state.phi)
    found = []
    for g in range(model.ngeom):
        if model.geom_friction[g][0] == 0.0 and model.geom_bodyid[g] != 0:
            dx, dy, z = (data.geom_xpos[g] - [state.x, state.y, 0.0]).tolist()
            found.append((c * dx + s * dy, -s * dx + c * dy, float(model.geom_size[g][0]), z))
    assert len(found) == len(FETCH_CASTERS)
    for x, y, r in FETCH_CASTERS:
        fx, fy, fr, fz = min(found, key=lambda f: math.hypot(f[0] - x, f[1] - y))
        assert (fx, fy, fr) == pytest.approx((x, y, r), abs=1e-3)
        assert fz == pytest.approx(r, abs=1e-3)
    # the given casters replace the mobile base's four caster links (their shapes left out)
    mobile = MujocoPlant(WMM.mount("compact_arm"), PhysicsOptions(casters=FETCH_CASTERS[:2]))
    assert mobile.describe()["casters"].startswith("2 frictionless caster spheres added")


def test_inspect_says_what_the_physics_model_stands_on():
    from real_robots import FIXTURES

    from wmm_pin.inspection import describe

    def line(robot):
        return next(x for x in describe(robot).splitlines() if x.startswith("physics"))

    mobile = WMM.mount("compact_arm")
    links = mobile.info.xml.count('<link name="caster')
    assert line(mobile).startswith(f"physics     stands on its {links} caster links")
    husky = WMM.from_urdf(FIXTURES / "husky_ur5" / "husky_ur5.urdf")
    assert "stands on its 4 wheels (skid steer" in line(husky)
    fetch = WMM.from_urdf(FIXTURES / "fetch" / "fetch.urdf")
    assert "give physics.casters" in line(fetch)


@pytest.mark.parametrize(
    ("casters", "field"),
    [
        ((), "casters"),
        ("0.2 0.1 0.03", "casters"),
        (((0.2, 0.1),), "casters[0]"),
        (((0.2, 0.1, 0.03), (0.2, math.nan, 0.03)), "casters[1]"),
        (((0.2, 0.1, 0.0),), "casters[0]"),
        (((0.2, 0.1, -0.03),), "casters[0]"),
        ((("a", 0.1, 0.03),), "casters[0]"),
    ],
)
def test_bad_casters_are_named(casters, field):
    with pytest.raises(InvalidParameter) as error:
        PhysicsOptions(casters=casters)
    assert error.value.field == field


def test_an_absurd_caster_is_a_named_error_and_prints_nothing(capfd, tmp_path, monkeypatch):
    """A caster 1e308 m ahead: the base tips over before MuJoCo's accelerations blow up (the
    red team's ``--wheel-radius 1e9`` is the case of MuJoCo's own reset and warning)."""
    from real_robots import FIXTURES

    monkeypatch.chdir(tmp_path)
    fetch = WMM.from_urdf(FIXTURES / "fetch" / "fetch.urdf")
    plant = MujocoPlant(fetch, PhysicsOptions(casters=((1e308, 0.0, 0.03),)))
    with pytest.raises(PhysicsModelError, match="'fetch' tipped over"):
        plant.reset(fetch.ready_state())
        for _ in range(300):
            plant.step(Command(0.1, 0.0, np.zeros(fetch.n_arm)), 0.01)
    out, err = capfd.readouterr()
    assert "WARNING" not in out + err and not list(tmp_path.iterdir())  # no MUJOCO_LOG.TXT


def test_mujoco_s_warnings_go_to_the_log_not_to_a_file(tmp_path, monkeypatch, caplog):
    """Published, Stretch's gripper joints have equal limits: MuJoCo warns while compiling."""
    from real_robots import FIXTURES

    monkeypatch.chdir(tmp_path)
    robot = WMM.from_urdf(
        FIXTURES / "stretch3" / "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf"
    )
    previous = mujoco.get_mju_user_warning()
    with caplog.at_level("DEBUG", logger="wmm_pin.physics"):
        MujocoPlant(robot)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert any("equal lower and upper limits" in r.getMessage() for r in caplog.records)
    assert mujoco.get_mju_user_warning() is previous


def test_a_link_that_shares_its_name_with_a_joint_is_placed_as_the_link():
    """URDF names joints and links apart: the Husky + UR5 file has a fixed joint and a link both
    named ``ur5_arm_base``, and Pinocchio refuses the bare name (a ValueError the command line
    printed as a traceback). The link is UR's ``base``, ``ur5_arm_base_link`` turned by pi about
    z (the file's fixed joint); the Husky's physics model is then built (on its four wheels)."""
    from real_robots import FIXTURES

    husky = WMM.from_urdf(FIXTURES / "husky_ur5" / "husky_ur5.urdf", track_multiplier=1.875)
    assert husky.full_model.existFrame("ur5_arm_base", pin.FrameType.FIXED_JOINT)
    placements = support.neutral_placements(husky)
    turned = pin.SE3(pin.utils.rotate("z", math.pi), np.zeros(3))
    expected = placements["ur5_arm_base_link"] * turned
    np.testing.assert_allclose(
        placements["ur5_arm_base"].homogeneous, expected.homogeneous, atol=1e-12
    )
    assert MujocoPlant(husky).describe()["casters"] == "none: 4 wheels, skid steer"


def test_a_base_pushed_over_mid_run_is_refused_when_it_leans_past_the_limit():
    """A roll torque on the standing base (MuJoCo's applied force, held): the step at which
    MuJoCo's base leans past the limit raises, the steps before do not."""
    robot = WMM.paper()
    plant = MujocoPlant(robot, PhysicsOptions(settle=0.2))
    plant.reset(robot.neutral_state())
    world = plant.world
    world.data.xfrc_applied[world.robots[0].body, 3] = 20.0  # [N m] about x (5 holds)
    tilts = []
    with pytest.raises(PhysicsModelError, match="'paper_wmm' tipped over"):
        for _ in range(500):
            plant.step(Command(0.0, 0.0, np.zeros(robot.n_arm)), 0.01)
            tilts.append(plant.tilt())
    assert tilts and max(tilts) <= math.radians(TIPPED_DEG) < plant.tilt()
