"""Mesh files named by a URDF: where on disk they are, and whether they may be read.

Robot descriptions come from the internet: a URDF (or a ``.dae`` it names) may point at any
file on disk, and whatever a loader reads can end up in a shared HTML page. Every file read on
behalf of a URDF (meshes for the viewer, the HTML export, the wheel radius, collision
geometry, and the textures inside ``.dae`` and ``.obj`` meshes) goes through
:func:`mesh_file`, the one gate. A file may be read only when, symbolic links resolved, it lies
under

- the URDF's own folder (for a mounted robot, the arm's and the base's folders), or
- a package root: the folders given by the caller (``package_dirs=``, ``--package-dir``),
  those in :data:`PACKAGE_ROOTS` (settable), the entries of ``ROS_PACKAGE_PATH`` and
  example-robot-data's ``share`` folder;

and when it is a regular file (no device, fifo or folder) of at most :data:`MAX_MESH_BYTES`
with a known mesh format (not PLY: :data:`REFUSED_FORMATS`). ``package://pkg/rest`` is
``root/pkg/rest`` for a folder ``root`` above (or a package root named ``pkg``), and must stay
inside ``root/pkg``. Anything else is
:class:`~wmm_pin.errors.MeshRefused`, raised before any loader opens the file.
"""

from __future__ import annotations

import functools
import logging
import os
import stat
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path
from urllib.parse import unquote

from wmm_pin.errors import MeshRefused

logger = logging.getLogger(__name__)

#: Largest mesh or texture file read on behalf of a URDF [bytes].
MAX_MESH_BYTES = 64 * 1024 * 1024
#: Mesh formats that may be read (what Pinocchio's viewer and coal load).
MESH_SUFFIXES = (".stl", ".dae", ".obj")
#: Formats refused whatever their place, and why.
REFUSED_FORMATS = {
    ".ply": "PLY meshes are not read: the loader (assimp) hangs, exhausts the memory or crashes "
    "on a PLY file that states more elements than it holds; convert it to STL",
}
#: Package roots every lookup may read from, besides the caller's (settable: a plain list).
PACKAGE_ROOTS: list[str | Path] = []


def package_roots(extra: Iterable[str | Path] = ()) -> list[Path]:
    """The package roots, in order.

    ``extra``, :data:`PACKAGE_ROOTS`, ``ROS_PACKAGE_PATH`` and example-robot-data's ``share``
    folder (when installed).
    """
    roots = [Path(p) for p in extra] + [Path(p) for p in PACKAGE_ROOTS]
    roots += [Path(e) for e in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if e]
    share = _robot_data_share()
    return roots if share is None else [*roots, share]


@functools.lru_cache(maxsize=1)
def _robot_data_share() -> Path | None:
    """example-robot-data's ``share`` folder, or ``None`` (looked up once: a search of disk)."""
    try:
        import example_robot_data

        robots = Path(example_robot_data.getModelPath("panda_description/urdf/panda.urdf"))
        return robots.resolve().parents[1]  # .../share, holding example-robot-data
    except (ImportError, OSError, ValueError, IndexError):  # example-robot-data is optional
        return None


def mesh_candidates(
    uri: str, folders: Sequence[Path], roots: Sequence[Path]
) -> list[tuple[Path, Path]]:
    """Where a mesh ``filename`` may be on disk, with the folder it must stay in.

    Args:
        uri: The ``filename`` of a ``<mesh>``.
        folders: The URDF's folder(s); relative names are taken from the first.
        roots: The package roots.

    Returns:
        ``(candidate, confinement)`` pairs, most likely first.
    """
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        if package in ("", ".", "..") or "\\" in package or not rest:
            return []
        out = []
        for root in [*folders, *roots]:
            out.append((root / package / rest, root / package))
            if root.name == package:
                out.append((root / rest, root))
        return out
    local = unquote(uri[len("file://") :]) if uri.startswith("file://") else uri
    path = Path(local)
    if path.is_absolute():
        return [(path, base) for base in [*folders, *roots]]
    return [(folders[0] / path, folders[0])] if folders else []


