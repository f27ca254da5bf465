"""Reading and validating URDF files before Pinocchio sees them.

Pinocchio's URDF parser reports malformed input with C++ exceptions that do not say which
element is at fault, and accepts some descriptions that make no sense for a wheeled robot. This
module parses the XML itself, checks the tree (one root, no loops, every referenced link present,
finite numbers) and returns a :class:`URDFInfo` with what the rest of the library needs.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from wmm_pin.errors import InvalidURDF, URDFNotFound
from wmm_pin.urdf_limits import check_inertial, check_links, check_size, check_tree, readable_xml

MOVABLE_TYPES = frozenset({"revolute", "continuous", "prismatic"})
JOINT_TYPES = MOVABLE_TYPES | {"fixed", "floating", "planar"}


@dataclass(frozen=True)
class JointInfo:
    """One ``<joint>`` element.

    Attributes:
        name: Joint name.
        type: URDF joint type.
        parent: Parent link name.
        child: Child link name.
        xyz: Origin translation in the parent link frame [m].
        rpy: Origin roll, pitch, yaw [rad].
        axis: Unit joint axis in the joint frame.
        lower: Lower position limit [rad or m] (``-inf`` when absent or continuous).
        upper: Upper position limit [rad or m] (``+inf`` when absent or continuous).
        velocity: Velocity limit [rad/s or m/s] (``inf`` when absent or zero).
        mimic: The joint this one mimics (``<mimic joint=...>``), else ``None``.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float
    mimic: str | None = None

    @property
    def movable(self) -> bool:
        """Whether the joint has a degree of freedom (revolute, continuous, prismatic)."""
        return self.type in MOVABLE_TYPES


@dataclass(frozen=True)
class Geometry:
    """One ``<collision>`` or ``<visual>`` shape of a link.

    Attributes:
        tag: ``"collision"`` or ``"visual"``.
        kind: The shape's element: ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``.
        size: Box (x, y, z) [m]; cylinder (radius, length) [m]; sphere (radius,) [m]; mesh
            scale (sx, sy, sz).
        filename: A mesh's ``filename`` attribute, as written (empty for the other shapes).
        xyz: Origin translation in the link frame [m].
        rpy: Origin roll, pitch, yaw [rad].
    """

    tag: str
    kind: str
    size: tuple[float, ...]
    filename: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


