"""What is read off a URDF: wheel radius from any geometry, base frame, end effector, limits."""

from __future__ import annotations

import logging
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from wmm_pin import WMM, InvalidParameter, State, urdf_path
from wmm_pin.cli import main
from wmm_pin.detection import DEFAULT_RIM_SPEED
from wmm_pin.errors import WheelRadiusUnknown, WheelsOffAxle
from wmm_pin.kinematics import ee_position

AXLE_HEIGHT = 0.07  # [m] above the root link of the robots below
#: A cylinder turned about x from z onto y, the wheel axis (``R``: its radius).
CYLINDER_ALONG_Y = (
    '<origin rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="R" length="0.02"/>'
    "</geometry>"
)


def write_cylinder_stl(
    path: Path, radius: float, length: float, sides: int = 48, axis: str = "y"
) -> Path:
    """A binary STL cylinder about the y (or x) axis, centred on the origin."""
    angles = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    rim = [(radius * math.cos(a), radius * math.sin(a)) for a in angles]
    half = 0.5 * length
    triangles = []
    for i in range(sides):
        (x0, z0), (x1, z1) = rim[i], rim[(i + 1) % sides]
        a, b = (x0, -half, z0), (x1, -half, z1)
        c, d = (x1, half, z1), (x0, half, z0)
        triangles += [(a, b, c), (a, c, d), ((0.0, -half, 0.0), b, a), ((0.0, half, 0.0), d, c)]
    path.parent.mkdir(parents=True, exist_ok=True)
    if axis == "x":  # (x, y, z) -> (y, -x, z): the y axis onto x
        triangles = [tuple((v[1], -v[0], v[2]) for v in t) for t in triangles]
    with path.open("wb") as out:
        out.write(b"\0" * 80 + struct.pack("<I", len(triangles)))
        for triangle in triangles:
            out.write(struct.pack("<12fH", 0.0, 0.0, 0.0, *sum(triangle, ()), 0))
    return path


def wheeled(wheel_shape: str, extra: str = "", limit: str = "", arm_leaf: str = "tool") -> str:
    """A base with two wheels (their shape given) at 0.07 m above its root, and a 1-joint arm."""
    wheels = "".join(
        f"""<link name="{side}_wheel"><collision>{wheel_shape}</collision></link>
        <joint name="{side}_wheel_joint" type="continuous"><parent link="base"/>
          <child link="{side}_wheel"/><origin xyz="0 {y} {AXLE_HEIGHT}"/><axis xyz="0 1 0"/>
          {limit}</joint>"""
        for side, y in (("left", 0.2), ("right", -0.2))
    )
    return f"""<robot name="test"><link name="base"/>{wheels}
      <link name="link1"/><joint name="joint1" type="revolute"><parent link="base"/>
        <child link="link1"/><origin xyz="0.1 0 0.3"/><axis xyz="0 0 1"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <link name="{arm_leaf}"/><joint name="tool_joint" type="fixed"><parent link="link1"/>
        <child link="{arm_leaf}"/><origin xyz="0.3 0 0"/></joint>{extra}</robot>"""


def mesh(filename: str, scale: str = "1 1 1", rpy: str = "0 0 0") -> str:
    return (
        f'<origin rpy="{rpy}"/><geometry><mesh filename="{filename}" scale="{scale}"/></geometry>'
    )


@pytest.fixture
def package(tmp_path, monkeypatch) -> Path:
    """A ROS-style package folder ``mypkg`` with a 5 cm wheel mesh (and a stray one outside),
    named as a package root (meshes outside the URDF's folder are read only from those)."""
    from wmm_pin import meshes

    write_cylinder_stl(tmp_path / "mypkg/meshes/wheel.stl", 0.05, 0.03)
    write_cylinder_stl(tmp_path / "mypkg/meshes/wheel_x.stl", 0.05, 0.03, axis="x")
    write_cylinder_stl(tmp_path / "outside/wheel.stl", 0.05, 0.03)
    monkeypatch.setattr(meshes, "PACKAGE_ROOTS", [tmp_path / "mypkg"])
    return tmp_path / "mypkg"


