"""Mounting arms on the base: kinematics against finite differences and yourdfpy, names, errors."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from tests.conftest import ARM_ROBOTS, random_state, start_state
from wmm_pin import WMM, FrameNotFound, InvalidParameter, InvalidURDF, State, urdf_path
from wmm_pin.arms import detect_ee_frame, resolve_arm
from wmm_pin.kinematics import ee_frame_state, ee_jacobian, ee_pose, ee_position, mount_position
from wmm_pin.urdf_io import parse_urdf_string


@pytest.fixture(params=ARM_ROBOTS)
def arm_robot(request, mounted_robots) -> WMM:
    return mounted_robots[request.param]


def test_jacobian_matches_finite_differences_on_the_manifold(arm_robot, rng):
    """Columns (v, w, qdot): the pose change along the body velocity (v, 0, w, qdot)."""
    robot = arm_robot
    model = robot.model
    eps = 1e-6
    worst = 0.0
    for _ in range(5):
        state = random_state(robot, rng)
        config = robot.configuration(state)
        jac = ee_jacobian(robot, state)
        pose = pin.SE3(ee_pose(robot, state))
        for col in range(robot.n_inputs):
            velocity = np.zeros(model.nv)
            velocity[0 if col == 0 else col + 1] = 1.0
            moved = robot.state(pin.integrate(model, config, velocity * eps))
            moved_pose = pin.SE3(ee_pose(robot, moved))
            linear = (moved_pose.translation - pose.translation) / eps
            angular = pin.log3(moved_pose.rotation @ pose.rotation.T) / eps
            numeric = np.concatenate([linear, angular])
            worst = max(worst, float(np.abs(numeric - jac[:, col]).max()))
    assert worst < 1e-5  # first-order differences: error ~ eps * curvature
    # central differences, linear and angular rows, reach the 1e-6
    worst_central = 0.0
    for _ in range(3):
        state = random_state(robot, rng)
        config = robot.configuration(state)
        jac = ee_jacobian(robot, state)
        for col in range(robot.n_inputs):
            velocity = np.zeros(model.nv)
            velocity[0 if col == 0 else col + 1] = 1.0
            plus = pin.SE3(
                ee_pose(robot, robot.state(pin.integrate(model, config, velocity * eps)))
            )
            minus = pin.SE3(
                ee_pose(robot, robot.state(pin.integrate(model, config, -velocity * eps)))
            )
            linear = (plus.translation - minus.translation) / (2 * eps)
            angular = pin.log3(plus.rotation @ minus.rotation.T) / (2 * eps)
            numeric = np.concatenate([linear, angular])
            worst_central = max(worst_central, float(np.abs(numeric - jac[:, col]).max()))
    assert worst_central < 1e-6


def test_ee_frame_state_is_pose_and_jacobian_in_one_call(arm_robot, rng):
    state = random_state(arm_robot, rng)
    position, rotation, jac = ee_frame_state(arm_robot, state)
    # the mount point from the base pose against Pinocchio's placement of the first arm joint
    pin.forwardKinematics(arm_robot.model, arm_robot.data, arm_robot.configuration(state))
    joint = arm_robot.data.oMi[arm_robot.mount_joint_id].translation
    np.testing.assert_allclose(mount_position(arm_robot, state), joint, atol=1e-12)
    # kept for the same state object (a coordinator and its trackers share one pass), read-only
    assert ee_frame_state(arm_robot, state).jacobian is jac and not jac.flags.writeable
    other = state.replace(x=state.x + 1.0)
    assert ee_frame_state(arm_robot, other).position[0] == pytest.approx(position[0] + 1.0)
    np.testing.assert_allclose(position, ee_position(arm_robot, state), atol=1e-12)
    np.testing.assert_allclose(rotation, ee_pose(arm_robot, state)[:3, :3], atol=1e-12)
    np.testing.assert_allclose(jac, ee_jacobian(arm_robot, state), atol=1e-12)


def _yourdfpy_ee(urdf_file: Path, robot: WMM, state: State) -> np.ndarray:
    """World end-effector position by yourdfpy: base pose times its root-to-ee transform."""
    model = yourdfpy.URDF.load(str(urdf_file), load_meshes=False, build_collision_scene_graph=False)
    config = {name: float(value) for name, value in zip(robot.arm_joints, state.q, strict=True)}
    config.update(robot.locked)
    model.update_cfg(config)
    root_to_ee = model.get_transform(robot.ee_frame, model.base_link)
    c, s = math.cos(state.phi), math.sin(state.phi)
    base = np.array([[c, -s, 0, state.x], [s, c, 0, state.y], [0, 0, 1, 0], [0, 0, 0, 1]])
    return (base @ root_to_ee)[:3, 3]


@pytest.mark.parametrize("name", ["panda", "ur5", "kinova", "compact"])
def test_written_urdf_loads_back_to_the_same_kinematics(name, mounted_robots, tmp_path, rng):
    robot = mounted_robots[name]
    out = robot.write_urdf(tmp_path / f"{name}.urdf")
    again = WMM.from_urdf(out, robot.ee_frame, locked=robot.locked)
    assert again.arm_joints == robot.arm_joints
    for _ in range(5):
        state = random_state(robot, rng)
        np.testing.assert_allclose(ee_pose(again, state), ee_pose(robot, state), atol=1e-12)
        np.testing.assert_allclose(ee_jacobian(again, state), ee_jacobian(robot, state), atol=1e-12)
        # an independent forward kinematics of the written file
        np.testing.assert_allclose(
            _yourdfpy_ee(out, robot, state), ee_position(robot, state), atol=1e-9
        )


def test_written_urdf_has_absolute_existing_meshes(mounted_robots, tmp_path):
    out = mounted_robots["panda"].write_urdf(tmp_path / "panda.urdf")
    meshes = [m.get("filename") for m in ET.parse(out).getroot().iter("mesh")]
    assert meshes
    for filename in meshes:
        assert Path(filename).is_absolute() and Path(filename).is_file(), filename
    parse_urdf_string(out.read_text())


def test_mount_placement_puts_the_arm_root_where_asked():
    """arm_mount (urdf/mobile_base.urdf) is 0.18 m ahead of the axle, 0.26 m up; the mount adds
    (x, y, z, r, p, y)."""
    yaw = math.pi / 2
    robot = WMM.mount(urdf_path("compact_arm"), mount=(0.05, 0.0, 0.02, 0.0, 0.0, yaw))
    state = State(1.0, 2.0, 0.3, robot.ready_state().q)
    # first arm joint: 0.08 m above the pedestal origin, at the mount point
    expected_xy = np.array([1.0, 2.0]) + 0.23 * np.array([math.cos(0.3), math.sin(0.3)])
    first = mount_position(robot, state)
    np.testing.assert_allclose(first[:2], expected_xy, atol=1e-12)
    assert first[2] == pytest.approx(0.26 + 0.02 + 0.08, abs=1e-12)
    # turning the mount by yaw turns the arm's zero direction: with turret_yaw = -yaw the arm
    # points where the unturned one points with turret_yaw = 0
    plain = WMM.mount(urdf_path("compact_arm"), mount=(0.05, 0.0, 0.02))
    q = plain.ready_state().q
    q_turned = q.copy()
    q_turned[0] -= yaw
    np.testing.assert_allclose(
        ee_position(robot, State(0, 0, 0, q_turned)),
        ee_position(plain, State(0, 0, 0, q)),
        atol=1e-12,
    )


def test_fingers_are_locked_at_a_configuration_the_user_gives():
    default = WMM.mount("panda")
    assert "panda_finger_joint1" in default.locked
    assert "panda_finger_joint1" not in default.arm_joints
    opened = WMM.mount("panda", locked={"panda_finger_joint1": 0.03})
    assert opened.locked["panda_finger_joint1"] == 0.03
    state = default.ready_state()
    fid = default.model.getFrameId("panda_leftfinger")
    pin.framesForwardKinematics(default.model, default.data, default.configuration(state))
    pin.framesForwardKinematics(opened.model, opened.data, opened.configuration(state))
    shift = opened.data.oMf[fid].translation - default.data.oMf[fid].translation
    assert np.linalg.norm(shift) == pytest.approx(0.03, abs=1e-12)
    np.testing.assert_allclose(ee_position(opened, state), ee_position(default, state))
    with pytest.raises(InvalidParameter, match="panda_finger_joint1"):
        WMM.mount("panda", locked={"panda_finger_joint1": 0.5})


def test_name_clashes_are_prefixed_or_reported():
    ur5 = WMM.mount("ur5")  # the UR5's root is "world" -> "base_link", and the base has one
    assert ur5.renamed == {"base_link": "arm_base_link"}
    names = {f.name for f in ur5.full_model.frames}
    assert {"base_link", "arm_base_link"} <= names
    with pytest.raises(InvalidURDF, match="base_link"):
        WMM.mount("ur5", on_clash="raise")
    prefixed = WMM.mount("ur5", prefix="ur_", ee_frame="tool0")
    assert prefixed.ee_frame == "ur_tool0"
    assert all(j.startswith("ur_") for j in prefixed.arm_joints)
    np.testing.assert_allclose(
        ee_position(prefixed, ur5.ready_state()), ee_position(ur5, ur5.ready_state()), atol=1e-12
    )


def test_mounting_the_same_arm_twice_onto_itself_is_refused(tmp_path):
    """A base that already carries the compact arm: every arm name clashes, none is merged."""
    twice = WMM.mount(urdf_path("compact_arm"))
    base = twice.write_urdf(tmp_path / "base_with_arm.urdf")
    with pytest.raises(InvalidURDF, match="turret_yaw"):
        WMM.mount(urdf_path("compact_arm"), base=base, on_clash="raise")
    again = WMM.mount(urdf_path("compact_arm"), base=base, ee_frame="tool")
    assert again.ee_frame == "arm_tool"


def test_any_base_urdf_with_wheels_and_a_mount_frame():
    """The spatial WMM as the base: its own arm is off the Panda's path, so it is locked."""
    robot = WMM.mount("panda", base=urdf_path("spatial_wmm"), mount_frame="base_link",
                      mount=(-0.1, 0.0, 0.12, 0.0, 0.0, 0.0))  # fmt: skip
    assert robot.arm_joints[0] == "panda_joint1" and robot.n_arm == 7
    spatial = WMM.from_urdf(urdf_path("spatial_wmm"), "tool")
    assert set(spatial.arm_joints) <= set(robot.locked)
    state = State(0.3, -0.2, 0.5, robot.ready_state().q)
    first = mount_position(robot, state)
    np.testing.assert_allclose(
        first[:2], [0.3 - 0.1 * math.cos(0.5), -0.2 - 0.1 * math.sin(0.5)], atol=1e-12
    )
    assert first[2] == pytest.approx(0.12 + 0.333, abs=1e-12)  # panda_joint1 is 0.333 m up
    with pytest.raises(FrameNotFound, match="mount frame"):
        WMM.mount("panda", mount_frame="roof")


