"""What a controller tracks: the two kinds of reference, trajectories and controllers.

A :class:`PostureReference` prescribes the whole robot (base pose and velocities, arm joints);
an :class:`EEReference` prescribes only the end effector. Controllers say which kind they track
and raise :class:`~wmm_pin.errors.WrongReference` for the other.
"""

from __future__ import annotations

import itertools
import operator
from collections.abc import Iterator, Sequence
from typing import NamedTuple, Protocol, overload, runtime_checkable

import numpy as np

from wmm_pin.errors import WrongReference
from wmm_pin.state import Command, State


class PostureReference(NamedTuple):
    """The desired base and arm motion at time ``t`` (the paper's manoeuvre).

    Attributes:
        t: Time [s].
        x: Desired base x [m].
        y: Desired base y [m].
        phi: Desired base heading [rad].
        v: Desired forward speed v_d [m/s].
        v_dot: Its derivative [m/s^2].
        w: Desired yaw rate w_d [rad/s].
        w_dot: Its derivative [rad/s^2].
        q: Desired arm joints, shape (n_arm,) [rad or m].
        qdot: Their desired rates, shape (n_arm,).
        qddot: Their desired accelerations, shape (n_arm,).
    """

    t: float
    x: float
    y: float
    phi: float
    v: float
    v_dot: float
    w: float
    w_dot: float
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray


#: The array columns of :class:`PostureSamples`, in :class:`PostureReference` field order.
POSTURE_FIELDS = PostureReference._fields


class PostureSamples(Sequence[PostureReference]):
    """Posture references at many times, kept as their columns of arrays.

    A sequence of :class:`PostureReference` (what a simulator's loop reads) over arrays keyed by
    :data:`POSTURE_FIELDS` (``t ... w_dot`` of shape (N,), ``q, qdot, qddot`` of shape
    (N, n_arm)), which :attr:`arrays` keeps, so a log is written from them without reading the
    references back one by one. A reference is made when it is read (iterating makes them in
    C, one at a time); the arm rows of each are read-only views of the arrays.
    """

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        """References of the arrays' rows (every array of the same length)."""
        lengths = {arrays[name].shape[0] for name in POSTURE_FIELDS}
        if len(lengths) != 1:
            raise ValueError(f"the columns have different lengths: {sorted(lengths)}")
        for name in ("q", "qdot", "qddot"):
            arrays[name].flags.writeable = False
        #: The columns, keyed by :data:`POSTURE_FIELDS`.
        self.arrays = arrays
        self._length = lengths.pop()
        self._columns: list[list[float]] | None = None  # the scalar columns as floats

    def __len__(self) -> int:
        """How many references."""
        return self._length

    def _rows(self, start: int, stop: int) -> Iterator[PostureReference]:
        """References ``start`` .. ``stop - 1``, made in C (no Python frame per row)."""
        if self._columns is None:
            self._columns = [self.arrays[name].tolist() for name in POSTURE_FIELDS[:8]]
        arrays = self.arrays
        window = slice(start, stop)
        rows = zip(
            *(column[window] for column in self._columns),
            arrays["q"][window], arrays["qdot"][window], arrays["qddot"][window],
            strict=True,
        )  # fmt: skip
        return map(tuple.__new__, itertools.repeat(PostureReference), rows)

    def __iter__(self) -> Iterator[PostureReference]:
        """Every reference, in order."""
        return self._rows(0, self._length)

    @overload
    def __getitem__(self, index: int) -> PostureReference: ...

    @overload
    def __getitem__(self, index: slice) -> list[PostureReference]: ...

    def __getitem__(self, index: int | slice) -> PostureReference | list[PostureReference]:
        """Reference ``index`` (negative counts from the end), or a list of a slice's."""
        if isinstance(index, slice):
            return [self[k] for k in range(*index.indices(self._length))]
        k = operator.index(index)
        if k < 0:
            k += self._length
        if not 0 <= k < self._length:
            raise IndexError(f"reference {index} of {self._length}")
        a = self.arrays
        fields = [a[name].item(k) for name in POSTURE_FIELDS[:8]]
        fields += (a["q"][k], a["qdot"][k], a["qddot"][k])
        return tuple.__new__(PostureReference, fields)


class EEReference(NamedTuple):
    """The desired end-effector motion at time ``t`` (world frame).

    Attributes:
        t: Time [s].
        position: Desired position, shape (3,) [m].
        velocity: Its velocity, shape (3,) [m/s].
        acceleration: Its acceleration, shape (3,) [m/s^2].
        rotation: Desired orientation ``ee_to_world``, shape (3, 3), or ``None`` (position only).
        angular_velocity: Its angular velocity, shape (3,) [rad/s], or ``None``.
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    rotation: np.ndarray | None = None
    angular_velocity: np.ndarray | None = None


#: Either kind of reference.
Reference = PostureReference | EEReference


def require_posture(reference: object, who: str) -> PostureReference:
    """``reference`` if it is a :class:`PostureReference`, else a :class:`WrongReference`.

    Args:
        reference: What the controller was given.
        who: The controller's name, for the message.
    """
    if isinstance(reference, PostureReference):
        return reference
    raise WrongReference(
        "reference",
        f"{who} tracks a PostureReference (base pose x, y, phi, v, w and arm joints q); "
        f"got {_kind(reference)}",
    )


def require_ee(reference: object, who: str) -> EEReference:
    """``reference`` if it is an :class:`EEReference`, else a :class:`WrongReference`."""
    if isinstance(reference, EEReference):
        return reference
    raise WrongReference(
        "reference",
        f"{who} tracks an EEReference (end-effector position, velocity, acceleration); "
        f"got {_kind(reference)}",
    )


def _kind(reference: object) -> str:
    return f"a {type(reference).__name__}"


@runtime_checkable
class Trajectory(Protocol):
    """Anything that gives a reference at a time.

    Attributes:
        duration: Length of the motion [s]; after it, the reference rests at its end.
    """

    duration: float

    def at(self, t: float) -> Reference:
        """The reference at time ``t`` [s] (clamped to [0, duration])."""
        ...

    def sample(self, times: Sequence[float] | np.ndarray) -> Sequence[Reference]:
        """References at many times (a simulator calls this once, before its loop)."""
        ...


@runtime_checkable
class Controller(Protocol):
    """A tracking law: the simulator runs any object with these members.

    Attributes:
        period: The control period it was designed for [s]; the simulator calls it every
            ``period`` and holds its command in between.
        diagnostic_names: Names of :attr:`diagnostics`.
        diagnostics: Floats the simulator logs after each command (sliding variables).
    """

    period: float
    diagnostic_names: tuple[str, ...]
    diagnostics: tuple[float, ...]

    def reset(self, state: State, reference: Reference) -> None:
        """Start (or restart) from ``state`` at rest, tracking ``reference``."""
        ...

    def command(self, t: float, state: State, reference: Reference) -> Command:
        """The inputs to hold over the next control period."""
        ...