def load(folder: Path, xml: str, **options) -> WMM:
    path = folder / "urdf" / "robot.urdf"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(xml)
    return WMM.from_urdf(path, "tool", **options)


# ---------------------------------------------------------------- wheel radius
@pytest.mark.parametrize(
    ("shape", "radius"),
    [
        (mesh("package://mypkg/meshes/wheel.stl"), 0.05),
        (mesh("package://mypkg/meshes/wheel.stl", scale="2 2 2"), 0.10),
        # a mesh about x in its file, turned onto the wheel axis y by its origin
        (mesh("package://mypkg/meshes/wheel_x.stl", rpy="0 0 1.5707963267948966"), 0.05),
    ],
)
def test_wheel_radius_is_the_mesh_extent_about_the_axis(package, shape, radius):
    robot = load(package, wheeled(shape))
    assert robot.base.wheel_radius == pytest.approx(radius, abs=1e-7)  # float32 STL
    assert "mesh extent" in robot.detection.wheel_radius.source
    # the base frame is one radius below the axle: the root link is that far above the ground
    assert robot.root_to_base[2, 3] == pytest.approx(radius - AXLE_HEIGHT, abs=1e-7)


@pytest.mark.parametrize(
    "filename",
    [
        "OUTSIDE/wheel.stl",  # absolute, outside the package
        "package://mypkg/../outside/wheel.stl",  # escapes the package folder
        "package://mypkg/meshes/missing.stl",
        "../meshes/wheel.stl",  # relative, outside the URDF's folder
        "package://outside/wheel.stl",  # a folder beside the package, not a package root
    ],
)
def test_meshes_outside_the_package_are_not_read(package, filename):
    filename = filename.replace("OUTSIDE", str(package.parent / "outside"))
    robot = load(package, wheeled(mesh(filename)))
    # no mesh read: the axle height above the root link, the documented fallback
    assert robot.base.wheel_radius == pytest.approx(AXLE_HEIGHT)
    assert "axle height above the origin of the root link" in robot.detection.wheel_radius.source


def test_sphere_and_cylinder_wheels(tmp_path):
    sphere = '<geometry><sphere radius="0.06"/></geometry>'
    assert load(tmp_path, wheeled(sphere)).base.wheel_radius == pytest.approx(0.06)
    along = CYLINDER_ALONG_Y.replace("R", "0.065")
    assert load(tmp_path, wheeled(along)).base.wheel_radius == pytest.approx(0.065)
    across = '<geometry><cylinder radius="0.065" length="0.02"/></geometry>'  # about z: ignored
    robot = load(tmp_path, wheeled(across))
    assert robot.base.wheel_radius == pytest.approx(AXLE_HEIGHT)


def test_radius_from_the_lowest_contact(tmp_path):
    """A caster whose sphere reaches 1 cm below the root link: the ground is there."""
    caster = """<link name="caster"><collision><geometry><sphere radius="0.02"/></geometry>
      </collision></link><joint name="caster_joint" type="fixed"><parent link="base"/>
      <child link="caster"/><origin xyz="-0.3 0 0.01"/></joint>"""
    robot = load(tmp_path, wheeled("", extra=caster))
    assert robot.base.wheel_radius == pytest.approx(AXLE_HEIGHT + 0.01)
    assert "collision sphere of 'caster'" in robot.detection.wheel_radius.source
    np.testing.assert_allclose(robot.root_to_base[:3, 3], [0.0, 0.0, 0.01], atol=1e-15)


def test_no_radius_anywhere_names_the_flag(tmp_path):
    xml = (
        wheeled("")
        .replace(f"0 0.2 {AXLE_HEIGHT}", "0 0.2 -0.1")
        .replace(f"0 -0.2 {AXLE_HEIGHT}", "0 -0.2 -0.1")
    )
    with pytest.raises(WheelRadiusUnknown, match="--wheel-radius"):
        load(tmp_path, xml)
    assert load(tmp_path, xml, wheel_radius=0.05).root_to_base[2, 3] == pytest.approx(0.15)