def test_unknown_example_robot_data_name_lists_the_valid_ones():
    with pytest.raises(FrameNotFound) as info:
        WMM.mount("pandaa")
    assert "panda" in info.value.valid and "ur5" in info.value.valid
    assert "panda" in str(info.value)


def test_malformed_arm_urdf_is_reported(tmp_path):
    bad = tmp_path / "bad_arm.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(InvalidURDF, match="malformed XML"):
        WMM.mount(bad)
    missing = tmp_path / "none.urdf"
    with pytest.raises(InvalidURDF, match="not found"):
        WMM.mount(missing)


def test_ee_frame_must_be_below_the_mount():
    with pytest.raises(InvalidParameter) as info:
        WMM.mount("panda", ee_frame="left_wheel")
    assert info.value.field == "ee_frame"
    with pytest.raises(FrameNotFound, match="panda_hand_tcp"):
        WMM.mount("panda", ee_frame="no_such_frame")


def test_end_effector_detection_and_known_defaults():
    compact = urdf_path("compact_arm").read_text()
    assert detect_ee_frame(compact) == "tool"
    assert resolve_arm("panda").known.ee_frame == "panda_hand_tcp"
    assert resolve_arm(urdf_path("compact_arm")).known.ee_frame == "tool"
    assert WMM.mount("kinova").n_arm == 6 and WMM.mount("panda").n_arm == 7


