"""Mounting an arm URDF on a base URDF: one combined description, meshes resolved.

:func:`combine` takes a base description (with a frame to mount on, ``arm_mount`` on the shipped
bases; :data:`DEFAULT_BASE` by default) and an arm description (a URDF file or an
example-robot-data name, see :func:`resolve_arm`), and returns the XML of one robot whose tree
is the base's with the arm's root link attached to the mount frame by a fixed joint at a given
placement.

Names are never merged: a link, joint or material name of the arm that the base already uses is
either prefixed (``on_clash="prefix"``, the default; the renames are returned) or reported
(``on_clash="raise"``). An arm joint named like one of the arm's own links gets ``_joint``
after its name (Pinocchio's frames of links and joints share one namespace). The arm's
``<transmission>`` and ``<gazebo>`` elements are dropped (they only matter to simulators and
would refer to renamed joints); ``<mimic>`` references follow the renames.
"""

from __future__ import annotations

import hashlib
import logging
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from wmm_pin.arms import detect_ee_frame, resolve_arm
from wmm_pin.errors import FrameNotFound, InvalidParameter, InvalidURDF, URDFNotFound
from wmm_pin.meshes import resolve_meshes
from wmm_pin.urdf_io import URDFInfo, parse_urdf_string

if TYPE_CHECKING:
    from wmm_pin.robot import WMM

logger = logging.getLogger(__name__)

#: The shipped base an arm is mounted on by default: a mobile manipulator's base (r = 0.1 m,
#: track 0.4 m, about 30 kg, four casters); ``diff_drive_base.urdf`` is the paper's small base.
DEFAULT_BASE = "mobile_base.urdf"
#: Name of the fixed joint that :func:`combine` adds between the mount frame and the arm
#: (with a number after it when the base already has one).
MOUNT_JOINT = "arm_mount_fixed_joint"


@dataclass(frozen=True)
class Combined:
    """The result of :func:`combine`.

    Attributes:
        xml: The combined URDF, meshes resolved to absolute paths.
        arm_names: The arm's link and joint names in the combined description (after renames).
        renamed: Original arm link or joint name -> its name in the combined description, for
            every rename (the link's when a link and a joint of the arm share a name).
        renamed_links: The renamed links only.
        renamed_joints: The renamed joints only.
        mount_frame: The base frame the arm hangs from.
        info: The combined description, validated (what ``parse_urdf_string(xml)`` returns).
    """

    xml: str
    arm_names: frozenset[str]
    renamed: dict[str, str]
    renamed_links: dict[str, str]
    renamed_joints: dict[str, str]
    mount_frame: str
    info: URDFInfo


