"""The robot descriptions shipped with wmm-pin: where they are, by name.

The files live in the repository's ``urdf/`` folder; a built distribution carries them as the
package data ``wmm_pin/urdf/`` (``pyproject.toml`` maps one onto the other). They are found through
:mod:`importlib.resources` from the regular package ``wmm_pin``, which works the same in every
install form:

- a wheel installed into ``site-packages``: ``wmm_pin/urdf`` is a folder on disk;
- a zipped install (a wheel or zip on ``sys.path``): ``wmm_pin/urdf`` is a folder inside the zip;
- a source checkout or an editable install: ``wmm_pin`` is the repository's folder and the
  descriptions are its sibling ``urdf/`` (the repository's ``pyproject.toml`` beside them).

Pinocchio and the URDF parsers open real files, so a folder that is not on the file system (inside
a zip) is copied once per process into a private temporary folder, removed when the process exits.
:func:`importlib.resources.as_file` is not used for it: on Python 3.11 it extracts single files
only, under a temporary name, and the descriptions are found by their file names.
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

from wmm_pin.errors import FrameNotFound, URDFNotFound

#: Where a built distribution puts the descriptions, inside the package ``wmm_pin``.
PACKAGE_FOLDER = "urdf"

#: Suffix of a shipped robot description.
SUFFIX = ".urdf"


def shipped_folder() -> Traversable:
    """The shipped descriptions as :mod:`importlib.resources` finds them (maybe inside a zip).

    Raises:
        URDFNotFound: this installation of wmm-pin carries no descriptions (a broken build).
    """
    package = resources.files("wmm_pin")
    installed = package / PACKAGE_FOLDER
    if installed.is_dir():
        return installed
    if isinstance(package, Path):
        source = package.parent
        if (source / "pyproject.toml").is_file() and (source / "urdf").is_dir():
            return source / "urdf"
    raise URDFNotFound(
        f"this installation of wmm-pin has no robot descriptions (wmm_pin/{PACKAGE_FOLDER}): "
        "reinstall it"
    )


@functools.cache
def urdf_dir() -> Path:
    """The folder of the shipped robot descriptions, on the file system.

    In a checkout or an editable install it is the repository's ``urdf/``; in a wheel install
    ``wmm_pin/urdf`` in ``site-packages``; in a zipped install a private temporary copy of it,
    made on the first call and removed at exit.

    Raises:
        URDFNotFound: this installation of wmm-pin carries no descriptions.
    """
    folder = shipped_folder()
    if isinstance(folder, Path):
        return folder
    return _extract(folder)


def shipped_names() -> list[str]:
    """The stems of the shipped descriptions (``"paper_wmm"``, ...), sorted."""
    return sorted(p.stem for p in urdf_dir().glob(f"*{SUFFIX}") if p.is_file())


def urdf_path(name: str) -> Path:
    """Path of a shipped description, by file name (``"paper_wmm.urdf"``) or stem.

    Only the shipped files are found: a name is never taken as a path.

    Raises:
        FrameNotFound: no shipped description has that name; the message lists the valid ones.
    """
    stem = name.removesuffix(SUFFIX)
    valid = shipped_names()
    if stem not in valid:
        raise FrameNotFound(name, [f"{n}{SUFFIX}" for n in valid], what="shipped URDF")
    return urdf_dir() / f"{stem}{SUFFIX}"


def _extract(folder: Traversable) -> Path:
    """Copy a resource folder (files and subfolders) to a new private temporary folder."""
    target = Path(tempfile.mkdtemp(prefix="wmm-pin-urdf-"))
    atexit.register(shutil.rmtree, target, ignore_errors=True)
    _copy_tree(folder, target)
    return target


def _copy_tree(folder: Traversable, target: Path) -> None:
    for entry in folder.iterdir():
        if entry.is_dir():
            (target / entry.name).mkdir()
            _copy_tree(entry, target / entry.name)
        elif entry.is_file():
            (target / entry.name).write_bytes(entry.read_bytes())