@pytest.fixture(scope="module")
def tiago() -> WMM:
    return WMM.from_urdf(resolve_arm("tiago").path, "arm_tool_link")


def test_complete_mobile_manipulator_urdf_loads(tiago):
    """TIAGo: wheels read from its URDF, torso lift is an arm joint, head and hand locked."""
    assert tiago.wheels[0].joint == "wheel_left_joint"
    assert tiago.base.half_track == pytest.approx(0.2022)
    assert tiago.base.wheel_radius == pytest.approx(0.0985)
    assert tiago.arm_joints[0] == "torso_lift_joint"
    assert tiago.info.joints["torso_lift_joint"].type == "prismatic"
    assert {"head_1_joint", "head_2_joint", "hand_thumb_joint"} <= set(tiago.locked)
    state = State(0.5, -0.2, 0.4, tiago.neutral_state().q)
    config = tiago.full_configuration(state, wheel_angles=(0.7, -0.3))
    left = tiago.full_model.getJointId("wheel_left_joint")
    value = config[tiago.full_model.idx_qs[left] : tiago.full_model.idx_qs[left] + 2]
    assert math.atan2(value[1], value[0]) == pytest.approx(tiago.wheels[0].sign * 0.7)


def test_mounted_start_states_are_inside_the_limits(arm_robot):
    state = start_state(arm_robot)
    assert np.all(state.q >= arm_robot.q_lower) and np.all(state.q <= arm_robot.q_upper)


