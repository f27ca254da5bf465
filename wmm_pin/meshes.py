"""Mesh files named by a URDF: where on disk they are."""

from __future__ import annotations

import logging
import os
import xml.etree.ElementTree as ET
from pathlib import Path

logger = logging.getLogger(__name__)


def mesh_candidates(uri: str, urdf_file: Path | None) -> list[Path]:
    """Where a mesh ``filename`` of a URDF may be on disk, most likely first.

    ``package://pkg/rest`` is looked up in the ancestors of the URDF's folder (one named ``pkg``,
    or one holding a ``pkg`` folder), then in ``ROS_PACKAGE_PATH``; ``file://`` and relative
    paths are taken relative to the URDF's folder.
    """
    candidates: list[Path] = []
    folder = urdf_file.parent if urdf_file is not None else None
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        roots = list(folder.parents) if folder is not None else []
        if folder is not None:
            roots.insert(0, folder)
        for ancestor in roots:
            if ancestor.name == package:
                candidates.append(ancestor / rest)
            candidates.append(ancestor / package / rest)
        for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
            if entry:
                candidates.append(Path(entry) / package / rest)
    else:
        local = uri[len("file://") :] if uri.startswith("file://") else uri
        local_path = Path(local)
        if local_path.is_absolute():
            candidates.append(local_path)
        elif folder is not None:
            candidates.append(folder / local_path)
    return candidates


def resolve_mesh_uri(uri: str, urdf_file: Path | None) -> str:
    """An absolute path for a mesh ``filename`` of a URDF, when it can be found on disk.

    The first of :func:`mesh_candidates` that is a file; a file that cannot be found is
    returned unchanged (kinematics do not need meshes).
    """
    for candidate in mesh_candidates(uri, urdf_file):
        if candidate.is_file():
            return str(candidate.resolve())
    logger.warning("mesh %s not found on disk; left as it is", uri)
    return uri


def resolve_meshes(root: ET.Element, urdf_file: Path | None) -> None:
    """Rewrite every ``<mesh filename>`` below ``root`` as an absolute path (in place)."""
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename")
        if uri:
            mesh.set("filename", resolve_mesh_uri(uri, urdf_file))


def resolved_xml(xml: str, urdf_file: Path | None) -> str:
    """``xml`` with its mesh file names made absolute (see :func:`resolve_mesh_uri`)."""
    root = ET.fromstring(xml)
    resolve_meshes(root, urdf_file)
    return ET.tostring(root, encoding="unicode")
