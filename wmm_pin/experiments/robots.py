"""The robot of an experiment's ``[robot]`` table, and where a run starts it.

The table is the same in every kind of file: an arm mounted on a base (``arm``, ``base``,
``mount``), a complete mobile manipulator (``urdf``: a file, a shipped name or an
example-robot-data name, :func:`~wmm_pin.arms.resolve_robot`), or the paper's robot
(``arm = "paper"``), each with the options of :meth:`~wmm_pin.robot.WMM.from_urdf`
(:data:`~wmm_pin.experiments.schema.ROBOT_OPTIONS`: ``ee_frame``, ``locked``, the wheel keys)
and a ready ``posture``. In a team file the table describes every member; the arms and the
wheel limits are ``team.arm`` and ``team.max_wheel_speed``, one per robot.
"""

from __future__ import annotations

from typing import Any

from wmm_pin.arms import resolve_robot
from wmm_pin.errors import FrameNotFound, InvalidParameter
from wmm_pin.experiments.checks import arm_of
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.experiments.schema import ROBOT_OPTIONS
from wmm_pin.robot import WMM
from wmm_pin.state import State
from wmm_pin.wheels import refuse_wheel_locks

#: ``[robot]`` keys passed to :meth:`WMM.from_urdf` as they are (``ee_frame`` is positional).
OVERRIDES = tuple(k.name for k in ROBOT_OPTIONS if k.name != "ee_frame")


def from_urdf_options(exp: Experiment) -> dict[str, Any]:
    """The ``[robot]`` options given for :meth:`WMM.from_urdf`, by keyword (``ee_frame`` aside)."""
    options: dict[str, Any] = {}
    for name in OVERRIDES:
        if name in exp.schema.section("robot").names and exp.get(f"robot.{name}") is not None:
            options[name] = exp.get(f"robot.{name}")
    return options


def build_robot(exp: Experiment, arm: str | None = None, **extra: Any) -> WMM:
    """The robot of ``exp``'s ``[robot]`` table (see the module docstring).

    Args:
        exp: The experiment.
        arm: The arm to mount (a team member's ``team.arm``); default the table's.
        **extra: More options for :meth:`WMM.from_urdf` (a member's ``max_wheel_speed``).

    Raises:
        InvalidParameter: A frame, joint or arm name the robot does not have (named by its
            key, the valid names listed), a ready posture that does not fit.
        InvalidURDF: A URDF that is missing or unusable.
    """
    options = {**from_urdf_options(exp), **extra}
    ee_frame = exp.get("robot.ee_frame")
    arm = arm_of(exp) if arm is None and not exp.given("robot.urdf") else arm
    try:
        if arm is None:
            urdf = _resolved(exp)
            robot = WMM.from_urdf(urdf, ee_frame, **options)
        elif arm == "paper":
            robot = WMM.paper(**options)
        else:
            robot = WMM.mount(
                arm, base=exp.get("robot.base"), mount=exp.get("robot.mount"), ee_frame=ee_frame,
                **options,
            )  # fmt: skip
    except FrameNotFound as exc:
        raise _named(exc, exp, arm) from None
    except InvalidParameter as exc:
        if exc.field.split("[")[0] in (*OVERRIDES, "ee_frame"):
            raise exc.renamed(f"robot.{exc.field}") from None
        raise
    refuse_wheel_locks(robot.wheels, options.get("locked"), "robot.locked")
    posture = exp.get("robot.posture") if exp.kind != "team" else None
    if posture is not None:
        try:
            robot.set_ready(posture)
        except InvalidParameter as exc:
            raise exc.renamed("robot.posture") from None
    return robot


def _resolved(exp: Experiment) -> Any:
    """The file of ``robot.urdf`` (a path, a shipped or an example-robot-data name)."""
    try:
        return resolve_robot(exp.get("robot.urdf"))
    except FrameNotFound as exc:
        valid = ", ".join(exc.valid)
        raise InvalidParameter(
            "robot.urdf", f"neither a file nor a known robot; valid robots: {valid}"
        ) from None


def _named(exc: FrameNotFound, exp: Experiment, arm: str | None) -> InvalidParameter:
    """The key whose name the model lacks, with the valid names (never the name itself)."""
    valid = ", ".join(exc.valid)
    if exc.name == exp.get("robot.ee_frame"):
        return InvalidParameter("robot.ee_frame", f"no such frame; valid frames: {valid}")
    if exc.name in (exp.get("robot.locked") or {}):
        return InvalidParameter("robot.locked", f"no such joint; valid joints: {valid}")
    for key in ("wheel_joints", "left_wheels", "right_wheels"):
        if exc.name in (exp.get(f"robot.{key}") or ()):
            return InvalidParameter(f"robot.{key}", f"no such joint; valid joints: {valid}")
    key = ("team.arm" if exp.kind == "team" else "robot.arm") if arm is not None else "robot.urdf"
    return InvalidParameter(key, f"neither a file nor a known robot; valid robots: {valid}")


def start_state(robot: WMM) -> State:
    """Base at the origin, arm in the robot's ready posture.

    A robot with no known ready posture starts with each limited joint mid-range
    (``robot.q_mid``), away from its limits.
    """
    if robot.has_ready_posture:
        return robot.ready_state()
    return State(0.0, 0.0, 0.0, robot.q_mid)