ARM_WITH_SHARED_NAME = """<robot name="shared">
  <link name="root"/>
  <link name="elbow"/>
  <link name="hand"/>
  <link name="finger"/>
  <joint name="shoulder" type="revolute"><parent link="root"/><child link="elbow"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1" effort="1"/>
  </joint>
  <joint name="elbow" type="revolute"><parent link="elbow"/><child link="hand"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1" effort="1"/>
  </joint>
  <joint name="finger" type="prismatic"><parent link="hand"/><child link="finger"/>
    <origin xyz="0.1 0 0"/> <axis xyz="0 1 0"/>
   <limit lower="0" upper="0.02" velocity="1" effort="1"/>
  </joint>
</robot>
"""


def test_arm_joint_named_like_its_own_link_is_renamed(tmp_path):
    arm = tmp_path / "shared.urdf"
    arm.write_text(ARM_WITH_SHARED_NAME)
    robot = WMM.mount(arm, ee_frame="hand", locked={"finger": 0.01})
    assert robot.renamed == {"elbow": "elbow_joint", "finger": "finger_joint"}
    assert robot.arm_joints == ("shoulder", "elbow_joint")
    assert robot.locked["finger_joint"] == 0.01
    # the hand is 0.3 m from the shoulder along the upper arm: straight out at q = 0
    state = State(0.0, 0.0, 0.0, [0.0, 0.0])
    np.testing.assert_allclose(ee_position(robot, state), [0.18 + 0.3, 0.0, 0.26 + 0.1], atol=1e-12)