def placement(mount: object) -> pin.SE3:
    """A placement from ``None`` (identity), a ``pin.SE3``, a (4, 4) matrix or (x, y, z, r, p, y).

    Raises:
        InvalidParameter: Anything else, or non-finite numbers (field ``mount``).
    """
    if mount is None:
        return pin.SE3.Identity()
    if isinstance(mount, pin.SE3):  # checked as its matrix: pin.SE3 takes any 3 x 3 one
        mount = mount.homogeneous
    try:
        values = np.asarray(mount, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter("mount", f"expected xyz + rpy or an SE3, got {mount!r}") from None
    if not np.all(np.isfinite(values)):
        raise InvalidParameter("mount", f"must be finite, got {values}")
    if values.shape == (6,):
        return pin.SE3(pin.rpy.rpyToMatrix(*values[3:]), values[:3])
    if values.shape == (3,):
        return pin.SE3(np.eye(3), values)
    if values.shape == (4, 4):
        rot = values[:3, :3]
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
            raise InvalidParameter(
                "mount", "its rotation is not a rotation (orthonormal, determinant +1)"
            )
        if not np.array_equal(values[3], [0.0, 0.0, 0.0, 1.0]):
            raise InvalidParameter("mount", "the 4 x 4 matrix's last row is not 0, 0, 0, 1")
        return pin.SE3(rot, values[:3, 3])
    raise InvalidParameter("mount", f"expected 6 numbers (x y z roll pitch yaw), got {values}")


def _read(path: Path) -> tuple[str, ET.Element]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidURDF(f"{path}: cannot read the file ({exc})") from None
    _validate(text, str(path))  # named errors for a malformed description
    return text, ET.fromstring(text)


#: Digests (and sources) of the descriptions validated so far, a bounded set.
_VALIDATED: set[tuple[bytes, str]] = set()


def _validate(text: str, source: str) -> None:
    """Validate a description once per text: mounting the same files again skips the check.

    Only a digest of each text is kept, so a large description is not held in memory.
    """
    key = (hashlib.blake2b(text.encode(), digest_size=16).digest(), source)
    if key in _VALIDATED:
        return
    parse_urdf_string(text, source=source)
    if len(_VALIDATED) >= 64:
        _VALIDATED.clear()
    _VALIDATED.add(key)


def _names(root: ET.Element, tag: str) -> list[str]:
    return [el.get("name", "") for el in root.findall(tag)]


def combine(
    base_file: Path,
    arm_file: Path,
    mount: pin.SE3,
    *,
    mount_frame: str = "arm_mount",
    prefix: str | None = None,
    on_clash: str = "prefix",
    name: str | None = None,
) -> Combined:
    """Attach the arm of ``arm_file`` to the frame ``mount_frame`` of the base in ``base_file``.

    The arm's root link hangs from ``mount_frame`` (a link of the base, or a joint of the base,
    whose child link is then used) through a fixed joint :data:`MOUNT_JOINT` with placement
    ``mount``, expressed in the mount frame.

    Args:
        base_file: The base URDF.
        arm_file: The arm URDF.
        mount: ``arm_root_to_mount_frame`` placement.
        mount_frame: Base link (or joint) to mount on.
        prefix: When given, every arm link, joint and material name gets it in front.
        on_clash: What to do with arm names the base also uses: ``"prefix"`` renames them with
            ``prefix`` (``"arm_"`` when ``prefix`` is ``None``), ``"raise"`` raises.
        name: Name of the combined robot (default ``"<base>_<arm>"``).

    Returns:
        The combined description.

    Raises:
        InvalidURDF: Either file is malformed, or names clash and ``on_clash="raise"``.
        FrameNotFound: ``mount_frame`` is not a link or joint of the base.
        InvalidParameter: ``on_clash`` is not ``"prefix"`` or ``"raise"``.
    """
    if on_clash not in ("prefix", "raise"):
        raise InvalidParameter("on_clash", f"expected 'prefix' or 'raise', got {on_clash!r}")
    _, base = _read(base_file)
    _, arm = _read(arm_file)
    resolve_meshes(base, base_file)
    resolve_meshes(arm, arm_file)

    parent_link = _mount_link(base, mount_frame)
    mount_joint, maps = _rename_maps(base, arm, base_file, arm_file, prefix, on_clash)
    _apply_renames(arm, maps)

    arm_info = parse_urdf_string(ET.tostring(arm, encoding="unicode"), source=str(arm_file))
    combined = ET.Element("robot", {"name": name or f"{base.get('name', 'base')}_{arm_info.name}"})
    if base.text:
        combined.text = base.text
    for el in base:
        combined.append(el)
    rpy = pin.rpy.matrixToRpy(mount.rotation)
    joint = ET.SubElement(combined, "joint", {"name": mount_joint, "type": "fixed"})
    ET.SubElement(joint, "parent", {"link": parent_link})
    ET.SubElement(joint, "child", {"link": arm_info.root})
    ET.SubElement(
        joint,
        "origin",
        {"xyz": " ".join(repr(float(v)) for v in mount.translation), "rpy": _rpy_text(rpy)},
    )
    for el in arm:
        combined.append(el)
    ET.indent(combined)
    xml = ET.tostring(combined, encoding="unicode")
    info = parse_urdf_string(xml, source=f"{base_file.name} + {arm_file.name}")
    arm_names = frozenset(arm_info.links) | frozenset(arm_info.joints)
    return Combined(
        xml=xml,
        arm_names=arm_names,
        renamed={**maps["joint"], **maps["link"]},
        renamed_links=maps["link"],
        renamed_joints=maps["joint"],
        mount_frame=parent_link,
        info=info,
    )


def _mount_link(base: ET.Element, mount_frame: str) -> str:
    """The base link the arm hangs from: ``mount_frame``, or the child link of that joint."""
    base_links, base_joints = _names(base, "link"), _names(base, "joint")
    if mount_frame in base_links:
        return mount_frame
    for joint in base.findall("joint"):
        child = joint.find("child")
        if joint.get("name") == mount_frame and child is not None and child.get("link"):
            return str(child.get("link"))
    raise FrameNotFound(mount_frame, base_links + base_joints, what="mount frame")


def _rename_maps(
    base: ET.Element,
    arm: ET.Element,
    base_file: Path,
    arm_file: Path,
    prefix: str | None,
    on_clash: str,
) -> tuple[str, dict[str, dict[str, str]]]:
    """The mount joint's name and the arm's renames (original -> new) per kind of name."""
    base_links, base_joints = _names(base, "link"), _names(base, "joint")
    frames_taken = set(base_links) | set(base_joints)  # Pinocchio frames: one namespace
    mount_joint, count = MOUNT_JOINT, 1
    while mount_joint in frames_taken:
        count += 1
        mount_joint = f"{MOUNT_JOINT}_{count}"
    frames_taken.add(mount_joint)
    materials_taken = set(_names(base, "material"))
    arm_links, arm_joints = _names(arm, "link"), _names(arm, "joint")
    arm_materials = sorted({el.get("name", "") for el in arm.iter("material")} - {""})
    start = prefix or ""
    maps: dict[str, dict[str, str]] = {"link": {}, "joint": {}, "material": {}}
    clashes: list[str] = []
    for kind, names, taken in (
        ("link", arm_links, frames_taken),
        ("joint", arm_joints, frames_taken),
        ("material", arm_materials, materials_taken),
    ):
        for original in names:
            new = start + original
            if kind == "joint" and original in arm_links:
                # a joint named like a link of its own arm: Pinocchio's frames would clash
                new += "_joint"
                logger.info("arm joint %r renamed %r: a link has its name", original, new)
            if new in taken:
                clashes.append(original)
                extra = prefix if prefix is not None else "arm_"
                while new in taken:
                    new = extra + new
            taken.add(new)
            if new != original:
                maps[kind][original] = new
    if clashes and on_clash == "raise":
        raise InvalidURDF(
            f"{arm_file}: names also used by the base {base_file.name}: "
            f"{', '.join(sorted(set(clashes)))}; pass prefix= or on_clash='prefix'"
        )
    if clashes:
        logger.info("renamed arm names that the base also uses: %s", sorted(set(clashes)))

    return mount_joint, maps


def _apply_renames(arm: ET.Element, maps: dict[str, dict[str, str]]) -> None:
    """Rename the arm's names (and every reference to them); drop simulator-only elements."""

    def rename(kind: str, value: str) -> str:
        return maps[kind].get(value, value)

    for el in list(arm):
        if el.tag in ("transmission", "gazebo"):
            arm.remove(el)
    for el in arm.iter():
        name = el.get("name")
        if el.tag in ("link", "joint", "material") and name:
            el.set("name", rename(el.tag, name))
        elif el.tag in ("parent", "child") and el.get("link"):
            el.set("link", rename("link", el.get("link", "")))
        elif el.tag == "mimic" and el.get("joint"):
            el.set("joint", rename("joint", el.get("joint", "")))


def _rpy_text(rpy: Sequence[float]) -> str:
    return " ".join(repr(0.0 if abs(v) < 1e-15 else float(v)) for v in rpy)


def rename_keys(mapping: Mapping[str, float] | None, renamed: Mapping[str, str]) -> dict:
    """``mapping`` with its keys (arm joint names) renamed as in the combined description."""
    return {renamed.get(k, k): v for k, v in (mapping or {}).items()}


def mount_arm(
    cls: type[WMM],
    arm: str | os.PathLike,
    *,
    base: str | os.PathLike | None,
    mount: object,
    ee_frame: str | None,
    locked: Mapping[str, float] | None,
    mount_frame: str,
    prefix: str | None,
    on_clash: str,
    ready: Sequence[float] | None,
    **kwargs: Any,
) -> WMM:
    """The work of :meth:`wmm_pin.robot.WMM.mount` (see there): combine, check, build."""
    from wmm_pin.resources import urdf_path

    source = resolve_arm(arm)
    base_file = Path(base) if base is not None else urdf_path(DEFAULT_BASE)
    if not os.path.isfile(base_file):  # False, not OSError, for a name too long
        raise URDFNotFound(f"base URDF file not found: {base_file}")
    combined = combine(
        base_file,
        source.path,
        placement(mount),
        mount_frame=mount_frame,
        prefix=prefix,
        on_clash=on_clash,
    )
    renamed = combined.renamed
    if ee_frame is None and source.known is not None:
        ee_frame = source.known.ee_frame
    if ee_frame is None:
        ee_frame = detect_ee_frame(source.path.read_text(encoding="utf-8"))
    info = combined.info
    folders = tuple(str(p.resolve().parent) for p in (source.path, base_file))
    info = replace(info, mesh_folders=folders)
    if ee_frame is not None:
        ee_frame = renamed.get(ee_frame, ee_frame)
        if ee_frame not in combined.arm_names:
            if ee_frame not in set(info.links) | set(info.joints):
                raise FrameNotFound(ee_frame, combined.arm_names, what="end-effector frame")
            raise InvalidParameter(
                "ee_frame",
                f"{ee_frame!r} belongs to the base, it is not below the mount frame "
                f"{combined.mount_frame!r}",
            )
    robot = cls(info, ee_frame, locked=rename_keys(locked, combined.renamed_joints), **kwargs)
    if robot.ee_frame not in combined.arm_names:
        raise InvalidParameter(
            "ee_frame",
            f"the detected end effector {robot.ee_frame!r} is not below the mount; name one",
        )
    robot.renamed = dict(renamed)
    if ready is None and source.known is not None and len(source.known.ready) == robot.n_arm:
        ready = source.known.ready
    if ready is not None:
        robot.set_ready(ready)
    return robot
