"""The checks a robot's collision shapes pass before any distance is computed with them.

A URDF's ``<collision>`` elements become coal shapes (:mod:`wmm_pin.collision_model`); a
hostile or broken file can make them meaningless: a box or cylinder of negative size (coal
takes it and returns wrong distances), a mesh with non-finite vertices, or one scaled beyond
any robot. :func:`collision_shape` refuses those by name, and replaces a mesh by its convex
hull (two orders of magnitude faster for GJK) when it has one: a mesh of fewer than four
points, or of points on one plane, has none and is kept as it is.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import coal
import numpy as np

from wmm_pin.errors import InvalidURDF

logger = logging.getLogger(__name__)

#: Largest coordinate of a collision shape in its link's frame [m].
MAX_SHAPE_EXTENT = 1e6
#: A mesh whose points lie this close to one plane, relative to their spread, has no hull: coal's
#: qhull crashes the process (a segmentation fault) on four or more coplanar points.
FLAT_RATIO = 1e-6
#: The size attributes of coal's primitive shapes (box, sphere, cylinder, capsule, cone).
_SIZES = ("halfSide", "radius", "halfLength")


def collision_shape(shape: coal.CollisionGeometry, name: str) -> coal.CollisionGeometry:
    """``shape`` checked, a mesh as its convex hull when it has one.

    Args:
        shape: A geometry object's shape, as Pinocchio built it from the URDF.
        name: The geometry object's name (its link's name and an index), for the error.

    Raises:
        InvalidURDF: The shape has a negative size, a non-finite or no vertex, or extends
            beyond :data:`MAX_SHAPE_EXTENT`.
    """
    shape.computeLocalAABB()
    box = shape.aabb_local
    low, high = np.asarray(box.min_, dtype=float), np.asarray(box.max_, dtype=float)
    bounds = np.concatenate((low, high))
    sizes = [np.min(getattr(shape, a)) for a in _SIZES if hasattr(shape, a)]  # a primitive's
    if not (np.all(np.isfinite(bounds)) and np.all(low <= high) and min(sizes, default=0) >= 0):
        raise InvalidURDF(
            f"collision shape {name!r}: has a negative size, or no or non-finite vertices"
        )
    if np.abs(bounds).max() > MAX_SHAPE_EXTENT:
        raise InvalidURDF(
            f"collision shape {name!r}: extends beyond {MAX_SHAPE_EXTENT:g} m from its link"
        )
    if not isinstance(shape, coal.BVHModelBase):
        return shape
    if _flat(np.asarray(shape.vertices(), dtype=float)):
        logger.debug("collision mesh %s is flat; its triangles are used", name)
        return shape
    try:
        shape.buildConvexHull(True, "Qt")
    except (ValueError, RuntimeError):  # under four points, or flat: no hull
        logger.debug("collision mesh %s has no convex hull; its triangles are used", name)
        return shape
    return shape.convex


def _flat(points: np.ndarray) -> bool:
    """Whether ``points`` (n, 3) are under four, or on one plane (see :data:`FLAT_RATIO`)."""
    if points.shape[0] < 4:
        return True
    spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
    return bool(spread[2] <= FLAT_RATIO * spread[0])


def loader_failure(exc: Exception) -> str:
    """What went wrong in Pinocchio's or coal's loader, in one line without the file's text.

    Their messages span lines (the C++ source file, the function, assimp's own words, which
    may quote what it read); the mesh that failed is named when the message says which.
    """
    logger.debug("the collision geometry loader: %s", exc)
    match = re.search(r"Could not load resource (\S+)", str(exc))
    if match:
        return f"cannot read the mesh {Path(match.group(1)).name!r}"
    return "run with -v for the loader's message"