def test_close_radii_are_averaged_with_a_warning_and_far_ones_refused(tmp_path, caplog):
    def two(left: float, right: float) -> str:
        xml = wheeled(CYLINDER_ALONG_Y.replace("R", "LEFT"))
        return xml.replace("LEFT", str(left), 1).replace("LEFT", str(right), 1)

    with caplog.at_level(logging.WARNING):
        robot = load(tmp_path, two(0.0352, 0.0350))  # Kobuki: 0.57 %
    assert robot.base.wheel_radius == pytest.approx(0.0351)
    assert robot.detection.warnings and "0.0351" in caplog.text
    with pytest.raises(WheelRadiusUnknown, match="differ by more than 2%.*--wheel-radius"):
        load(tmp_path, two(0.0352, 0.0340))  # 3.4 %
    assert load(tmp_path, two(0.0352, 0.0340), wheel_radius=0.035).base.wheel_radius == 0.035


# ---------------------------------------------------------------- limits, axle
def test_wheels_without_a_velocity_limit_get_the_documented_default(tmp_path):
    sphere = '<geometry><sphere radius="0.05"/></geometry>'
    robot = load(tmp_path, wheeled(sphere))
    assert robot.base.max_wheel_speed == pytest.approx(DEFAULT_RIM_SPEED / 0.05)
    assert robot.detection.max_wheel_speed.source.startswith("default")
    limited = load(tmp_path, wheeled(sphere, limit='<limit effort="1" velocity="7"/>'))
    assert limited.base.max_wheel_speed == 7.0
    assert load(tmp_path, wheeled(sphere), max_wheel_speed=3.0).base.max_wheel_speed == 3.0


def test_wheels_at_different_heights_do_not_share_an_axle(tmp_path):
    xml = wheeled('<geometry><sphere radius="0.05"/></geometry>').replace(
        f"0 -0.2 {AXLE_HEIGHT}", "0 -0.2 0.08"
    )
    with pytest.raises(WheelsOffAxle, match="0.0100 m along z"):
        load(tmp_path, xml)


def test_root_link_off_the_axle_centre_hangs_from_the_base_frame():
    """The paper robot with its wheels 0.1 m ahead: the base frame moves under the new axle."""
    xml = (
        urdf_path("paper_wmm")
        .read_text()
        .replace('origin xyz="0 0.04 0.04"', 'origin xyz="0.1 0.04 0.04"')
        .replace('origin xyz="0 -0.04 0.04"', 'origin xyz="0.1 -0.04 0.04"')
    )
    shifted, paper = WMM.from_urdf_string(xml, "ee_link"), WMM.paper()
    np.testing.assert_allclose(shifted.root_to_base[:3, 3], [-0.1, 0.0, 0.0], atol=1e-15)
    assert "wmm_base" not in shifted.frame_names
    for x, y, phi in ((0.0, 0.0, 0.0), (1.2, -0.4, 2.3)):
        s = State(x, y, phi, [0.3, -0.5])
        root = s.replace(x=x - 0.1 * math.cos(phi), y=y - 0.1 * math.sin(phi))
        np.testing.assert_allclose(ee_position(shifted, s), ee_position(paper, root), atol=1e-14)


# ---------------------------------------------------------------- end effector
FINGERS = """<link name="hand"/><joint name="hand_joint" type="revolute"><parent link="tool"/>
  <child link="hand"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="finger_a"/><joint name="finger_a_joint" type="prismatic"><parent link="hand"/>
  <child link="finger_a"/><axis xyz="0 1 0"/>
  <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <link name="finger_b"/><joint name="finger_b_joint" type="prismatic"><parent link="hand"/>
  <child link="finger_b"/><axis xyz="0 -1 0"/>
  <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>"""
