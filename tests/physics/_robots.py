"""Robots the physics tests share."""

from __future__ import annotations

from wmm_pin import WMM, urdf_path


def shifted_paper_robot() -> WMM:
    """The paper robot with its wheels 0.1 m ahead: its root link is off the base frame.

    The base frame (under the wheel axle) is 0.1 m ahead of the URDF's root link, as on real
    bases whose root link is not at the axle centre (Fetch, a LoCoBot on a Create 3).
    """
    xml = (
        urdf_path("paper_wmm")
        .read_text()
        .replace('origin xyz="0 0.04 0.04"', 'origin xyz="0.1 0.04 0.04"')
        .replace('origin xyz="0 -0.04 0.04"', 'origin xyz="0.1 -0.04 0.04"')
    )
    robot = WMM.from_urdf_string(xml, "ee_link")
    assert robot.root_to_base[:3, 3].tolist() == [-0.1, 0.0, 0.0]
    return robot
