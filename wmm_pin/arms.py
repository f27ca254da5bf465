"""Robots and arms by name or file: example-robot-data, the shipped URDFs, arm defaults.

:func:`resolve_robot` is the one way to name a complete robot (``wmm inspect``, ``track
--robot``, ``team --robot``, ``view --urdf``, the ``[robot] urdf`` key); :func:`resolve_arm` names
an arm to mount and adds what wmm-pin knows about it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from wmm_pin.errors import FrameNotFound, URDFNotFound
from wmm_pin.urdf_io import parse_urdf_string


@dataclass(frozen=True)
class KnownArm:
    """What wmm-pin knows about an example-robot-data arm beyond its URDF.

    Attributes:
        ee_frame: Default end-effector frame.
        ready: A comfortable posture of the arm joints (base side first) [rad], away from joint
            limits and singularities, used as the default initial posture.
    """

    ee_frame: str
    ready: tuple[float, ...] = field(default_factory=tuple)


#: Arms with a default end effector and posture. The Panda posture is the ``default`` group
#: state of its SRDF in example-robot-data; the others were chosen here (the Kinova SRDF's
#: ``arm_up`` posture is outside its URDF joint limits).
KNOWN_ARMS: dict[str, KnownArm] = {
    "panda": KnownArm("panda_hand_tcp", (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)),
    "ur5": KnownArm("tool0", (0.0, -1.2, 1.8, -2.2, -1.570796, 0.0)),
    "ur5_limited": KnownArm("tool0", (0.0, -1.2, 1.8, -2.2, -1.570796, 0.0)),
    "ur10": KnownArm("tool0", (0.0, -1.2, 1.8, -2.2, -1.570796, 0.0)),
    "ur3": KnownArm("tool0", (0.0, -1.2, 1.8, -2.2, -1.570796, 0.0)),
    "kinova": KnownArm("j2s6s200_end_effector", (0.0, 3.5, 1.6, 0.0, 2.6, 0.0)),
    # shipped with wmm-pin: urdf/compact_arm.urdf
    "compact_arm": KnownArm("tool", (0.0, 0.9, -1.7, 0.8, 0.0, 0.0)),
}

#: Link-name fragments that mark an end effector, most telling first (used by
#: :func:`detect_ee_frame`).
EE_NAME_HINTS = ("tcp", "tool", "end_effector", "ee", "hand", "gripper")


@dataclass(frozen=True)
class ArmSource:
    """Where an arm's URDF is.

    Attributes:
        path: The ``.urdf`` file.
        name: The example-robot-data name, or ``None`` for a file given by path.
        known: Defaults for a known arm, else ``None``.
    """

    path: Path
    name: str | None = None
    known: KnownArm | None = None


def example_robot_data_names() -> list[str]:
    """Names of the robots example-robot-data can load, sorted."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(ROBOTS)


def resolve_robot(robot: str | os.PathLike) -> Path:
    """A robot description: a URDF path, a shipped name or an example-robot-data name.

    ``"paper_wmm"`` and ``"paper_wmm.urdf"`` name the shipped ``urdf/paper_wmm.urdf``,
    ``"tiago"`` the example-robot-data file (located on disk without building the robot).

    Raises:
        URDFNotFound: ``robot`` looks like a path (a ``.urdf`` suffix or a separator) and no
            such file exists, or example-robot-data lacks the robot's file.
        FrameNotFound: Neither a file, nor a shipped name, nor an example-robot-data name; the
            message lists the valid names.
    """
    from wmm_pin.resources import urdf_dir

    text = os.fspath(robot)
    path = Path(text).expanduser()
    if os.path.isfile(path):  # False, not OSError, for a name too long
        return path.resolve()
    separated = os.sep in text or "/" in text
    shipped = urdf_dir() / (text if path.suffix == ".urdf" else f"{text}.urdf")
    if not separated and os.path.isfile(shipped):
        return shipped.resolve()
    if separated or path.suffix == ".urdf":
        raise URDFNotFound(f"URDF file not found: {path}")
    found = _example_robot_data_file(text)
    if found is None:
        valid = [p.stem for p in urdf_dir().glob("*.urdf")] + _example_robot_data_robots()
        raise FrameNotFound(text, valid, what="robot")
    return found


def _example_robot_data_robots() -> list[str]:
    from example_robot_data.robots_loader import ROBOTS

    return [n for n, cls in ROBOTS.items() if getattr(cls, "urdf_filename", "")]


def _example_robot_data_file(name: str) -> Path | None:
    """The URDF of an example-robot-data robot, or ``None`` for an unknown name.

    Raises:
        URDFNotFound: example-robot-data knows the name but has no such file installed.
    """
    from example_robot_data.robots_loader import ROBOTS, getModelPath

    loader = ROBOTS.get(name)
    if loader is None or not getattr(loader, "urdf_filename", ""):
        return None
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    try:
        root = getModelPath(sub)
    except OSError:
        raise URDFNotFound(f"example-robot-data has no file {sub} installed") from None
    return Path(root, sub).resolve()


def resolve_arm(arm: str | os.PathLike) -> ArmSource:
    """Find an arm's URDF: a path to a ``.urdf`` file, or an example-robot-data name.

    The example-robot-data file is located on disk without building the robot.

    Raises:
        URDFNotFound: ``arm`` looks like a path (has a ``.urdf`` suffix or a separator) and no
            such file exists.
        FrameNotFound: ``arm`` is not a file and not an example-robot-data name; the message
            lists the valid names.
    """
    from wmm_pin.resources import urdf_dir

    text = os.fspath(arm)
    path = Path(text).expanduser()
    if os.path.isfile(path):
        path = path.resolve()
        shipped = path.parent == urdf_dir().resolve() and path.stem in KNOWN_ARMS
        return ArmSource(path, known=KNOWN_ARMS.get(path.stem) if shipped else None)
    shipped_file = urdf_dir() / f"{text}.urdf"
    if text in KNOWN_ARMS and shipped_file.is_file():
        return ArmSource(shipped_file.resolve(), name=text, known=KNOWN_ARMS[text])
    if path.suffix == ".urdf" or os.sep in text or "/" in text:
        raise URDFNotFound(f"arm URDF file not found: {path}")
    found = _example_robot_data_file(text)
    if found is None:
        valid = _example_robot_data_robots()
        valid += [n for n in KNOWN_ARMS if (urdf_dir() / f"{n}.urdf").is_file()]
        raise FrameNotFound(text, valid, what="example-robot-data robot")
    return ArmSource(found, name=text, known=KNOWN_ARMS.get(text))


def detect_ee_frame(xml: str) -> str | None:
    """The arm's end-effector link guessed from its leaf links' names, or ``None``.

    Among the leaves (links with no child), the first fragment of :data:`EE_NAME_HINTS` that
    exactly one leaf name contains decides (``panda_hand_tcp``, ``tool0``); fingers are
    leaves too, which is why the number of joints above a leaf alone cannot decide.
    """
    info = parse_urdf_string(xml)
    leaves = [leaf for leaf in info.leaves() if leaf != info.root]
    for hint in EE_NAME_HINTS:
        matches = [leaf for leaf in leaves if hint in leaf.lower()]
        if len(matches) == 1:
            return matches[0]
    return None