TCP = """<link name="arm_tcp"/><joint name="tcp_joint" type="fixed"><parent link="hand"/>
  <child link="arm_tcp"/><origin xyz="0.1 0 0"/></joint>"""


def test_tied_fingers_without_a_named_frame_list_the_candidates(tmp_path):
    xml = wheeled('<geometry><sphere radius="0.05"/></geometry>', extra=FINGERS)
    path = tmp_path / "fingers.urdf"
    path.write_text(xml)
    with pytest.raises(InvalidParameter, match="finger_a, finger_b") as info:
        WMM.from_urdf(path)
    assert info.value.field == "ee_frame"
    named = xml.replace("</robot>", TCP + "</robot>")
    robot = WMM.from_urdf_string(named)
    assert robot.ee_frame == "arm_tcp"
    assert robot.arm_joints == ("joint1", "hand_joint")
    assert "makers' end-effector name" in robot.detection.ee_frame.source


# ---------------------------------------------------------------- wmm inspect
def test_inspect_answers_for_a_urdf_that_is_no_wmm(capsys):
    assert main(["inspect", str(urdf_path("compact_arm"))]) == 0
    out = capsys.readouterr().out
    assert "wheel joint candidates (continuous, named 'wheel', not 'caster'): none" in out
    assert "--wheel-joints" in out and "not yet a usable WMM" in out
    assert "tool (" in out  # the arm's leaf, a candidate end effector


@pytest.mark.parametrize("name", ["tiago", "paper_wmm", "paper_wmm.urdf"])
def test_inspect_takes_shipped_and_example_robot_data_names(name, capsys):
    assert main(["inspect", name]) == 0
    assert "status      usable" in capsys.readouterr().out


def test_inspect_of_an_unknown_name_lists_the_robots(capsys):
    assert main(["inspect", "no_such_robot"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot" in err and "tiago" in err and "paper_wmm" in err


def test_inspect_passes_the_robot_flags(capsys):
    argv = ["inspect", "paper_wmm", "--wheel-radius", "0.05", "--lock", "joint2=0.5"]
    assert main([*argv, "--max-wheel-speed", "9", "--half-track", "0.2"]) == 0
    out = capsys.readouterr().out
    assert "wheel radius    0.05 m: given" in out and "wheel speed     9 rad/s: given" in out
    assert "joint2=0.5" in out and "half track      0.2 m: given" in out
    assert main(["inspect", "paper_wmm", "--lock", "joint2"]) == 2
    assert "--lock: expected NAME=VALUE" in capsys.readouterr().err


def test_the_drawn_geometry_of_an_offset_root_is_where_the_published_file_puts_it():
    """The viewer loads the published URDF's shapes onto the model with the added base frame."""
    import pinocchio as pin

    from wmm_pin.viz.drawn_robot import visual_geometry

    xml = (
        urdf_path("paper_wmm")
        .read_text()
        .replace('origin xyz="0 0.04 0.04"', 'origin xyz="0.1 0.04 0.04"')
        .replace('origin xyz="0 -0.04 0.04"', 'origin xyz="0.1 -0.04 0.04"')
    )
    placements = []
    s = State(0.7, -0.2, 0.9, [0.3, -0.5])
    root = s.replace(x=0.7 - 0.1 * math.cos(0.9), y=-0.2 - 0.1 * math.sin(0.9))
    for robot, state in ((WMM.from_urdf_string(xml, "ee_link"), s), (WMM.paper(), root)):
        geometry = visual_geometry(robot, [])
        data, geometry_data = robot.full_model.createData(), geometry.createData()
        pin.forwardKinematics(robot.full_model, data, robot.full_configuration(state))
        pin.updateGeometryPlacements(robot.full_model, data, geometry, geometry_data)
        names = [o.name for o in geometry.geometryObjects]
        chassis = next(i for i, n in enumerate(names) if not n.startswith(("left", "right")))
        placements.append(geometry_data.oMg[chassis].homogeneous)
    np.testing.assert_allclose(placements[0], placements[1], atol=1e-14)