def mesh_file(
    uri: str, folders: Sequence[str | Path], package_dirs: Iterable[str | Path] = ()
) -> Path | None:
    """The gate: the file a mesh ``filename`` names, once checked that it may be read.

    Args:
        uri: The ``filename`` of a ``<mesh>`` (``package://``, ``file://``, a path).
        folders: The URDF's folder(s) (none for a URDF given as text).
        package_dirs: Package roots given by the caller (see :func:`package_roots`).

    Returns:
        The resolved absolute path, or ``None`` when no candidate exists.

    Raises:
        MeshRefused: The file exists outside the allowed folders, is not a regular file, is
            too large, has an unknown format, or names a texture that is refused.
    """
    folder_paths = [Path(f) for f in folders]
    roots = package_roots(package_dirs)
    found = False
    for candidate, inside in mesh_candidates(uri, folder_paths, roots):
        try:
            if not os.path.lexists(candidate):
                continue
            found = True
            resolved = candidate.resolve()
            if resolved.is_relative_to(inside.resolve()):
                _check_file(resolved, uri, "mesh")
                _check_textures(resolved, uri, [*folder_paths, *roots])
                return resolved
        except (OSError, ValueError, RuntimeError):  # a name too long, a symbolic link loop
            found = True
    if found:
        raise MeshRefused(
            f"mesh {_shown(uri)}: lies outside the URDF's folder and the package roots; "
            "name its package root (package_dirs=, --package-dir)"
        )
    return None


def _shown(name: str) -> str:
    return repr(name if len(name) <= 120 else name[:117] + "...")


def _check_file(path: Path, uri: str, what: str) -> None:
    info = path.stat()
    if not stat.S_ISREG(info.st_mode):
        raise MeshRefused(f"{what} {_shown(uri)}: is not a regular file")
    if info.st_size > MAX_MESH_BYTES:
        raise MeshRefused(
            f"{what} {_shown(uri)}: {info.st_size} bytes, over the {MAX_MESH_BYTES} byte limit"
        )
    refused = REFUSED_FORMATS.get(path.suffix.lower())
    if refused:
        raise MeshRefused(f"{what} {_shown(uri)}: {refused}")
    if what == "mesh" and path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshRefused(
            f"mesh {_shown(uri)}: unknown mesh format; expected one of {', '.join(MESH_SUFFIXES)}"
        )


def _check_textures(mesh: Path, uri: str, allowed: Sequence[Path]) -> None:
    """Refuse a ``.dae`` or ``.obj`` mesh that names a file outside ``allowed``.

    A ``.dae``'s ``<library_images>`` textures are read and embedded by Pinocchio's viewer,
    an ``.obj``'s ``mtllib`` files and their texture maps by its mesh loader.
    """
    suffix = mesh.suffix.lower()
    if suffix == ".dae":
        images = _collada_images(mesh)
        if images is None:
            raise MeshRefused(f"mesh {_shown(uri)}: is not well-formed COLLADA XML")
        names: Sequence[str] = images
    elif suffix == ".obj":
        names = _obj_references(mesh, allowed, uri)
    else:
        return
    for name in names:
        if name:
            _check_reference(mesh.parent, name, uri, allowed)


#: The image names of the ``.dae`` files read so far, by file version (see _collada_images).
_COLLADA_IMAGES: dict[tuple[int, ...], tuple[str, ...] | None] = {}
#: Most file versions kept, and most names a kept entry may hold.
_KEPT_VERSIONS, _KEPT_NAMES = 256, 64


