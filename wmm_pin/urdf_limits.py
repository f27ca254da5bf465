"""Limits on the size of a URDF, checked before Pinocchio builds anything.

Pinocchio's URDF parser recurses once per link of a chain (a chain of a few thousand links
overflows the C++ stack and kills the interpreter), and a model's memory grows with the square
of its joint count. A wheeled mobile manipulator has a few dozen links; these limits leave a
wide margin above the largest real robot and refuse anything that would crash or exhaust memory.
What urdfdom cannot read (shapes, materials) is taken out first (:func:`readable_xml`).
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Protocol

from wmm_pin.errors import InvalidURDF

logger = logging.getLogger(__name__)

#: Largest URDF text [characters].
MAX_URDF_CHARS = 16 * 1024 * 1024
#: Most links (and so joints, one fewer) in a URDF.
MAX_LINKS = 1000
#: Deepest chain of joints from the root link to a leaf.
MAX_DEPTH = 200
#: Longest robot name [characters].
MAX_NAME_CHARS = 200
#: Most movable (revolute, continuous, prismatic) joints.
MAX_MOVABLE = 64


class _Joint(Protocol):
    @property
    def parent(self) -> str: ...

    @property
    def child(self) -> str: ...

    @property
    def movable(self) -> bool: ...


def check_size(chars: int, source: str) -> None:
    """Refuse a URDF text of more than :data:`MAX_URDF_CHARS`."""
    if chars > MAX_URDF_CHARS:
        raise InvalidURDF(
            f"{source}: {chars} characters, over the limit of {MAX_URDF_CHARS} for a URDF"
        )


def check_links(count: int, source: str) -> None:
    """Refuse more than :data:`MAX_LINKS` links."""
    if count > MAX_LINKS:
        raise InvalidURDF(f"{source}: {count} links, over the limit of {MAX_LINKS}")


def check_tree(root: str, joints: Mapping[str, _Joint], source: str) -> None:
    """Refuse a tree deeper than :data:`MAX_DEPTH` or with too many movable joints.

    At most :data:`MAX_MOVABLE` movable joints.
    """
    movable = sum(1 for joint in joints.values() if joint.movable)
    if movable > MAX_MOVABLE:
        raise InvalidURDF(f"{source}: {movable} movable joints, over the limit of {MAX_MOVABLE}")
    children: dict[str, list[str]] = {}
    for joint in joints.values():
        children.setdefault(joint.parent, []).append(joint.child)
    stack, deepest = [(root, 0)], 0
    while stack:
        link, depth = stack.pop()
        deepest = max(deepest, depth)
        if deepest > MAX_DEPTH:
            raise InvalidURDF(
                f"{source}: a chain of more than {MAX_DEPTH} joints from the root link, over "
                "the limit"
            )
        stack.extend((child, depth + 1) for child in children.get(link, ()))


def check_inertial(link_el: ET.Element, where: str) -> None:
    """Refuse a malformed, non-finite or negative mass, or a malformed inertia or its origin.

    Pinocchio's parser would print C++ noise and load it (a bad origin as zero), and the
    physics model's servo gains, made from the masses, would be negative.
    """
    inertial = link_el.find("inertial")
    if inertial is None:
        return
    values = [(el, "value", 1) for el in inertial.findall("mass")]
    values += [(el, a, 1) for el in inertial.findall("inertia") for a in sorted(el.attrib)]
    values += [(el, a, 3) for el in inertial.findall("origin") for a in ("xyz", "rpy")]
    for el, attr, count in values:
        text = el.get(attr)
        if text is None:
            continue
        try:
            numbers = [float(part) for part in text.split()]
        except ValueError:
            raise InvalidURDF(f"{where} inertial {el.tag} {attr}: not a number") from None
        if len(numbers) != count:
            raise InvalidURDF(f"{where} inertial {el.tag} {attr}: expected {count} numbers")
        if not all(math.isfinite(number) for number in numbers):
            raise InvalidURDF(f"{where} inertial {el.tag} {attr}: not finite")
        if el.tag == "mass" and numbers[0] < 0.0:
            raise InvalidURDF(f"{where} inertial mass: negative")


#: What a URDF shape needs to be read by urdfdom (Pinocchio's URDF parser): its attributes.
READABLE_SHAPES = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "mesh": ("filename",),
}


def readable_xml(root: ET.Element, xml: str, source: str) -> str:
    """``xml`` without what urdfdom (Pinocchio's URDF parser) cannot read, with a warning.

    For each of these urdfdom prints error lines to the terminal (naming what the file holds),
    and it drops the link's shapes from the bad one on, or the whole model:

    - a ``<collision>`` or ``<visual>`` without ``<geometry>``, a geometry without a shape, a
      shape URDF does not define (``<capsule>``, say) or one without an attribute it needs:
      the element is left out, and the link's other shapes load;
    - a ``<material>`` without a name attribute (an empty name is one), or with a ``<color>``
      that is not 3 or 4 numbers; at the top level also one with neither colour nor texture,
      or a second of one name: the material is left out (a visual keeps its shape, uncoloured).

    They are removed from ``root`` (the parsed ``xml``) too. ``xml`` itself is returned when
    there is none.

    Raises:
        InvalidURDF: The robot's ``version`` is not 1.0 to 1.2, the versions urdfdom reads, or
            its ``name`` (which messages and the viewer show) is not one printable line of at
            most :data:`MAX_NAME_CHARS` characters.
    """
    name = root.get("name") or ""
    if len(name) > MAX_NAME_CHARS or not name.isprintable():
        raise InvalidURDF(
            f"{source}: the robot's name must be one printable line of at most "
            f"{MAX_NAME_CHARS} characters"
        )
    version = root.get("version")
    if version is not None and version.strip() not in ("1.0", "1.1", "1.2"):
        raise InvalidURDF(f"{source}: the robot's version must be 1.0, 1.1 or 1.2 (URDF's)")
    removed = 0
    for link in root.iter("link"):
        for element in [*link.findall("collision"), *link.findall("visual")]:
            shape = element.find("geometry/*")
            needs = None if shape is None else READABLE_SHAPES.get(str(shape.tag))
            if shape is None or needs is None or not all(shape.get(a) for a in needs):
                link.remove(element)
                removed += 1
            elif element.tag == "visual":
                for material in element.findall("material"):
                    if not _readable_material(material, top=False):
                        element.remove(material)
                        removed += 1
    materials: set[str] = set()
    for material in root.findall("material"):
        label = material.get("name", "")
        if label in materials or not _readable_material(material, top=True):
            root.remove(material)
            removed += 1
        materials.add(label)
    if not removed:
        return xml
    logger.warning("%s: %d element(s) that URDF cannot describe are left out", source, removed)
    return ET.tostring(root, encoding="unicode")


def _readable_material(material: ET.Element, top: bool) -> bool:
    """Whether urdfdom reads ``material``; ``top``: one of the robot's, not a visual's."""
    if material.get("name") is None:  # (an empty name is one: makers' files have them)
        return False
    color, texture = material.find("color"), material.find("texture")
    if color is not None:
        try:
            rgba = [float(v) for v in (color.get("rgba") or "").split()]
        except ValueError:
            return False
        if len(rgba) not in (3, 4):
            return False
    has_texture = texture is not None and bool(texture.get("filename"))
    return not top or color is not None or has_texture
