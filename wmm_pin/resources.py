"""The robot descriptions shipped with wmm-pin: where they are, by name."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from wmm_pin.errors import FrameNotFound


def urdf_dir() -> Path:
    """The folder of robot descriptions shipped with wmm-pin (the repository's ``urdf/``).

    In a checkout or an editable install it is the repository's ``urdf/``; a wheel carries the
    same files as the package data ``wmm_pin.urdf``.
    """
    checkout = Path(__file__).resolve().parents[1] / "urdf"
    if (checkout / "paper_wmm.urdf").is_file():
        return checkout
    return Path(str(resources.files("wmm_pin.urdf")))


def urdf_path(name: str) -> Path:
    """Path of a shipped description, by file name (``"paper_wmm.urdf"``) or stem."""
    folder = urdf_dir()
    candidates = [folder / name, folder / f"{name}.urdf"]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    valid = [p.name for p in folder.glob("*.urdf")]
    raise FrameNotFound(name, valid, what="shipped URDF")
