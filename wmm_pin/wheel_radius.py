"""The wheel radius read off a URDF's geometry, and where it came from.

For each wheel, the first of these that gives a value:

1. a primitive shape of the wheel link, collision before visual: a cylinder about the wheel
   axis or a sphere (its radius plus its centre's distance from the axis);
2. a mesh of the wheel link, collision before visual, when the file can be read: its extent
   about the wheel axis (the largest distance of a vertex from the axis), loaded with coal
   (Pinocchio's own mesh loader). Only files :func:`wmm_pin.meshes.mesh_file` lets through
   are opened (the URDF's folder and the package roots);
3. the axle height above the lowest contact: the lowest point of the primitive collision
   shapes of the links that are neither wheels nor arm (casters, the chassis), else the root
   link's origin, taken to lie on the ground (REP 105's ``base_footprint``).

Radii that differ by less than :data:`RADIUS_SPREAD` (Kobuki's 35.2 and 35.0 mm) are
averaged with a warning; more is :class:`~wmm_pin.errors.WheelRadiusUnknown`, as is a base
where no rule gives a value.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from wmm_pin.errors import InvalidParameter, MeshRefused, WheelRadiusUnknown, pass_option
from wmm_pin.meshes import mesh_file
from wmm_pin.urdf_io import Geometry, URDFInfo
from wmm_pin.wheels import Wheel

logger = logging.getLogger(__name__)

#: Largest relative spread (max - min) / max of radii that are averaged rather than refused.
RADIUS_SPREAD = 0.02
#: A link placement in the root link frame: (rotation (3, 3), translation (3,)).
Placement = tuple[np.ndarray, np.ndarray]


def wheel_radius(
    info: URDFInfo,
    wheels: Sequence[Wheel],
    placement: Callable[[str], Placement],
    contact_links: Sequence[str],
) -> tuple[float, str, str | None]:
    """The wheels' radius, from their geometry or the lowest contact (module docstring).

    Args:
        info: The URDF.
        wheels: The driven wheels.
        placement: A link's placement in the root link frame.
        contact_links: Links that may touch the ground besides the wheels.

    Returns:
        (radius [m], where it came from, a warning when radii were averaged, else ``None``).

    Raises:
        WheelRadiusUnknown: No rule gives a radius, or the radii differ by more than
            :data:`RADIUS_SPREAD`.
    """
    found: list[tuple[float, str]] = []
    ground: tuple[float, str] | None = None
    for wheel in wheels:
        joint = info.joints[wheel.joint]
        value = shape_radius(info, joint.child, np.array(joint.axis))
        if value is None:
            if ground is None:
                ground = lowest_contact(info, placement, contact_links)
            height = wheel.position[2] - ground[0]
            if height <= 0.0:
                raise WheelRadiusUnknown(
                    f"{info.source}: wheel link {joint.child!r} has no shape to read its radius "
                    f"from, and its axle is not above {ground[1]}; " + pass_option("wheel_radius")
                )
            value = (height, f"the axle height above {ground[1]}")
        found.append(value)
    radii = [r for r, _ in found]
    sources = sorted({s for _, s in found})
    source = sources[0] if len(sources) == 1 else "; ".join(sources)
    low, high = min(radii), max(radii)
    if high - low <= 1e-9 * high:
        return radii[0], source, None
    listed = ", ".join(f"{w.joint} {r:.6g} m" for w, r in zip(wheels, radii, strict=True))
    if high - low > RADIUS_SPREAD * high:
        raise WheelRadiusUnknown(
            f"{info.source}: the wheel radii differ by more than {RADIUS_SPREAD:.0%} "
            f"({listed}); " + pass_option("wheel_radius")
        )
    mean = float(np.mean(radii))
    warning = f"wheel radii differ ({listed}): their mean {mean:.6g} m is used"
    logger.warning("%s: %s", info.source, warning)
    return mean, f"the mean of {source}", warning


def shape_radius(info: URDFInfo, link: str, axis: np.ndarray) -> tuple[float, str] | None:
    """A wheel link's extent about its joint axis from its primitives, else its meshes."""
    shapes = info.geometry.get(link, ())
    for shape in shapes:
        value = _primitive_extent(shape, axis)
        if value is not None:
            return value, f"the {shape.tag} {shape.kind} of each wheel link"
    for shape in shapes:
        if shape.kind == "mesh":
            value = _mesh_extent(info, shape, axis)
            if value is not None:
                return value, f"the {shape.tag} mesh extent about the axis of each wheel link"
    return None


