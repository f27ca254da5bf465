"""The robot of an experiment's ``[robot]`` table, and where a run starts it.

The table is the same in every kind of file: an arm mounted on a base (``arm``, ``base``,
``mount``, ``ee_frame``, ``locked``), a complete mobile manipulator (``urdf``), or the paper's
robot (``arm = "paper"``), each with the :meth:`~wmm_pin.robot.WMM.from_urdf` overrides
(``wheel_radius``, ``half_track``, ``max_wheel_speed``, ``wheel_joints``) and a ready
``posture``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from wmm_pin.errors import FrameNotFound, InvalidParameter
from wmm_pin.experiments.checks import arm_of
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.robot import WMM
from wmm_pin.state import State

#: ``[robot]`` keys passed to :meth:`WMM.from_urdf` as they are.
OVERRIDES = ("wheel_radius", "half_track", "max_wheel_speed", "wheel_joints")


def build_robot(exp: Experiment) -> WMM:
    """The robot of ``exp``'s ``[robot]`` table (see the module docstring).

    Raises:
        InvalidParameter: A frame, joint or arm name the robot does not have (named by its
            key, the valid names listed), a ready posture that does not fit.
        InvalidURDF: A URDF that is missing or unusable.
    """
    options: dict[str, Any] = {k: exp.get(f"robot.{k}") for k in OVERRIDES}
    options = {k: v for k, v in options.items() if v is not None}
    locked = exp.get("robot.locked") or None
    if locked is not None:
        options["locked"] = locked
    ee_frame = exp.get("robot.ee_frame")
    arm = arm_of(exp)
    try:
        if arm is None:
            robot = WMM.from_urdf(_complete_urdf(exp.get("robot.urdf")), ee_frame, **options)
        elif arm == "paper":
            robot = WMM.paper(**options)
        else:
            robot = WMM.mount(
                arm, base=exp.get("robot.base"), mount=exp.get("robot.mount"), ee_frame=ee_frame,
                **options,
            )  # fmt: skip
    except FrameNotFound as exc:
        raise _named(exc, exp, arm) from None
    posture = exp.get("robot.posture")
    if posture is not None:
        try:
            robot.set_ready(posture)
        except InvalidParameter as exc:
            raise exc.renamed("robot.posture") from None
    return robot


def _complete_urdf(name: str) -> Path:
    """A URDF file, or the file of an example-robot-data robot (``"tiago"``)."""
    path = Path(name)
    if path.is_file() or path.suffix == ".urdf":
        return path
    from wmm_pin.arms import resolve_arm

    return resolve_arm(name).path


def _named(exc: FrameNotFound, exp: Experiment, arm: str | None) -> InvalidParameter:
    """The key whose name the model lacks, with the valid names (never the name itself)."""
    valid = ", ".join(exc.valid)
    if exc.name == exp.get("robot.ee_frame"):
        return InvalidParameter("robot.ee_frame", f"no such frame; valid frames: {valid}")
    if exc.name in (exp.get("robot.locked") or {}):
        return InvalidParameter("robot.locked", f"no such joint; valid joints: {valid}")
    if exc.name in (exp.get("robot.wheel_joints") or ()):
        return InvalidParameter("robot.wheel_joints", f"no such joint; valid joints: {valid}")
    key = "robot.arm" if arm is not None else "robot.urdf"
    return InvalidParameter(key, f"neither a file nor a known robot; valid robots: {valid}")


def start_state(robot: WMM) -> State:
    """Base at the origin, arm in the robot's ready posture.

    A robot with no known ready posture starts with each limited joint mid-range
    (``robot.q_mid``), away from its limits.
    """
    if robot.has_ready_posture:
        return robot.ready_state()
    return State(0.0, 0.0, 0.0, robot.q_mid)
