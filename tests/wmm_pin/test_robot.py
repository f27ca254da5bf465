"""Loading robots from URDF, and the errors bad descriptions raise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.conftest import PAPER_B, PAPER_R
from wmm_pin import (
    WMM,
    FrameNotFound,
    InvalidParameter,
    InvalidURDF,
    NoWheelsFound,
    State,
    URDFNotFound,
    WmmError,
    urdf_path,
)
from wmm_pin.kinematics import ee_position


def paper_xml() -> str:
    return urdf_path("paper_wmm").read_text()


def test_paper_robot_reads_its_parameters_from_the_urdf(paper_robot):
    assert paper_robot.arm_joints == ("joint1", "joint2")
    assert paper_robot.ee_frame == "ee_link"
    assert paper_robot.base.wheel_radius == pytest.approx(PAPER_R)
    assert paper_robot.base.half_track == pytest.approx(PAPER_B)
    assert paper_robot.model.nq == 4 + 2 and paper_robot.model.nv == 3 + 2
    assert set(paper_robot.locked) == {"left_wheel_joint", "right_wheel_joint"}
    assert paper_robot.wheels[0].joint == "left_wheel_joint"


def test_overrides_replace_what_the_urdf_says():
    robot = WMM.paper(half_track=0.165, wheel_radius=0.0975, max_wheel_speed=12.0)
    assert (robot.base.half_track, robot.base.wheel_radius, robot.base.max_wheel_speed) == (
        0.165,
        0.0975,
        12.0,
    )


def test_end_effector_frame_is_detected(spatial_robot):
    robot = WMM.from_urdf(urdf_path("spatial_wmm"))
    assert robot.ee_frame == "tool"
    assert robot.arm_joints == spatial_robot.arm_joints


def test_choosing_an_intermediate_frame_shortens_the_arm():
    robot = WMM.from_urdf(urdf_path("paper_wmm"), "link2")
    assert robot.arm_joints == ("joint1", "joint2")
    robot = WMM.from_urdf(urdf_path("paper_wmm"), "link1")
    assert robot.arm_joints == ("joint1",)
    assert "joint2" in robot.locked


def test_locked_arm_joint_is_held_at_its_value(paper_robot):
    robot = WMM.from_urdf(urdf_path("paper_wmm"), "ee_link", locked={"joint2": 0.5})
    assert robot.arm_joints == ("joint1",)
    s = State(0.2, 0.3, 0.4, [0.6])
    full = State(0.2, 0.3, 0.4, [0.6, 0.5])
    np.testing.assert_allclose(ee_position(robot, s), ee_position(paper_robot, full), atol=1e-14)


def test_state_configuration_round_trip(any_robot, rng):
    from tests.conftest import random_state

    s = random_state(any_robot, rng)
    config = any_robot.configuration(s)
    assert config.shape == (any_robot.model.nq,)
    assert config[2:4] == pytest.approx([math.cos(s.phi), math.sin(s.phi)])
    back = any_robot.state(config)
    assert back.pose == pytest.approx(s.pose)
    np.testing.assert_allclose(back.q, s.q)


def test_continuous_arm_joints_round_trip():
    xml = paper_xml().replace(
        '<joint name="joint2" type="revolute">', '<joint name="joint2" type="continuous">'
    )
    robot = WMM.from_urdf_string(xml, "ee_link")
    assert robot.model.nq == 4 + 1 + 2
    s = State(0.0, 0.0, 0.0, [0.3, 2.5])
    assert robot.state(robot.configuration(s)).q == pytest.approx([0.3, 2.5])
    assert ee_position(robot, s) == pytest.approx(ee_position(WMM.paper(), s))


def test_full_configuration_turns_the_wheels(paper_robot):
    s = State(0.0, 0.0, 0.0, [0.1, 0.2])
    config = paper_robot.full_configuration(s, wheel_angles=(0.3, -0.4))
    model = paper_robot.full_model
    left = model.idx_qs[model.getJointId("left_wheel_joint")]
    assert math.atan2(config[left + 1], config[left]) == pytest.approx(0.3)


# ---------------------------------------------------------------- errors


def test_missing_file(tmp_path):
    with pytest.raises(URDFNotFound, match="not found"):
        WMM.from_urdf(tmp_path / "nope.urdf")


def test_malformed_xml(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text(paper_xml()[:2000])
    with pytest.raises(InvalidURDF, match="malformed XML"):
        WMM.from_urdf(path)


def test_unknown_end_effector_frame_lists_the_valid_ones():
    with pytest.raises(FrameNotFound) as info:
        WMM.from_urdf(urdf_path("paper_wmm"), "gripper")
    message = str(info.value)
    assert "'gripper'" in message and "ee_link" in message and "link2" in message
    assert "ee_link" in info.value.valid


def test_base_without_wheels():
    xml = (
        paper_xml()
        .replace("left_wheel_joint", "left_axle")
        .replace("right_wheel_joint", "right_axle")
    )
    with pytest.raises(NoWheelsFound, match="wheel_joints"):
        WMM.from_urdf_string(xml, "ee_link")
    robot = WMM.from_urdf_string(xml, "ee_link", wheel_joints=("right_axle", "left_axle"))
    assert robot.wheels[0].joint == "left_axle"


@pytest.mark.parametrize("radius", ["0", "-0.04"])
def test_zero_or_negative_wheel_radius_in_the_urdf(radius):
    xml = paper_xml().replace('<cylinder radius="0.04"', f'<cylinder radius="{radius}"')
    with pytest.raises(InvalidParameter, match="wheel_radius") as info:
        WMM.from_urdf_string(xml, "ee_link")
    assert info.value.field == "wheel_radius"


@pytest.mark.parametrize(
    ("field", "value"),
    [("wheel_radius", 0.0), ("wheel_radius", -1.0), ("half_track", 0.0), ("max_wheel_speed", -2.0)],
)
def test_bad_base_overrides(field, value):
    with pytest.raises(InvalidParameter) as info:
        WMM.paper(**{field: value})
    assert info.value.field == field


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda s: s.replace('<robot name="paper_wmm">', "<robt>").replace(
                "</robot>", "</robt>"
            ),
            "expected <robot>",
        ),
        (lambda s: s.replace('<parent link="link1"/>', '<parent link="link9"/>'), "link9"),
        (
            lambda s: s.replace('xyz="0.20 0 0"/>\n    <axis', 'xyz="0.20 nan 0"/>\n    <axis'),
            "non-finite",
        ),
        (lambda s: s.replace('lower="-2.9" upper="2.9"', 'lower="2.9" upper="-2.9"', 1), "lower"),
        (lambda s: s.replace('<link name="ee_link">', '<link name="link1">'), "defined twice"),
        (
            lambda s: s.replace('<child link="ee_link"/>', '<child link="link1"/>'),
            "child of two joints",
        ),
        (lambda s: s.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', 1), "axis"),
        (
            lambda s: s.replace(
                '<joint name="ee_joint" type="fixed">', '<joint name="ee_joint" type="hinge">'
            ),
            "type",
        ),
        (
            lambda s: s.replace(
                '<joint name="arm_mount" type="fixed">', '<joint name="arm_mount" type="floating">'
            ),
            "floating",
        ),
    ],
)
def test_invalid_descriptions_name_what_is_wrong(edit, match):
    with pytest.raises(InvalidURDF, match=match):
        WMM.from_urdf_string(edit(paper_xml()), "ee_link")


def test_two_roots():
    xml = paper_xml().replace("</robot>", '<link name="stray"/></robot>')
    with pytest.raises(InvalidURDF, match="2 root links"):
        WMM.from_urdf_string(xml, "ee_link")


def test_unknown_locked_joint():
    with pytest.raises(FrameNotFound, match="joint to lock"):
        WMM.paper(locked={"elbow": 0.0})


def test_locked_value_outside_limits():
    with pytest.raises(InvalidParameter, match="outside the joint's limits"):
        WMM.paper(locked={"joint2": 4.0})


def test_every_error_is_a_wmm_error():
    for cls in (URDFNotFound, InvalidURDF, NoWheelsFound, FrameNotFound, InvalidParameter):
        assert issubclass(cls, WmmError)