def _collada_images(mesh: Path) -> tuple[str, ...] | None:
    """The image files a ``.dae`` names, or ``None`` when it is not XML.

    Kept per file version, so that a team of sixteen Pandas parses each mesh once: the file is
    opened once, and its version is the open file's device, inode, size and modification and
    change times (a rewrite changes the change time, which no user can set), parsed from that
    same open file.
    """
    with open(mesh, "rb") as file:
        info = os.fstat(file.fileno())
        version = (info.st_dev, info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns)
        if version in _COLLADA_IMAGES:
            return _COLLADA_IMAGES[version]
        try:
            tree = ET.parse(file)
        except ET.ParseError:
            names = None
        else:
            names = tuple(
                (element.text or "").strip()
                for images in tree.iter()
                if _local(images.tag) == "library_images"
                for element in images.iter()
                if "init_from" in _local(element.tag) or _local(element.tag) == "ref"
            )
    if names is None or len(names) <= _KEPT_NAMES:
        if len(_COLLADA_IMAGES) >= _KEPT_VERSIONS:
            _COLLADA_IMAGES.pop(next(iter(_COLLADA_IMAGES)))  # the oldest
        _COLLADA_IMAGES[version] = names
    return names


def _obj_references(mesh: Path, allowed: Sequence[Path], uri: str) -> list[str]:
    names = []
    for line in mesh.read_bytes().decode("utf-8", "replace").splitlines():
        if line.startswith("mtllib"):
            for name in line.split()[1:]:
                library = _check_reference(mesh.parent, name, uri, allowed)
                text = library.read_bytes().decode("utf-8", "replace")
                names += [
                    entry.split()[-1]
                    for entry in text.splitlines()
                    if entry.strip().startswith(("map_", "bump", "disp", "decal", "refl"))
                    and len(entry.split()) > 1
                ]
    return names


def _check_reference(folder: Path, name: str, uri: str, allowed: Sequence[Path]) -> Path:
    """A file a mesh names (texture, material library): inside ``allowed``, regular, small."""
    local = unquote(name[len("file://") :]) if name.startswith("file://") else name
    try:
        path = (folder / local).resolve()
        inside = any(path.is_relative_to(base.resolve()) for base in allowed)
        if inside and path.is_file():
            _check_file(path, uri, "a file named by mesh")
            return path
    except (OSError, ValueError, RuntimeError):
        pass
    raise MeshRefused(
        f"mesh {_shown(uri)}: names a texture or material file that is missing or lies "
        "outside the URDF's folder and the package roots"
    )


def _local(tag: str) -> str:
    return tag.rpartition("}")[2]


def resolve_mesh_uri(
    uri: str, urdf_file: Path | None, package_dirs: Iterable[str | Path] = ()
) -> str:
    """An absolute path for a mesh ``filename`` of a URDF, when it can be found on disk.

    A file that cannot be found, or that :func:`mesh_file` refuses, is returned unchanged with
    a warning (kinematics do not need meshes; a loader given it refuses it again).
    """
    folders = [urdf_file.resolve().parent] if urdf_file is not None else []
    try:
        path = mesh_file(uri, folders, package_dirs)
    except MeshRefused as exc:
        logger.warning("%s; left as it is", exc)
        return uri
    if path is None:
        logger.warning("mesh %s not found on disk; left as it is", _shown(uri))
        return uri
    return str(path)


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


def vetted_xml(
    xml: str, folders: Sequence[str | Path], package_dirs: Iterable[str | Path] = ()
) -> tuple[str, list[str]]:
    """``xml`` with every mesh through :func:`mesh_file`, for a loader to read.

    Every ``<mesh filename>`` becomes the absolute path of a checked file; a ``<visual>`` or
    ``<collision>`` whose mesh cannot be found is removed (its name is returned), so that a
    loader searching on its own never opens anything.

    Returns:
        The XML, and the file names of the meshes not found.

    Raises:
        MeshRefused: A mesh or a texture it names may not be read.
    """
    root = ET.fromstring(xml)
    missing = []
    dirs = list(package_dirs)
    for parent in root.iter():
        for shape in [c for c in parent if c.tag in ("visual", "collision")]:
            for mesh in shape.iter("mesh"):
                uri = mesh.get("filename") or ""
                path = mesh_file(uri, folders, dirs)
                if path is None:
                    missing.append(uri)
                    parent.remove(shape)
                    break
                mesh.set("filename", str(path))
    return ET.tostring(root, encoding="unicode"), missing
