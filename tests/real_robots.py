"""The makers' robot descriptions kept as test fixtures (``tests/fixtures/robots/``).

One entry per description, with what the tests compare against and where that comes from.
Repository, path, commit and licence of every file are in the robot's ``PROVENANCE.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "robots"


@dataclass(frozen=True)
class RealRobot:
    """A fixture and what is known about it independently of wmm-pin's detection.

    Attributes:
        key: Test id.
        file: The URDF.
        ee_frame: The end effector the acceptance runs track (the makers' frame).
        left, right: The driven wheel joints of each side.
        radius: Wheel radius [m], from ``radius_source``.
        radius_source: Where ``radius`` comes from.
        flags: Extra ``wmm track`` flags of the acceptance run.
    """

    key: str
    file: Path
    ee_frame: str
    left: tuple[str, ...]
    right: tuple[str, ...]
    radius: float
    radius_source: str
    flags: tuple[str, ...] = field(default_factory=tuple)


REAL_ROBOTS = (
    RealRobot(
        "fetch",
        FIXTURES / "fetch/fetch.urdf",
        "gripper_link",
        ("l_wheel_joint",),
        ("r_wheel_joint",),
        0.055325,
        "wheel joint origin z above base_link, which lies on the floor (fetch.urdf)",
    ),
    RealRobot(
        "stretch3",
        FIXTURES / "stretch3/stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf",
        "link_grasp_center",
        ("joint_left_wheel",),
        ("joint_right_wheel",),
        0.0508,
        "stretch_body's nominal wheel_diameter_m 0.1016",
    ),
    RealRobot(
        "stretch_re1",
        FIXTURES / "stretch_re1/stretch_description_RE1V0_tool_stretch_gripper.fixed.urdf",
        "link_grasp_center",
        ("joint_left_wheel",),
        ("joint_right_wheel",),
        0.0508,
        "stretch_body's nominal wheel_diameter_m 0.1016",
    ),
    RealRobot(
        "turtlebot3_omx",
        FIXTURES / "turtlebot3_omx/turtlebot3_manipulation.urdf",
        "end_effector_link",
        ("wheel_left_joint",),
        ("wheel_right_joint",),
        0.033,
        "the wheel links' collision cylinders (turtlebot3_waffle_pi.urdf.xacro)",
    ),
    RealRobot(
        "locobot_kobuki",
        FIXTURES / "locobot/locobot_wx250s_kobuki.urdf",
        "locobot/ee_gripper_link",
        ("wheel_left_joint",),
        ("wheel_right_joint",),
        0.5 * (0.0352 + 0.0350),
        "the mean of the published collision cylinders, 0.0352 (left) and 0.0350 (right)",
    ),
    RealRobot(
        "locobot_create3",
        FIXTURES / "locobot/locobot_wx250s_create3.urdf",
        "locobot/ee_gripper_link",
        ("left_wheel_joint",),
        ("right_wheel_joint",),
        0.03575,
        "the wheel links' collision cylinders (create3_version/wheel.urdf.xacro)",
    ),
    RealRobot(
        "husky_ur5",
        FIXTURES / "husky_ur5/husky_ur5.urdf",
        "ur5_arm_tool0",
        ("front_left_wheel_joint", "rear_left_wheel_joint"),
        ("front_right_wheel_joint", "rear_right_wheel_joint"),
        0.1651,
        "husky_macro.urdf.xacro's ros2_control wheel_diameter 0.3302",
        # Clearpath's husky_control/config/control.yaml: wheel_separation_multiplier 1.875
        ("--track-multiplier", "1.875"),
    ),
)
#: The published Stretch RE1 file, not well-formed XML (see its PROVENANCE.md).
MALFORMED_RE1 = FIXTURES / "stretch_re1/stretch_description_RE1V0_tool_stretch_gripper.urdf"
