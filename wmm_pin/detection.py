"""What the library reads off a URDF to make it a WMM: wheels, base frame, end effector, arm.

:func:`detect` reads everything it can and records, for each value, where it came from
(:class:`Finding`) or why it could not be read and which option supplies it
(:class:`Missing`): :class:`~wmm_pin.robot.WMM` raises the first missing item's error,
``wmm inspect`` prints them all. Names the caller gives that the URDF does not have raise at
once. The rules:

- Wheels: :mod:`wmm_pin.wheels` (which joints, sides, shared axle lines, the axle centre).
- Radius: :mod:`wmm_pin.wheel_radius` (primitive, mesh, axle height above the lowest contact).
- Half track: half the distance between the sides, times ``track_multiplier``.
- Wheel speed limit: the wheel joints' ``<limit velocity>``; a wheel without one gets
  :data:`DEFAULT_RIM_SPEED` at the rim (the figures name the limit they were measured against).
- Base frame: on the ground under the axle centre, x forward; the URDF's root link hangs from it
  at a fixed offset (:attr:`Detection.base_origin`).
- End effector: :mod:`wmm_pin.end_effector` (the leaf below the most movable joints, or the
  makers' end-effector link between tied leaves).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from wmm_pin.base import DiffDriveBase
from wmm_pin.end_effector import choose_ee_frame, frame_id, ranked_leaves
from wmm_pin.errors import (
    FrameNotFound,
    InvalidParameter,
    InvalidURDF,
    NoWheelsFound,
    WheelRadiusUnknown,
    WheelsOffAxle,
    WmmError,
    pass_option,
)
from wmm_pin.geometry import require_positive
from wmm_pin.urdf_io import URDFInfo
from wmm_pin.wheel_radius import wheel_radius
from wmm_pin.wheels import WheelLayout, wheel_candidates, wheel_layout, wheel_names

#: Wheel rim speed [m/s] behind the speed limit of wheels whose joints have no velocity limit.
DEFAULT_RIM_SPEED = 0.5


@dataclass(frozen=True)
class RobotOptions:
    """The options of :meth:`~wmm_pin.robot.WMM.from_urdf`; the flags and ``[robot]`` keys.

    Attributes:
        ee_frame: End-effector frame (``None``: detected).
        wheel_joints: (left, right) wheel joints, in either order.
        left_wheels: Every driven wheel joint of the left side (with ``right_wheels``).
        right_wheels: Every driven wheel joint of the right side.
        wheel_radius: Wheel radius [m] (``None``: read off the geometry).
        half_track: Half the distance between the sides [m] (``None``: from the wheel joints).
        max_wheel_speed: Wheel speed limit [rad/s] (``None``: the joints' limit or default).
        track_multiplier: Effective over geometric track (skid steer turns as if its track
            were wider; ROS ``diff_drive_controller``'s ``wheel_separation_multiplier``); it
            multiplies ``half_track`` too when that is given.
        locked: Joint positions to hold [rad or m].
    """

    ee_frame: str | None = None
    wheel_joints: Sequence[str] | None = None
    left_wheels: Sequence[str] | None = None
    right_wheels: Sequence[str] | None = None
    wheel_radius: float | None = None
    half_track: float | None = None
    max_wheel_speed: float | None = None
    track_multiplier: float = 1.0
    locked: Mapping[str, float] | None = None

    def __post_init__(self) -> None:
        """Check the numbers given (positive, finite; ``max_wheel_speed`` may be ``inf``)."""
        for name in ("wheel_radius", "half_track", "max_wheel_speed"):
            value = getattr(self, name)
            if value is not None:
                require_positive(value, name, allow_inf=name == "max_wheel_speed")
        require_positive(self.track_multiplier, "track_multiplier")


@dataclass(frozen=True)
class Finding:
    """A value read off the URDF (or given), and where it came from.

    Attributes:
        value: The value.
        source: Where it came from, in words (``"given"`` for an option).
    """

    value: Any
    source: str


@dataclass(frozen=True)
class Missing:
    """What keeps a URDF from loading as a WMM.

    Attributes:
        option: The option that supplies it (``None`` when none can).
        error: The error loading raises; its message says what to pass.
    """

    option: str | None
    error: WmmError


@dataclass(frozen=True)
class Detection:
    """Everything :func:`detect` read off a URDF (``None`` where it could not).

    Attributes:
        wheel_candidates: The joints the wheel rule finds.
        ee_candidates: Leaf links (wheels excluded) with the number of movable joints above
            each, most first.
        layout: The driven wheels and the axle.
        ee_frame: The end-effector frame.
        arm_joints: Joints between the base and the end effector, base side first.
        locked: Every other movable joint but the wheels, with the value it is held at.
        wheel_radius: [m].
        half_track: Effective half track [m] (``track_multiplier`` applied).
        max_wheel_speed: [rad/s].
        base_origin: The base frame's origin in the root link frame [m], shape (3,).
        warnings: What was decided with a caveat (averaged radii).
        missing: What could not be read, with the option that supplies it.
    """

    wheel_candidates: tuple[str, ...]
    ee_candidates: tuple[tuple[str, int], ...]
    layout: WheelLayout | None = None
    ee_frame: Finding | None = None
    arm_joints: tuple[str, ...] = ()
    locked: dict[str, float] = field(default_factory=dict)
    wheel_radius: Finding | None = None
    half_track: Finding | None = None
    max_wheel_speed: Finding | None = None
    base_origin: Finding | None = None
    warnings: tuple[str, ...] = ()
    missing: tuple[Missing, ...] = ()

    def check(self) -> None:
        """Raise the first missing item's error, if any."""
        if self.missing:
            raise self.missing[0].error

    def base(self) -> DiffDriveBase:
        """The base parameters (after :meth:`check`)."""
        assert self.wheel_radius and self.half_track and self.max_wheel_speed
        return DiffDriveBase(
            self.wheel_radius.value, self.half_track.value, self.max_wheel_speed.value
        )


def detect(info: URDFInfo, model: pin.Model, options: RobotOptions) -> Detection:
    """Read the WMM off ``info`` (see the module docstring).

    Args:
        info: The URDF.
        model: Its Pinocchio model on a planar root joint (wheels included).
        options: What the caller gives.

    Raises:
        FrameNotFound: A frame or joint named in ``options`` that the model does not have.
        InvalidParameter: An option out of its domain (a lock value outside its joint's range).
    """
    missing: list[Missing] = []
    found: dict[str, Any] = {"wheel_candidates": tuple(wheel_candidates(info))}
    for joint in info.joints.values():
        if joint.type in ("floating", "planar"):
            missing.append(Missing(None, InvalidURDF(
                f"{info.source}: joint {joint.name!r} is {joint.type}; the base must be the "
                "URDF's root link (wmm-pin adds the planar root joint itself)"
            )))  # fmt: skip
    try:
        names, sides = wheel_names(
            info, options.wheel_joints, options.left_wheels, options.right_wheels
        )
    except NoWheelsFound as exc:
        missing.append(Missing("wheel_joints", exc))
        names, sides = list(found["wheel_candidates"]), None
    wheel_links = {
        link
        for n in {*names, *found["wheel_candidates"]}
        for link in info.subtree(info.joints[n].child)
    }
    found["ee_candidates"] = tuple((leaf, n) for n, leaf in ranked_leaves(info, wheel_links))
    arm: tuple[str, ...] = ()
    try:
        found["ee_frame"] = Finding(*choose_ee_frame(info, model, options.ee_frame, wheel_links))
    except InvalidParameter as exc:
        missing.append(Missing("ee_frame", exc))
    else:
        try:
            support = arm_joints(info, model, found["ee_frame"].value, names)
        except InvalidURDF as exc:
            missing.append(Missing("ee_frame", exc))
        else:
            arm = tuple(j for j in support if j not in (options.locked or {}))
    found["arm_joints"] = arm
    found["locked"] = locked_joints(info, arm, options.locked)
    if names and not any(m.option == "wheel_joints" for m in missing):
        try:
            _read_base(info, model, names, sides, options, found)
        except (WheelsOffAxle, NoWheelsFound) as exc:
            missing.append(Missing("wheel_joints", exc))
        except WheelRadiusUnknown as exc:
            missing.append(Missing("wheel_radius", exc))
        except InvalidParameter as exc:  # a radius of 0 in the file, say
            missing.append(Missing(exc.field, exc))
    return Detection(**found, missing=tuple(missing))


def _read_base(
    info: URDFInfo,
    model: pin.Model,
    names: list[str],
    sides: tuple[tuple[str, ...], tuple[str, ...]] | None,
    options: RobotOptions,
    found: dict[str, Any],
) -> None:
    """Wheel layout, radius, half track, speed limit and base origin, into ``found``."""
    data = model.createData()
    config = reference_configuration(model, found["locked"])
    pin.framesForwardKinematics(model, data, config)
    placements = {}
    for name in names:
        joint = data.oMi[model.getJointId(name)]
        axis = joint.rotation @ np.array(info.joints[name].axis)
        placements[name] = (joint.translation.copy(), axis)
    layout = wheel_layout(info, names, sides, placements)
    found["layout"] = layout
    if options.wheel_radius is not None:
        radius = Finding(options.wheel_radius, "given")
    else:
        moving = set(found["arm_joints"]) | set(names)
        contacts = [
            link for link in info.links if not any(j.name in moving for j in info.chain(link))
        ]

        def placement(link: str) -> tuple[np.ndarray, np.ndarray]:
            frame = data.oMf[frame_id(model, link)]
            return frame.rotation, frame.translation

        value, source, warning = wheel_radius(info, layout.wheels, placement, contacts)
        require_positive(value, "wheel_radius")
        radius = Finding(value, source)
        if warning:
            found["warnings"] = (warning,)
    found["wheel_radius"] = radius
    found["half_track"] = _half_track(layout, options)
    found["max_wheel_speed"] = _speed_limit(info, layout, options, radius.value)
    centre = np.array(layout.centre) + 0.0  # no negative zeros
    centre[2] -= radius.value
    found["base_origin"] = Finding(
        centre, "the axle centre, one wheel radius down (the ground under it)"
    )


def _half_track(layout: WheelLayout, options: RobotOptions) -> Finding:
    if options.half_track is not None:
        value, source = options.half_track, "given"
    else:
        value = require_positive(layout.half_track, "half_track")
        source = "half the distance between the left and right wheel joints"
    if options.track_multiplier != 1.0:
        value *= options.track_multiplier
        source += f", times track_multiplier {options.track_multiplier:g}"
    return Finding(value, source)


def _speed_limit(
    info: URDFInfo, layout: WheelLayout, options: RobotOptions, radius: float
) -> Finding:
    if options.max_wheel_speed is not None:
        return Finding(options.max_wheel_speed, "given")
    limits = [info.joints[w.joint].velocity for w in layout.wheels]
    finite = [v for v in limits if math.isfinite(v)]
    if finite:
        return Finding(min(finite), "the wheel joints' <limit velocity>")
    return Finding(
        DEFAULT_RIM_SPEED / radius,
        f"default: no wheel joint has <limit velocity>, so {DEFAULT_RIM_SPEED:g} m/s at the "
        "rim; " + pass_option("max_wheel_speed"),
    )


def default_lock_value(lower: float, upper: float) -> float:
    """0, or the middle of the range when 0 is outside it."""
    if lower <= 0.0 <= upper:
        return 0.0
    return 0.5 * (lower + upper)


def set_joint(model: pin.Model, config: np.ndarray, name: str, value: float) -> None:
    """Write joint ``name``'s position ``value`` into ``config`` (cos/sin for continuous joints)."""
    joint_id = model.getJointId(name)
    idx, nq = model.idx_qs[joint_id], model.nqs[joint_id]
    if nq == 1:
        config[idx] = value
    else:
        config[idx] = math.cos(value)
        config[idx + 1] = math.sin(value)


def reference_configuration(model: pin.Model, locked: Mapping[str, float]) -> np.ndarray:
    """The neutral configuration with the locked joints at their values."""
    config = pin.neutral(model)
    for name, value in locked.items():
        set_joint(model, config, name, value)
    return config


def arm_joints(info: URDFInfo, model: pin.Model, ee_frame: str, wheels: Sequence[str]) -> tuple:
    """The joints between the base and the end effector, base side first.

    Raises:
        InvalidURDF: The end effector hangs below a wheel, or a wheel below an arm joint.
    """
    ee = model.frames[frame_id(model, ee_frame)]
    support = [model.names[j] for j in model.supports[ee.parentJoint] if j > 1]  # 0, 1: roots
    for wheel in wheels:
        if wheel in support:
            raise InvalidURDF(
                f"{info.source}: end-effector frame {ee_frame!r} hangs below wheel joint {wheel!r}"
            )
        above = {j.name for j in info.chain(info.joints[wheel].child)} - {wheel}
        if above & set(support):
            raise InvalidURDF(
                f"{info.source}: wheel joint {wheel!r} hangs below arm joint "
                f"{sorted(above & set(support))[0]!r} of end effector {ee_frame!r}"
            )
    return tuple(support)


def locked_joints(
    info: URDFInfo, arm: Sequence[str], locked: Mapping[str, float] | None
) -> dict[str, float]:
    """Every movable joint off the arm, with the value it is held at (the wheels included).

    At the value given in ``locked``, else at 0 (or its range's middle when 0 is outside it);
    an arm joint named in ``locked`` leaves the arm (the caller drops it). The wheels are
    locked too: the reduced model has no wheels (the full model keeps them for drawing).

    Raises:
        FrameNotFound: A joint to lock the URDF does not have (or that does not move).
        InvalidParameter: A lock value outside its joint's limits (field ``locked[NAME]``).
    """
    movable = [j for j in info.joints.values() if j.movable]
    locks = dict(locked or {})
    movable_names = [j.name for j in movable]
    for joint_name in locks:
        if joint_name not in movable_names:
            raise FrameNotFound(joint_name, movable_names, what="joint to lock")
    for joint in movable:
        if joint.name not in arm and joint.name not in locks:
            locks[joint.name] = default_lock_value(joint.lower, joint.upper)
    for name, value in locks.items():
        joint = info.joints[name]
        number = float(value)
        if not math.isfinite(number) or not joint.lower - 1e-12 <= number <= joint.upper + 1e-12:
            raise InvalidParameter(
                f"locked[{name!r}]",
                f"{number} is outside the joint's limits [{joint.lower}, {joint.upper}]",
            )
        locks[name] = number
    return locks
