"""The Pinocchio models of a robot: on a planar root joint, from the base frame, reduced.

Only :mod:`wmm_pin.robot` builds them; the rest of the library reads ``robot.model`` (base and
arm joints) and ``robot.full_model`` (every joint, for drawing).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from wmm_pin.detection import reference_configuration
from wmm_pin.errors import InvalidURDF
from wmm_pin.urdf_io import URDFInfo

#: Names of the base frame link and its fixed joint, added when the root link is off the base
#: frame (the names are in :data:`wmm_pin.detection.ADDED_FRAMES`).
BASE_LINK, BASE_JOINT = "wmm_base", "wmm_base_to_root"


def planar_model(xml: str, source: str) -> pin.Model:
    """The Pinocchio model of a URDF text on a planar root joint.

    Raises:
        InvalidURDF: Pinocchio refuses the description.
    """
    try:
        return pin.buildModelFromXML(xml, pin.JointModelPlanar())
    except (RuntimeError, ValueError) as exc:
        raise InvalidURDF(f"{source}: Pinocchio cannot build the model ({exc})") from None


def based_model(info: URDFInfo, published: pin.Model, origin: np.ndarray) -> pin.Model:
    """The model whose planar joint carries the base frame at ``origin`` of the root link.

    ``published`` (the URDF's own model) when ``origin`` is zero; otherwise the URDF with a
    :data:`BASE_LINK` root from which the published root link hangs (world poses unchanged).

    Raises:
        InvalidURDF: The URDF already uses :data:`BASE_LINK` or :data:`BASE_JOINT`.
    """
    if not np.any(np.abs(origin) > 1e-12):
        return published
    if {BASE_LINK, BASE_JOINT} & (set(info.links) | set(info.joints)):
        raise InvalidURDF(f"{info.source}: the names {BASE_LINK} and {BASE_JOINT} are wmm-pin's")
    origin_xyz = (float(origin[0]), float(origin[1]), float(origin[2]))
    return planar_model(with_base_link(info, origin_xyz, BASE_LINK, BASE_JOINT), info.source)


def reduced_model(
    full: pin.Model, locked: Mapping[str, float], source: str
) -> tuple[pin.Model, np.ndarray]:
    """The model without the locked joints, and the full configuration they are locked at.

    Raises:
        InvalidURDF: Pinocchio cannot lock them.
    """
    reference = reference_configuration(full, locked)
    lock_ids = [full.getJointId(name) for name in locked]
    if not lock_ids:
        return full.copy(), reference
    try:
        return pin.buildReducedModel(full, lock_ids, reference), reference
    except (RuntimeError, ValueError) as exc:
        raise InvalidURDF(f"{source}: Pinocchio cannot lock {sorted(locked)} ({exc})") from None


def with_base_link(
    info: URDFInfo, origin: tuple[float, float, float], link: str, joint: str
) -> str:
    """The URDF text with a new root ``link`` whose fixed ``joint`` holds the old root.

    The old root link hangs at ``-origin`` from the new one, so the new link's frame lies at
    ``origin`` in the old root link's frame (same axes). The rest of the text is unchanged.

    Args:
        info: The URDF.
        origin: Where the new root frame lies in the old root link's frame [m].
        link: Name of the new root link (not a name the URDF uses).
        joint: Name of its fixed joint (not a name the URDF uses).
    """
    root_el = ET.fromstring(info.xml)
    xyz = " ".join(repr(-float(v) + 0.0) for v in origin)
    base = ET.Element("link", {"name": link})
    fixed = ET.Element("joint", {"name": joint, "type": "fixed"})
    ET.SubElement(fixed, "parent", {"link": link})
    ET.SubElement(fixed, "child", {"link": info.root})
    ET.SubElement(fixed, "origin", {"xyz": xyz, "rpy": "0 0 0"})
    root_el.insert(0, fixed)
    root_el.insert(0, base)
    return ET.tostring(root_el, encoding="unicode")


def mount_in_base(model: pin.Model, joint_id: int) -> np.ndarray:
    """Where joint ``joint_id`` sits in the base frame [m], shape (3,), read-only.

    For the first arm joint (the mount point M) this is fixed: only fixed or locked joints lie
    between the base and it.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    offset = data.oMi[joint_id].translation.copy()
    offset.flags.writeable = False
    return offset
