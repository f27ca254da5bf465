"""The driven wheels of a base: which joints, on which side, and where the axle centre is.

A differential drive has one wheel per side on one axle line; a skid-steer base (Husky) has
several per side, every wheel of a side driven alike, and loads as a differential drive whose
track is the geometric one times a multiplier (ROS ``diff_drive_controller``'s
``wheel_separation_multiplier``). Either way every wheel axis must lie along the root link's
y axis, and each left wheel must share its axle line with one right wheel (same x and z):
a diagonal pair, or sides that do not mirror each other, are refused with
:class:`~wmm_pin.errors.WheelsOffAxle`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from wmm_pin.errors import (
    FrameNotFound,
    InvalidParameter,
    NoWheelsFound,
    WheelsOffAxle,
    pass_option,
)
from wmm_pin.urdf_io import URDFInfo

#: Largest distance [m] between the axle lines of two wheels said to share an axle.
AXLE_TOLERANCE = 1e-3
#: Smallest |y component| of a wheel's unit axis in the root link frame.
AXIS_ALIGNMENT = 0.99


@dataclass(frozen=True)
class Wheel:
    """One driven wheel as found in the URDF.

    Attributes:
        joint: Its joint name.
        side: ``"left"`` or ``"right"``.
        position: Its joint origin in the root link frame [m], shape (3,).
        lateral: Offset along the base's y axis from the axle centre [m] (positive on the left).
        sign: +1 if a positive joint rotation drives the base forward, else -1.
    """

    joint: str
    side: str
    position: tuple[float, float, float]
    lateral: float
    sign: float


@dataclass(frozen=True)
class WheelLayout:
    """The wheels of a base and the geometry they give it.

    Attributes:
        wheels: Every driven wheel, the left side first, each side front to back.
        centre: The centre of the axle (the mean of the axle midpoints) in the root link
            frame [m], shape (3,).
        half_track: Half the distance between the left and the right wheels' mean lateral
            positions [m] (the geometric half track, before any multiplier).
    """

    wheels: tuple[Wheel, ...]
    centre: tuple[float, float, float]
    half_track: float

    @property
    def skid_steer(self) -> bool:
        """Whether a side has more than one wheel."""
        return len(self.wheels) > 2

    def side(self, name: str) -> tuple[Wheel, ...]:
        """The wheels of side ``"left"`` or ``"right"``, front to back."""
        return tuple(w for w in self.wheels if w.side == name)


def wheel_candidates(info: URDFInfo) -> list[str]:
    """Continuous joints whose name says "wheel" and not "caster", in document order."""
    return [
        j.name
        for j in info.joints.values()
        if j.type == "continuous" and "wheel" in j.name.lower() and "caster" not in j.name.lower()
    ]


def wheel_names(
    info: URDFInfo,
    wheel_joints: Sequence[str] | None,
    left_wheels: Sequence[str] | None,
    right_wheels: Sequence[str] | None,
) -> tuple[list[str], tuple[tuple[str, ...], tuple[str, ...]] | None]:
    """The driven wheel joints: named, or found by :func:`wheel_candidates`.

    Returns:
        (every wheel joint, (left, right) when the sides were named, else ``None``).

    Raises:
        InvalidParameter: ``wheel_joints`` with ``left_wheels``/``right_wheels``, one side
            without the other, a name twice, or ``wheel_joints`` not two names.
        FrameNotFound: A named joint the URDF does not have (or that does not move).
        NoWheelsFound: No names given and the candidates are neither two nor two per side.
    """
    if (left_wheels is None) != (right_wheels is None):
        missing = "right_wheels" if right_wheels is None else "left_wheels"
        raise InvalidParameter(missing, "give left_wheels and right_wheels together")
    movable = [j.name for j in info.joints.values() if j.movable]
    sides = None
    if left_wheels is not None and right_wheels is not None:
        if wheel_joints is not None:
            raise InvalidParameter("wheel_joints", "not with left_wheels and right_wheels")
        sides = (tuple(left_wheels), tuple(right_wheels))
        names = [*sides[0], *sides[1]]
        if not sides[0] or not sides[1]:
            raise InvalidParameter("left_wheels", "each side needs at least one wheel joint")
    elif wheel_joints is not None:
        names = list(wheel_joints)
        if len(names) != 2:
            raise InvalidParameter("wheel_joints", f"expected two names, got {len(names)}")
    else:
        names = wheel_candidates(info)
        if len(names) != 2 and (len(names) < 4 or len(names) % 2):
            found = ", ".join(names) if names else "none"
            raise NoWheelsFound(
                f"{info.source}: expected two continuous wheel joints (name containing "
                f"'wheel'), or two or more per side, found {found}; "
                + pass_option("wheel_joints", "left_wheels")
                + " with right_wheels"
            )
        return names, None
    if len(set(names)) != len(names):
        raise InvalidParameter("wheel_joints", "a wheel joint is named twice")
    for name in names:
        if name not in movable:
            raise FrameNotFound(name, movable, what="wheel joint")
    return names, sides


def wheel_layout(
    info: URDFInfo,
    names: Sequence[str],
    sides: tuple[tuple[str, ...], tuple[str, ...]] | None,
    placements: Mapping[str, tuple[np.ndarray, np.ndarray]],
) -> WheelLayout:
    """Sides, axle lines and axle centre of the wheels (see the module docstring).

    Args:
        info: The URDF.
        names: The wheel joints.
        sides: (left, right) joint names when the caller named them; otherwise the wheels
            left of the root link's x axis (y > 0) are the left side.
        placements: Each wheel joint's (origin [m], unit axis) in the root link frame.

    Raises:
        WheelsOffAxle: A wheel turning about another axis than y, wheels not apart along y,
            or left and right wheels that do not pair up on shared axle lines.
    """
    hint = pass_option("wheel_joints", "left_wheels") + " with right_wheels"
    for name in names:
        axis = placements[name][1]
        if abs(axis[1]) < AXIS_ALIGNMENT:
            raise WheelsOffAxle(
                f"{info.source}: wheel joint {name!r} turns about {np.round(axis, 3)} in the "
                f"root link {info.root!r}; a differential-drive wheel turns about the base's y "
                f"axis; {hint}"
            )
    y = {name: float(placements[name][0][1]) for name in names}
    if sides is None:
        if len(names) == 2:
            first, second = sorted(names, key=lambda n: -y[n])
            sides = ((first,), (second,))
        else:
            sides = (
                tuple(n for n in names if y[n] > AXLE_TOLERANCE),
                tuple(n for n in names if y[n] < -AXLE_TOLERANCE),
            )
    left, right = (sorted(s, key=lambda n: -float(placements[n][0][0])) for s in sides)
    if (
        len(left) + len(right) != len(names)
        or not left
        or not right
        or min(y[n] for n in left) <= max(y[n] for n in right)
    ):
        raise WheelsOffAxle(f"{info.source}: the wheel joints are not apart along y; {hint}")
    midpoints = [_shared_axle(info, placements, a, b, hint) for a, b in _pairs(left, right, hint)]
    centre = np.mean(midpoints, axis=0)
    half_track = 0.5 * (np.mean([y[n] for n in left]) - np.mean([y[n] for n in right]))
    wheels = tuple(
        Wheel(
            name,
            side,
            tuple(float(v) for v in placements[name][0]),  # type: ignore[arg-type]
            y[name] - float(centre[1]),
            float(np.sign(placements[name][1][1])),
        )
        for side, group in (("left", left), ("right", right))
        for name in group
    )
    return WheelLayout(wheels, tuple(float(v) for v in centre), float(half_track))  # type: ignore[arg-type]


def _pairs(left: list[str], right: list[str], hint: str) -> list[tuple[str, str]]:
    if len(left) != len(right):
        raise WheelsOffAxle(
            f"{len(left)} left and {len(right)} right wheels: each left wheel needs a right "
            f"wheel on its axle line; {hint}"
        )
    return list(zip(left, right, strict=True))


def _shared_axle(
    info: URDFInfo,
    placements: Mapping[str, tuple[np.ndarray, np.ndarray]],
    left: str,
    right: str,
    hint: str,
) -> np.ndarray:
    """The midpoint of two wheels on one axle line, or :class:`WheelsOffAxle`."""
    a, b = placements[left][0], placements[right][0]
    dx, dz = float(b[0] - a[0]), float(b[2] - a[2])
    if max(abs(dx), abs(dz)) > AXLE_TOLERANCE:
        raise WheelsOffAxle(
            f"{info.source}: wheel joints {left!r} and {right!r} do not share an axle: their "
            f"axle lines are {abs(dx):.4f} m apart along x and {abs(dz):.4f} m along z (a "
            f"diagonal pair?); {hint}"
        )
    return 0.5 * (a + b)


def refuse_wheel_locks(
    wheels: Sequence[Wheel], locked: Mapping[str, float] | None, key: str
) -> None:
    """Refuse a lock of one of ``wheels`` asked for by a user (``key``: the option, named).

    The wheels are held in the drawing's model only, so such a lock would change nothing the
    run computes. (:meth:`WMM.from_urdf` itself takes them: a written URDF is loaded back with
    the robot's ``locked``, which lists the wheels.)

    Raises:
        InvalidParameter: Field ``KEY[NAME]``.
    """
    for wheel in wheels:
        if wheel.joint in (locked or {}):
            reason = "is a wheel joint: the base drives it"
            raise InvalidParameter(f"{key}[{wheel.joint!r}]", reason)
