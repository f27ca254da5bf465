"""What the library reads off a URDF to make it a WMM: the wheels, the base, the end effector."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wmm_pin.base import DiffDriveBase
from wmm_pin.errors import FrameNotFound, InvalidParameter, InvalidURDF, NoWheelsFound
from wmm_pin.geometry import require_positive
from wmm_pin.urdf_io import URDFInfo

#: Largest offset [m] tolerated between the root link origin and the centre of the wheel axle.
AXLE_CENTRE_TOLERANCE = 1e-3


@dataclass(frozen=True)
class Wheel:
    """One driven wheel as found in the URDF.

    Attributes:
        joint: Its joint name.
        lateral: Offset along the base's y axis [m] (positive for the left wheel).
        sign: +1 if a positive joint rotation drives the base forward, else -1.
    """

    joint: str
    lateral: float
    sign: float


def find_wheels(
    info: URDFInfo, full: pin.Model, wheel_joints: Sequence[str] | None
) -> tuple[Wheel, Wheel]:
    """The (left, right) driven wheels: named, or the two continuous joints called "wheel".

    Raises:
        NoWheelsFound: Not two such joints.
        FrameNotFound: A named wheel joint the URDF does not have (or that does not move).
        InvalidURDF: A wheel turning about another axis than the base's y, wheels not apart,
            or an axle centre away from the root link's origin.
    """
    movable = [j for j in info.joints.values() if j.movable]
    if wheel_joints is None:
        names = [
            j.name
            for j in movable
            if j.type == "continuous"
            and "wheel" in j.name.lower()
            and "caster" not in j.name.lower()
        ]
        if len(names) != 2:
            found = ", ".join(names) if names else "none"
            raise NoWheelsFound(
                f"{info.source}: expected two continuous wheel joints (name containing "
                f"'wheel'), found {found}; pass wheel_joints=(left, right)"
            )
    else:
        names = list(wheel_joints)
        if len(names) != 2 or names[0] == names[1]:
            raise InvalidParameter("wheel_joints", f"expected two distinct names, got {names}")
        movable_names = [j.name for j in movable]
        for name in names:
            if name not in movable_names:
                raise FrameNotFound(name, movable_names, what="wheel joint")
    data = full.createData()
    pin.forwardKinematics(full, data, pin.neutral(full))
    wheels = []
    for name in names:
        joint_id = full.getJointId(name)
        placement = data.oMi[joint_id]
        axis = placement.rotation @ np.array(info.joints[name].axis)
        if abs(axis[1]) < 0.99:
            raise InvalidURDF(
                f"{info.source}: wheel joint {name!r} turns about {np.round(axis, 3)} in the "
                "base frame; a differential-drive wheel turns about the base's y axis"
            )
        wheels.append((name, placement.translation.copy(), float(np.sign(axis[1]))))
    wheels.sort(key=lambda w: -w[1][1])  # left (larger y) first
    (left_name, left_p, left_axis), (right_name, right_p, right_axis) = wheels
    centre = 0.5 * (left_p + right_p)
    if math.hypot(centre[0], centre[1]) > AXLE_CENTRE_TOLERANCE:
        raise InvalidURDF(
            f"{info.source}: the centre of the wheel axle is at ({centre[0]:.4f}, "
            f"{centre[1]:.4f}) m in the root link {info.root!r}; the root link's origin must "
            "lie under it, since a differential-drive base turns about that point"
        )
    if left_p[1] - right_p[1] <= 0.0:
        raise InvalidURDF(f"{info.source}: the two wheel joints are not apart along y")
    return (
        Wheel(left_name, float(left_p[1]), left_axis),
        Wheel(right_name, float(right_p[1]), right_axis),
    )


def base_parameters(
    info: URDFInfo,
    left: Wheel,
    right: Wheel,
    wheel_radius: float | None,
    half_track: float | None,
    max_wheel_speed: float | None,
) -> DiffDriveBase:
    """Wheel radius (the wheels' cylinders), half track and speed limit, unless given.

    Raises:
        NoWheelsFound: A wheel without a cylinder to read its radius from.
        InvalidURDF: Wheels of different radii.
    """
    if wheel_radius is None:
        radii = []
        for wheel in (left, right):
            link = info.joints[wheel.joint].child
            if link not in info.cylinder_radius:
                raise NoWheelsFound(
                    f"{info.source}: wheel link {link!r} has no cylinder geometry to read its "
                    "radius from; pass wheel_radius="
                )
            radii.append(info.cylinder_radius[link])
        if abs(radii[0] - radii[1]) > 1e-9:
            raise InvalidURDF(f"{info.source}: the wheels have different radii {radii}")
        wheel_radius = radii[0]
    require_positive(wheel_radius, "wheel_radius")
    if half_track is None:
        half_track = 0.5 * (left.lateral - right.lateral)
    if max_wheel_speed is None:
        max_wheel_speed = min(info.joints[w.joint].velocity for w in (left, right))
    return DiffDriveBase(wheel_radius, half_track, max_wheel_speed)


def choose_ee_frame(
    info: URDFInfo, full: pin.Model, ee_frame: str | None, wheel_joints: set[str]
) -> str:
    """``ee_frame`` if the model has it, else the one leaf link below the most movable joints.

    Raises:
        FrameNotFound: An unknown frame, or no leaf link to choose.
        InvalidParameter: Several leaf links tie (field ``ee_frame``).
    """
    valid = frame_names(full)
    if ee_frame is not None:
        if ee_frame not in valid:
            raise FrameNotFound(ee_frame, valid, what="end-effector frame")
        return ee_frame
    wheel_links = {info.joints[j].child for j in wheel_joints}
    best: list[tuple[int, str]] = []
    for leaf in info.leaves():
        chain = info.chain(leaf)
        if any(j.name in wheel_joints for j in chain) or leaf in wheel_links:
            continue
        best.append((sum(j.movable for j in chain), leaf))
    best.sort(reverse=True)
    if not best:
        raise FrameNotFound("(none given)", valid, what="end-effector frame")
    if len(best) > 1 and best[1][0] == best[0][0]:
        tied = [leaf for n, leaf in best if n == best[0][0]]
        raise InvalidParameter(
            "ee_frame",
            f"several leaf links could be the end effector ({', '.join(tied)}); name one",
        )
    return best[0][1]


def frame_id(model: pin.Model, name: str) -> int:
    """Id of the frame ``name``: the link's when a link and a joint share the name."""
    if model.existFrame(name, pin.FrameType.BODY):
        return model.getFrameId(name, pin.FrameType.BODY)
    return model.getFrameId(name)


def frame_names(model: pin.Model) -> list[str]:
    """Every frame name but the universe and the planar root joint."""
    return [f.name for f in model.frames if f.name not in ("universe", "root_joint")]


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


def arm_and_locked(
    info: URDFInfo,
    full: pin.Model,
    ee_frame: str,
    wheels: Sequence[Wheel],
    locked: Mapping[str, float] | None,
) -> tuple[tuple[str, ...], dict[str, float]]:
    """The arm joints (those between the base and the end effector) and the locked ones.

    Every movable joint that is neither a wheel nor on the arm is locked: at the value given in
    ``locked``, else at 0 (or its range's middle when 0 is outside it).

    Returns:
        (arm joint names, base side first; locked joint positions by name).

    Raises:
        InvalidURDF: A floating or planar joint, or an end effector below a wheel.
        FrameNotFound: A joint to lock the URDF does not have (or that does not move).
        InvalidParameter: A lock value outside its joint's limits (field ``locked[NAME]``).
    """
    movable = [j for j in info.joints.values() if j.movable]
    for joint in info.joints.values():
        if joint.type in ("floating", "planar"):
            raise InvalidURDF(
                f"{info.source}: joint {joint.name!r} is {joint.type}; the base must be the "
                "URDF's root link (wmm-pin adds the planar root joint itself)"
            )
    locks = dict(locked or {})
    movable_names = [j.name for j in movable]
    for joint_name in locks:
        if joint_name not in movable_names:
            raise FrameNotFound(joint_name, movable_names, what="joint to lock")
    ee = full.frames[frame_id(full, ee_frame)]
    support = [full.names[j] for j in full.supports[ee.parentJoint] if j > 1]  # 0 universe, 1 root
    for wheel in wheels:
        if wheel.joint in support:
            raise InvalidURDF(
                f"{info.source}: end-effector frame {ee_frame!r} hangs below wheel joint "
                f"{wheel.joint!r}"
            )
    arm = tuple(j for j in support if j not in locks)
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
    return arm, locks


def reduced_model(
    info: URDFInfo, full: pin.Model, locked: Mapping[str, float]
) -> tuple[pin.Model, np.ndarray]:
    """The model with the ``locked`` joints held at their values, and the full configuration.

    Returns:
        (the reduced model, the full model's configuration with the locked joints set).

    Raises:
        InvalidURDF: Pinocchio cannot lock them.
    """
    q_ref = pin.neutral(full)
    for name, value in locked.items():
        set_joint(full, q_ref, name, value)
    lock_ids = [full.getJointId(name) for name in locked]
    try:
        model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full.copy()
    except (RuntimeError, ValueError) as exc:
        raise InvalidURDF(
            f"{info.source}: Pinocchio cannot lock {sorted(locked)} ({exc})"
        ) from None
    return model, q_ref