def lowest_contact(
    info: URDFInfo, placement: Callable[[str], Placement], links: Sequence[str]
) -> tuple[float, str]:
    """Height [m] of the lowest point of the links' primitive collision shapes, and what it is.

    The root link's origin (height 0) when none of the links has a primitive collision shape.
    """
    best: tuple[float, str] | None = None
    for link in links:
        for shape in info.geometry.get(link, ()):
            if shape.tag != "collision" or shape.kind not in ("box", "cylinder", "sphere"):
                continue
            rotation, translation = placement(link)
            local = pin.rpy.rpyToMatrix(*shape.rpy)
            world = rotation @ local
            centre = translation + rotation @ np.array(shape.xyz)
            low = float(centre[2] - _half_height(shape, world))
            if best is None or low < best[0]:
                best = (low, f"the bottom of the collision {shape.kind} of {link!r}")
    if best is None:
        return 0.0, f"the origin of the root link {info.root!r} (taken to lie on the ground)"
    return best


def _half_height(shape: Geometry, rotation: np.ndarray) -> float:
    """How far a primitive reaches below its centre, given its orientation."""
    if shape.kind == "sphere":
        return shape.size[0]
    if shape.kind == "box":
        return float(0.5 * np.abs(rotation[2]) @ np.array(shape.size))
    radius, length = shape.size
    tilt = abs(float(rotation[2, 2]))
    return 0.5 * length * tilt + radius * float(np.sqrt(max(0.0, 1.0 - tilt * tilt)))


def _distance_from_axis(points: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Distance [m] of each point (rows) from the line through the origin along ``axis``."""
    along = points @ axis
    return np.sqrt(np.maximum(0.0, np.einsum("ij,ij->i", points, points) - along * along))


def _primitive_extent(shape: Geometry, axis: np.ndarray) -> float | None:
    centre = np.array([shape.xyz])
    if shape.kind == "sphere":
        radius = shape.size[0]
    elif shape.kind == "cylinder":
        cylinder_axis = pin.rpy.rpyToMatrix(*shape.rpy)[:, 2]
        if abs(float(cylinder_axis @ axis)) < 0.99:
            return None  # a cylinder across the wheel axis says nothing about the radius
        radius = shape.size[0]
    else:
        return None
    if not radius > 0.0 or not np.isfinite(radius):
        raise InvalidParameter(
            "wheel_radius",
            f"the {shape.tag} {shape.kind} of a wheel link has radius {radius:g}; "
            + pass_option("wheel_radius"),
        )
    return float(radius + _distance_from_axis(centre, axis)[0])


def _mesh_extent(info: URDFInfo, shape: Geometry, axis: np.ndarray) -> float | None:
    path = readable_mesh(shape.filename, info)
    if path is None:
        return None
    try:
        import coal

        mesh = coal.MeshLoader().load(str(path), np.array(shape.size, dtype=float))
        vertices = np.asarray(mesh.vertices(), dtype=float).reshape(-1, 3)
    except Exception as exc:  # coal raises plain exceptions for unreadable files
        logger.warning("mesh %s could not be read for a wheel radius: %s", path.name, exc)
        return None
    if vertices.shape[0] == 0 or not np.all(np.isfinite(vertices)):
        return None
    points = np.array(shape.xyz) + vertices @ pin.rpy.rpyToMatrix(*shape.rpy).T
    return float(_distance_from_axis(points, axis).max())


def readable_mesh(uri: str, info: URDFInfo) -> Path | None:
    """The mesh file ``uri`` names, if :func:`wmm_pin.meshes.mesh_file` lets it be read.

    A refused file is not opened (a warning says why) and gives no radius.
    """
    if not uri or not info.mesh_folders:
        return None
    try:
        return mesh_file(uri, info.mesh_folders)
    except MeshRefused as exc:
        logger.warning("%s: not read for a wheel radius: %s", info.source, exc)
        return None
