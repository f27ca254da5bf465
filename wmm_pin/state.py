"""Value objects for the robot's state and inputs."""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from wmm_pin.base import DiffDriveBase
from wmm_pin.errors import InvalidState
from wmm_pin.geometry import require_finite


def _frozen_vector(values: npt.ArrayLike, name: str) -> np.ndarray:
    try:
        given = np.asarray(values)
        if given.ndim > 1 or np.iscomplexobj(given) or given.dtype.kind not in "biuf":
            raise TypeError
        array = np.array(given, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise InvalidState(
            name, f"expected a one-dimensional vector of real numbers, got {_kind(values)}"
        ) from None
    if not np.all(np.isfinite(array)):
        raise InvalidState(name, f"must be finite, got {array}")
    array.flags.writeable = False
    return array


def _kind(values: object) -> str:
    shape = getattr(values, "shape", None)
    dtype = getattr(values, "dtype", None)
    if shape is not None:
        return f"an array of shape {shape} and type {dtype}"
    return f"a {type(values).__name__}"


def frozen_floats(size: int) -> Callable[..., np.ndarray]:
    """A function of ``size`` floats that returns them as a new read-only float array.

    For hot loops: packing the floats into bytes and viewing them costs about half of
    ``np.array(values)`` followed by ``flags.writeable = False`` (the view of immutable bytes is
    read-only by construction).
    """
    pack = struct.Struct(f"={size}d").pack
    view = np.frombuffer

    def frozen(*values: float) -> np.ndarray:
        return view(pack(*values))

    return frozen


@dataclass(frozen=True)
class State:
    """The configuration of a WMM: base pose and arm joint positions.

    Attributes:
        x: Base position along world x [m] (centre of the wheel axle).
        y: Base position along world y [m].
        phi: Base heading [rad], as given (not wrapped).
        q: Arm joint positions, shape (n_arm,) [rad or m]; read-only.
    """

    x: float
    y: float
    phi: float
    q: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        """Validate: every number finite."""
        for name in ("x", "y", "phi"):
            object.__setattr__(self, name, require_finite(getattr(self, name), name, InvalidState))
        object.__setattr__(self, "q", _frozen_vector(self.q, "q"))

    @classmethod
    def trusted(cls, x: float, y: float, phi: float, q: np.ndarray) -> State:
        """Build without validation, for hot loops that already hold checked floats.

        ``q`` must be a read-only float array of the robot's arm size; nothing is copied.
        """
        state = object.__new__(cls)
        fields = state.__dict__
        fields["x"], fields["y"], fields["phi"], fields["q"] = x, y, phi, q
        return state

    @property
    def pose(self) -> tuple[float, float, float]:
        """The base pose (x, y, phi)."""
        return (self.x, self.y, self.phi)

    def replace(self, **changes: Any) -> State:
        """A copy with some fields changed (``State.replace(x=1.0)``)."""
        values: dict[str, Any] = {"x": self.x, "y": self.y, "phi": self.phi, "q": self.q}
        values.update(changes)
        return State(**values)

    def __eq__(self, other: object) -> bool:
        """Equal when every field is equal."""
        if not isinstance(other, State):
            return NotImplemented
        return self.pose == other.pose and np.array_equal(self.q, other.q)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Command:
    """The robot's inputs over one control period.

    Attributes:
        v: Base forward speed [m/s].
        w: Base yaw rate [rad/s].
        qdot: Arm joint velocities, shape (n_arm,) [rad/s or m/s]; read-only.
    """

    v: float
    w: float
    qdot: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        """Validate: every number finite."""
        for name in ("v", "w"):
            object.__setattr__(self, name, require_finite(getattr(self, name), name, InvalidState))
        object.__setattr__(self, "qdot", _frozen_vector(self.qdot, "qdot"))

    @classmethod
    def trusted(cls, v: float, w: float, qdot: np.ndarray) -> Command:
        """Build without validation, for controllers that produce checked floats.

        ``qdot`` must be a read-only float array that nobody mutates afterwards.
        """
        command = object.__new__(cls)
        fields = command.__dict__
        fields["v"], fields["w"], fields["qdot"] = v, w, qdot
        return command

    def wheel_speeds(self, base: DiffDriveBase) -> tuple[float, float]:
        """(right, left) wheel speeds [rad/s] that realise (v, w) on ``base`` (eq. 15)."""
        return base.wheel_speeds(self.v, self.w)

    def __eq__(self, other: object) -> bool:
        """Equal when every field is equal."""
        if not isinstance(other, Command):
            return NotImplemented
        return (self.v, self.w) == (other.v, other.w) and np.array_equal(self.qdot, other.qdot)

    __hash__ = None  # type: ignore[assignment]
