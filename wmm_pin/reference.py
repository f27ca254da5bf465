"""The desired motion sampled at one instant, and the protocols of trajectories and controllers."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from wmm_pin.state import Command, State


class Reference(NamedTuple):
    """The desired motion at time ``t``.

    Base and arm fields are ``None`` for references that prescribe only the end effector
    (task-space paths); end-effector fields are ``None`` where a planner does not give them.

    Attributes:
        t: Time [s].
        x: Desired base x [m].
        y: Desired base y [m].
        phi: Desired base heading [rad].
        v: Desired forward speed v_d [m/s].
        v_dot: Its derivative [m/s^2].
        w: Desired yaw rate w_d [rad/s].
        w_dot: Its derivative [rad/s^2].
        q: Desired arm joints, shape (n_arm,).
        qd: Their velocities, shape (n_arm,).
        qdd: Their accelerations, shape (n_arm,).
        ee: Desired end-effector position, shape (3,) [m].
        ee_vel: Its velocity, shape (3,) [m/s].
        ee_acc: Its acceleration, shape (3,) [m/s^2].
        ee_rot: Desired end-effector orientation ``ee_to_world``, shape (3, 3), or ``None``.
        ee_omega: Its angular velocity in the world frame, shape (3,) [rad/s], or ``None``.
    """

    t: float
    x: float | None = None
    y: float | None = None
    phi: float | None = None
    v: float | None = None
    v_dot: float | None = None
    w: float | None = None
    w_dot: float | None = None
    q: np.ndarray | None = None
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    ee: np.ndarray | None = None
    ee_vel: np.ndarray | None = None
    ee_acc: np.ndarray | None = None
    ee_rot: np.ndarray | None = None
    ee_omega: np.ndarray | None = None


@runtime_checkable
class Trajectory(Protocol):
    """Anything that gives a :class:`Reference` at a time.

    Attributes:
        duration: Length of the motion [s]; after it, the reference rests at its end.
    """

    duration: float

    def at(self, t: float) -> Reference:
        """The reference at time ``t`` [s] (clamped to [0, duration])."""
        ...

    def sample(self, times: Sequence[float] | np.ndarray) -> list[Reference]:
        """References at many times (a simulator calls this once, before its loop)."""
        ...


@runtime_checkable
class Controller(Protocol):
    """A tracking law: the simulator runs any object with these two methods.

    A controller may also expose ``diagnostic_names`` (a tuple of str) and ``diagnostics``
    (a sequence of that many floats, replaced by each :meth:`command`), which the simulator logs;
    the sliding-mode trackers log their sliding variables this way.
    """

    def reset(self, state: State, reference: Reference) -> None:
        """Start (or restart) from ``state`` at rest, tracking ``reference``."""
        ...

    def command(self, t: float, state: State, reference: Reference) -> Command:
        """The inputs to hold over the next control period."""
        ...
