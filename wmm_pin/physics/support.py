"""What holds a robot up besides its wheels, in physics: its casters (no MuJoCo needed).

A caster is modelled as a frictionless sphere (a contact that pushes, never drags), the ideal
of a free swivel caster. Where a robot's casters come from, in this order:

1. Links whose name contains ``caster`` and that have collision geometry (the shipped
   ``urdf/mobile_base.urdf`` has four): their collision shapes, made frictionless (a mesh
   shape becomes a sphere centred on the link, touching the ground; a sphere that reaches
   below the ground is shrunk to touch it, :func:`floor_radius`: published so, a Create 3's
   front caster would hold its drive wheels 1 mm off the floor, where the real ones ride on
   a suspension).
2. Otherwise, spheres drawn on the base link that touch the ground (a caster drawn as a
   visual only, as on the paper's robot).
3. The paper's robot (``urdf/paper_wmm.urdf``, robot name ``paper_wmm``) gets a second
   caster: :data:`PAPER_CASTERS` replace its one drawn caster on the centre line. On one
   caster its 0.08 m track and the caster make a narrow triangle that the arm's weight tips
   over as soon as the arm swings to the side (``tests/physics/test_support.py`` shows it);
   the two casters sit where the drawn one is, 0.12 m to each side. Its kinematics (and its
   URDF) are unchanged: this is part of its physics model only.

A robot with none of these stands on its wheels alone and tips: the plant refuses it with a
named error (``PhysicsModelError``) rather than simulate a robot lying on its chassis.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from typing import NamedTuple

import pinocchio as pin

from wmm_pin.robot import WMM

logger = logging.getLogger(__name__)

#: Largest height [m] of the bottom of a drawn sphere for it to count as a caster.
GROUND_TOLERANCE = 1e-3
#: The paper robot's casters in its physics model: (x, y, radius) [m] in the base frame.
PAPER_CASTERS = ((0.27, 0.12, 0.015), (0.27, -0.12, 0.015))
#: Robot names whose physics model carries the casters given here instead of their own.
SUPPORT = {"paper_wmm": PAPER_CASTERS}


class Caster(NamedTuple):
    """A frictionless caster sphere on the base link.

    Attributes:
        x: Position of its centre along the base's x [m].
        y: Along the base's y [m].
        radius: Its radius (its centre is this high above the ground) [m].
    """

    x: float
    y: float
    radius: float


def caster_links(robot: WMM) -> list[str]:
    """Links of ``robot`` whose name contains ``caster`` and that have collision geometry."""
    root = ET.fromstring(robot.info.xml)
    found = []
    for link in root.findall("link"):
        name = link.get("name", "")
        if "caster" in name.lower() and link.find("collision") is not None:
            found.append(name)
    return found


def added_casters(robot: WMM) -> list[Caster]:
    """The casters the physics model adds to ``robot`` (none when it has caster links).

    See the module docstring: the paper's robot's from :data:`SUPPORT`, else the base link's
    drawn spheres that touch the ground.
    """
    if caster_links(robot):
        return []
    if robot.name in SUPPORT:
        return [Caster(*c) for c in SUPPORT[robot.name]]
    root = ET.fromstring(robot.info.xml)
    casters = []
    for link in root.findall("link"):
        if link.get("name") != robot.info.root:
            continue
        for visual in link.findall("visual"):
            sphere = visual.find("geometry/sphere")
            if sphere is None:
                continue
            origin = visual.find("origin")
            xyz = [
                float(v)
                for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()
            ]
            radius = float(sphere.get("radius", "0"))
            if len(xyz) == 3 and radius > 0 and math.isfinite(radius):
                if abs(xyz[2] - radius) < GROUND_TOLERANCE:
                    casters.append(Caster(xyz[0], xyz[1], radius))
    return casters


def neutral_placements(robot: WMM) -> dict[str, pin.SE3]:
    """Every link's placement in the base frame (the ground is z = 0), the robot at neutral.

    A link's frame is looked up as a body: a joint may carry the same name (the Husky + UR5's
    fixed joint ``ur5_arm_base`` and its link), and Pinocchio refuses an ambiguous name.
    """
    model, data = robot.full_model, robot.full_model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    return {
        link: data.oMf[model.getFrameId(link, pin.FrameType.BODY)].copy()
        for link in robot.info.links
        if model.existFrame(link, pin.FrameType.BODY)
    }


def floor_radius(height: float, radius: float) -> float | None:
    """The radius of a caster sphere centred ``height`` [m] above the ground, at most ``height``.

    A sphere lower than its radius would lift the wheels off the ground; ``None`` when its
    centre is not above the ground at all.
    """
    if height < radius:
        logger.debug("a caster sphere of radius %.4f m shrunk to %.4f m", radius, height)
    return min(radius, height) if height > 0.0 else None
