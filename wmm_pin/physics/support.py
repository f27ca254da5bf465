"""What holds a robot up besides its wheels, in physics: its casters (no MuJoCo needed).

A caster is modelled as a frictionless sphere (a contact that pushes, never drags), the ideal
of a free swivel caster. Where a robot's casters come from, in this order:

0. Those the user gives (:attr:`PhysicsOptions.casters`, ``[physics] casters``): they replace
   whatever the file has (its caster links keep their mass and lose their shapes). Fetch's
   published file, for one, draws no caster: its base is one mesh.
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

A skid-steer base (more than two wheels) with none of these stands on its wheels. Any other
robot would stand on two wheels alone and tip: the plant refuses it with a named error
(``PhysicsModelError``, which says how to give them) rather than simulate a robot lying on its
chassis. :func:`support_of` makes this choice, for the physics model and for ``wmm inspect``.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from wmm_pin.robot import WMM
from wmm_pin.wheels import Wheel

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
        x: Position of its centre along the base link's x [m].
        y: Along the base link's y [m].
        radius: Its radius [m].
        z: Along the base link's z: where it touches the ground [m].
    """

    x: float
    y: float
    radius: float
    z: float


def caster_links(robot: WMM) -> list[str]:
    """Links of ``robot`` whose name contains ``caster`` and that have collision geometry."""
    root = ET.fromstring(robot.info.xml)
    found = []
    for link in root.findall("link"):
        name = link.get("name", "")
        if "caster" in name.lower() and link.find("collision") is not None:
            found.append(name)
    return found


class Support(NamedTuple):
    """What the physics model stands a robot on besides its driven wheels: one of these.

    Attributes:
        links: The URDF's caster links whose collision shapes are kept.
        spheres: Caster spheres added to the base link.
        skid_wheels: The wheel count of a skid-steer base standing on its wheels alone, else 0.
        given: Whether the spheres are the user's (:attr:`PhysicsOptions.casters`).
    """

    links: tuple[str, ...]
    spheres: tuple[Caster, ...]
    skid_wheels: int
    given: bool = False

    def describe(self) -> str:
        """In words, for ``wmm inspect``."""
        if self.links:
            return f"stands on its {len(self.links)} caster links ({', '.join(self.links)})"
        if self.spheres:
            origin = "given" if self.given else "drawn on its base, or the paper robot's"
            return f"stands on {len(self.spheres)} caster spheres ({origin})"
        if self.skid_wheels:
            return f"stands on its {self.skid_wheels} wheels (skid steer: a side's wheels alike)"
        return "no caster in the file: give physics.casters, (x, y, radius) [m], for MuJoCo"


def support_of(robot: WMM, given: tuple[tuple[float, float, float], ...] | None = None) -> Support:
    """What ``robot`` stands on in physics, chosen in the module docstring's order.

    ``given``: :attr:`PhysicsOptions.casters`. Nothing at all when every field is empty.
    """
    links = () if given is not None else tuple(caster_links(robot))
    spheres = () if links else tuple(added_casters(robot, given))
    wheels = len(robot.wheels)
    skid = wheels if wheels > 2 and not (links or spheres) else 0
    return Support(links, spheres, skid, given is not None)


def added_casters(
    robot: WMM, given: tuple[tuple[float, float, float], ...] | None = None
) -> list[Caster]:
    """Caster spheres for the base link (caster links come first: :func:`support_of`).

    Those ``given``, else the paper's robot's from :data:`SUPPORT`, else the base link's drawn
    spheres that touch the ground.
    """
    if given is not None:  # in the base frame, on the ground: in the base link's frame
        to_root = np.linalg.inv(robot.root_to_base)
        casters = []
        for x, y, r in given:
            cx, cy, cz = (to_root[:3, :3] @ (x, y, r) + to_root[:3, 3]).tolist()
            casters.append(Caster(cx, cy, r, cz))
        return casters
    if robot.name in SUPPORT:
        return [Caster(x, y, r, r) for x, y, r in SUPPORT[robot.name]]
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
                    casters.append(Caster(xyz[0], xyz[1], radius, radius))  # on the ground
    return casters


def neutral_placements(robot: WMM) -> dict[str, pin.SE3]:
    """Every link's placement in the base frame (the ground is z = 0), the robot at neutral.

    A link's frame is looked up as a body: a joint may carry the same name (the Husky + UR5's
    fixed joint ``ur5_arm_base`` and its link), and Pinocchio refuses an ambiguous name.
    """
    model, data = robot.full_model, robot.full_model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    return {
        link: data.oMf[model.getFrameId(link, pin.BODY)].copy()
        for link in robot.info.links
        if model.existFrame(link, pin.BODY)  # (a joint's frame may have a link's name)
    }


def floor_radius(height: float, radius: float) -> float | None:
    """The radius of a caster sphere centred ``height`` [m] above the ground, at most ``height``.

    A sphere lower than its radius would lift the wheels off the ground; ``None`` when its
    centre is not above the ground at all.
    """
    if height < radius:
        logger.debug("a caster sphere of radius %.4f m shrunk to %.4f m", radius, height)
    return min(radius, height) if height > 0.0 else None


def mass_matrix(robot: WMM) -> np.ndarray:
    """The reduced model's joint-space inertia in the ready posture (base: v_x, v_y, w)."""
    model = robot.model
    data = model.createData()
    return np.asarray(pin.crba(model, data, robot.configuration(robot.ready_state())))


def wheel_inertia(robot: WMM, inertia: np.ndarray) -> float:
    """The robot's inertia as one wheel feels it: the larger of J^T M J for either wheel [kg m^2].

    J maps the wheel's rate to the base's (v_x, v_y, w): (r / 2, 0, -+r / (2 b)); M is the
    base block of the joint-space inertia. Both the robot's mass and its yaw inertia count (on
    a narrow track the yaw inertia dominates).
    """
    r, b = robot.base.wheel_radius, robot.base.half_track
    block = inertia[:3, :3]
    values = []
    for sign in (-1.0, 1.0):
        column = np.array([0.5 * r, 0.0, sign * 0.5 * r / b])
        values.append(float(column @ block @ column))
    return max(values)


def sides(robot: WMM) -> tuple[tuple[Wheel, ...], tuple[Wheel, ...]]:
    """The (left, right) sides' wheels, each front to back (``robot.wheels``' order)."""
    left = tuple(w for w in robot.wheels if w.side == "left")
    return left, tuple(w for w in robot.wheels if w.side == "right")


def drive_pair(robot: WMM) -> tuple[str, str]:
    """The (left, right) wheel joints the physics model drives: each side's first (its front).

    A differential drive has one wheel a side; on a skid-steer base (several a side, driven
    alike) every other wheel is tied to its side's first (:func:`wheel_ties`).
    """
    left, right = sides(robot)
    return left[0].joint, right[0].joint


def wheel_ties(robot: WMM) -> list[tuple[str, str, float]]:
    """(wheel joint, its side's driven joint, ratio) of every wheel tied to another.

    The ratio makes both turn the base forward alike (their joint axes may be opposite): the
    tied wheel's angle is the ratio times the driven one's, as a skid-steer drive's chain or
    gears make it.
    """
    return [
        (w.joint, side[0].joint, w.sign / side[0].sign) for side in sides(robot) for w in side[1:]
    ]