@dataclass(frozen=True)
class URDFInfo:
    """A validated URDF.

    Attributes:
        name: The robot's name.
        xml: The XML text, as read.
        source: Where it came from (a path, or ``"<string>"``).
        links: Link names, in document order.
        joints: Joints by name, in document order.
        root: The root link (the one that is no joint's child).
        geometry: The shapes of each link that has any, collision ones first.
        mesh_folders: The folders its meshes may be read from besides the package roots (the
            URDF's own folder; a mounted robot's arm and base folders), see :mod:`wmm_pin.meshes`.
    """

    name: str
    xml: str
    source: str
    links: tuple[str, ...]
    joints: dict[str, JointInfo]
    root: str
    geometry: dict[str, tuple[Geometry, ...]]
    mesh_folders: tuple[str, ...] = field(default=(), compare=False)

    @cached_property
    def _parent_joints(self) -> dict[str, JointInfo]:
        return {joint.child: joint for joint in self.joints.values()}

    @cached_property
    def _children(self) -> dict[str, list[JointInfo]]:
        children: dict[str, list[JointInfo]] = {}
        for joint in self.joints.values():
            children.setdefault(joint.parent, []).append(joint)
        return children

    def parent_joint(self, link: str) -> JointInfo | None:
        """The joint whose child is ``link`` (``None`` for the root)."""
        return self._parent_joints.get(link)

    def chain(self, link: str) -> list[JointInfo]:
        """Joints from the root down to ``link``, root side first."""
        chain = []
        joint = self.parent_joint(link)
        while joint is not None:
            chain.append(joint)
            joint = self.parent_joint(joint.parent)
        return chain[::-1]

    def leaves(self) -> list[str]:
        """Links that are no joint's parent."""
        parents = {j.parent for j in self.joints.values()}
        return [link for link in self.links if link not in parents]

    def children(self, link: str) -> list[JointInfo]:
        """The joints whose parent is ``link``, in document order."""
        return list(self._children.get(link, ()))

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it, depth first."""
        links, stack = [], [link]
        while stack:
            current = stack.pop()
            links.append(current)
            stack.extend(reversed([j.child for j in self.children(current)]))
        return links


def read_urdf(path: str | Path) -> URDFInfo:
    """Read and validate a URDF file.

    Args:
        path: Path to the ``.urdf`` file.

    Returns:
        The validated description.

    Raises:
        URDFNotFound: The file does not exist.
        InvalidURDF: The file is not well-formed XML or not a valid robot tree.
    """
    path = Path(path)
    if not os.path.isfile(path):  # False, not OSError, for a name too long
        raise URDFNotFound(f"URDF file not found: {path}")
    try:
        check_size(path.stat().st_size, str(path))
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidURDF(f"{path}: cannot read the file ({type(exc).__name__})") from None
    info = parse_urdf_string(text, source=str(path))
    return replace(info, mesh_folders=(str(path.resolve().parent),))


def parse_urdf_string(xml: str, source: str = "<string>") -> URDFInfo:
    """Validate URDF text.

    Args:
        xml: The URDF document.
        source: A name for error messages.

    Returns:
        The validated description.

    Raises:
        InvalidURDF: Malformed XML, a missing or duplicate name, an unknown link, a loop, several
            roots, a non-finite or malformed number, or inconsistent limits. The message names the
            element and the field.
    """
    check_size(len(xml), source)
    try:
        root_el = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise InvalidURDF(f"{source}: malformed XML ({exc})") from None
    if root_el.tag != "robot":
        raise InvalidURDF(f"{source}: the root element is <{root_el.tag}>, expected <robot>")
    name = root_el.get("name") or "robot"
    xml = readable_xml(root_el, xml, source)

    links, geometry = _parse_links(root_el, source)
    joints: dict[str, JointInfo] = {}
    for el in root_el.findall("joint"):
        joint = _parse_joint(el, source)
        if joint.name in joints:
            raise InvalidURDF(f"{source}: joint {joint.name!r} is defined twice")
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise InvalidURDF(
                    f"{source}: joint {joint.name!r}: {role} link {link!r} is not defined"
                )
        joints[joint.name] = joint

    root = _tree_root(links, joints, source)
    check_tree(root, joints, source)
    return URDFInfo(
        name=name,
        xml=xml,
        source=source,
        links=tuple(links),
        joints=joints,
        root=root,
        geometry=geometry,
    )


def _parse_links(
    root_el: ET.Element, source: str
) -> tuple[list[str], dict[str, tuple[Geometry, ...]]]:
    """Every link name, in order, and the shapes of the links that have any."""
    links: list[str] = []
    geometry: dict[str, tuple[Geometry, ...]] = {}
    elements, seen = root_el.findall("link"), set()
    check_links(max(len(elements), len(root_el.findall("joint")) + 1), source)
    for el in elements:
        link = el.get("name")
        if not link:
            raise InvalidURDF(f"{source}: a <link> has no name")
        if link in seen:
            raise InvalidURDF(f"{source}: link {link!r} is defined twice")
        links.append(link)
        seen.add(link)
        check_inertial(el, f"{source}: link {link!r}")
        shapes = _link_geometry(el, f"{source}: link {link!r}")
        if shapes:
            geometry[link] = shapes
    if not links:
        raise InvalidURDF(f"{source}: the robot has no <link>")

    return links, geometry


def _tree_root(links: list[str], joints: dict[str, JointInfo], source: str) -> str:
    """The one root link of the tree the joints make, or a named error (loop, several roots)."""
    parent_of: dict[str, str] = {}
    for joint in joints.values():
        if joint.child in parent_of:
            raise InvalidURDF(
                f"{source}: link {joint.child!r} is the child of two joints "
                f"({parent_of[joint.child]!r} and {joint.name!r})"
            )
        parent_of[joint.child] = joint.name
    roots = [link for link in links if link not in parent_of]
    if not roots:
        raise InvalidURDF(f"{source}: the joints form a loop (no root link)")
    if len(roots) > 1:
        raise InvalidURDF(
            f"{source}: the robot has {len(roots)} root links ({', '.join(roots)}); "
            "a URDF must be one tree"
        )
    # With one root and one parent per link, a loop would leave some link unreachable.
    children: dict[str, list[str]] = {}
    for joint in joints.values():
        children.setdefault(joint.parent, []).append(joint.child)
    seen, stack = set(), [roots[0]]
    while stack:
        link = stack.pop()
        seen.add(link)
        stack.extend(c for c in children.get(link, []) if c not in seen)
    if len(seen) != len(links):
        loop = sorted(set(links) - seen)
        raise InvalidURDF(f"{source}: links {', '.join(loop)} form a loop, apart from the tree")

    return roots[0]


def _floats(text: str | None, count: int, where: str, default: tuple[float, ...]) -> tuple:
    if text is None:
        return default
    parts = text.split()  # the messages never quote the text: it is the file's
    if len(parts) != count:
        raise InvalidURDF(f"{where}: expected {count} numbers, got {len(parts)}")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise InvalidURDF(f"{where}: not a number") from None
    if not all(math.isfinite(v) for v in values):
        raise InvalidURDF(f"{where}: non-finite number")
    return values


def _float_attr(el: ET.Element, attr: str, where: str, default: float) -> float:
    text = el.get(attr)
    if text is None:
        return default
    return _floats(text, 1, f"{where} {attr}", (default,))[0]


def _parse_joint(el: ET.Element, source: str) -> JointInfo:
    name = el.get("name")
    if not name:
        raise InvalidURDF(f"{source}: a <joint> has no name")
    where = f"{source}: joint {name!r}"
    jtype = el.get("type")
    if jtype not in JOINT_TYPES:
        raise InvalidURDF(f"{where}: type {jtype!r} is not one of {', '.join(sorted(JOINT_TYPES))}")
    parent_el, child_el = el.find("parent"), el.find("child")
    if parent_el is None or not parent_el.get("link"):
        raise InvalidURDF(f"{where}: missing <parent link=...>")
    if child_el is None or not child_el.get("link"):
        raise InvalidURDF(f"{where}: missing <child link=...>")
    origin = el.find("origin")
    xyz = _floats(
        None if origin is None else origin.get("xyz"), 3, f"{where} origin xyz", (0.0,) * 3
    )
    rpy = _floats(
        None if origin is None else origin.get("rpy"), 3, f"{where} origin rpy", (0.0,) * 3
    )
    axis_el = el.find("axis")
    axis = _floats(
        None if axis_el is None else axis_el.get("xyz"), 3, f"{where} axis xyz", (1.0, 0.0, 0.0)
    )
    norm = math.sqrt(sum(a * a for a in axis))
    if jtype in MOVABLE_TYPES and norm < 1e-9:
        raise InvalidURDF(f"{where}: axis xyz is zero")
    if norm > 0:
        axis = tuple(a / norm for a in axis)
    lower, upper, velocity = -math.inf, math.inf, math.inf
    limit = el.find("limit")
    if jtype in ("revolute", "prismatic"):
        if limit is None:
            raise InvalidURDF(f"{where}: a {jtype} joint needs a <limit>")
        lower = _float_attr(limit, "lower", f"{where} limit", 0.0)
        upper = _float_attr(limit, "upper", f"{where} limit", 0.0)
        if lower > upper:
            raise InvalidURDF(f"{where}: limit lower {lower} is above upper {upper}")
    if limit is not None:
        velocity = _float_attr(limit, "velocity", f"{where} limit", math.inf)
        if velocity < 0:
            raise InvalidURDF(f"{where}: limit velocity {velocity} is negative")
        if velocity == 0:
            velocity = math.inf
        effort = _float_attr(limit, "effort", f"{where} limit", 0.0)
        if effort < 0:
            raise InvalidURDF(f"{where}: limit effort {effort} is negative")
    mimic_el = el.find("mimic")
    return JointInfo(
        name=name,
        type=jtype,
        parent=parent_el.get("link", ""),
        child=child_el.get("link", ""),
        xyz=xyz,
        rpy=rpy,
        axis=axis,
        lower=lower,
        upper=upper,
        velocity=velocity,
        mimic=mimic_el.get("joint") if mimic_el is not None else None,
    )


#: Size attributes of each primitive shape: (attribute, how many numbers).
_SHAPES = {"box": ("size", 3), "cylinder": ("radius", 1), "sphere": ("radius", 1)}


def _link_geometry(link_el: ET.Element, where: str) -> tuple[Geometry, ...]:
    """The link's collision shapes, then its visual ones (unknown shape elements skipped)."""
    shapes = []
    for tag in ("collision", "visual"):
        for owner in link_el.findall(tag):
            shape = owner.find("geometry/*")
            if shape is None:
                continue
            at = f"{where} {tag} {shape.tag}"
            origin = owner.find("origin")
            xyz = _floats(None if origin is None else origin.get("xyz"), 3, f"{at} xyz", (0.0,) * 3)
            rpy = _floats(None if origin is None else origin.get("rpy"), 3, f"{at} rpy", (0.0,) * 3)
            filename = ""
            if shape.tag in _SHAPES:
                attr, count = _SHAPES[shape.tag]
                size = _floats(shape.get(attr), count, f"{at} {attr}", (math.nan,) * count)
                if shape.tag == "cylinder":
                    size += (_float_attr(shape, "length", at, math.nan),)
            elif shape.tag == "mesh":
                size = _floats(shape.get("scale"), 3, f"{at} scale", (1.0,) * 3)
                filename = shape.get("filename") or ""
            else:
                continue
            shapes.append(Geometry(tag, shape.tag, size, filename, xyz, rpy))
    return tuple(shapes)
