"""The paper's two scenarios (Tables 1 and 2) as data."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from wmm_pin.errors import FrameNotFound
from wmm_pin.reference import PostureReference
from wmm_pin.state import State
from wmm_pin.trajectory import Posture


@dataclass(frozen=True)
class Scenario:
    """A posture-to-posture manoeuvre of the paper.

    Attributes:
        name: Short name.
        start: Initial posture (Table, "initial").
        goal: Final posture (Table, "final").
        initial_error: Error (x_e, y_e, phi_e) of the real base in the desired frame at t = 0
            [m, m, rad]; the reference starts on the table's posture.
        description: What it shows.
    """

    name: str
    start: Posture
    goal: Posture
    initial_error: tuple[float, float, float] = (0.0, 0.0, 0.0)
    description: str = ""


SCENARIOS: dict[str, Scenario] = {
    "1": Scenario(
        name="1",
        start=Posture((0.0, 0.0), 0.0, (math.pi / 4, math.pi / 4)),
        goal=Posture((4.0, 2.0), -math.pi / 4, (-math.pi / 4, -math.pi / 8)),
        description="Table 1: initial to final posture without pose error",
    ),
    "2": Scenario(
        name="2",
        start=Posture((0.0, 0.0), 0.0, (math.pi / 8, -math.pi / 4)),
        goal=Posture((3.0, 3.0), 0.0, (math.pi / 4, -math.pi / 8)),
        initial_error=(-0.20, -0.60, 0.0),
        description="Table 2: initial to final posture, base starting off its reference",
    ),
}


def scenario(name: str | int) -> Scenario:
    """One of the paper's scenarios by number ("1" or "2")."""
    key = str(name)
    if key not in SCENARIOS:
        raise FrameNotFound(key, SCENARIOS, what="scenario")
    return SCENARIOS[key]


def displaced_start(reference: PostureReference, error: Sequence[float]) -> State:
    """The real base's start: ``error`` = (x_e, y_e, phi_e) in the desired frame of ``reference``.

    The joints start on their references.

    Args:
        reference: The reference at t = 0 (a :class:`~wmm_pin.reference.Reference`).
        error: (x_e [m], y_e [m], phi_e [rad]).

    Returns:
        The :class:`~wmm_pin.state.State` to start from.
    """
    from wmm_pin.state import State

    x_e, y_e, phi_e = (float(v) for v in error)
    c, s = math.cos(reference.phi), math.sin(reference.phi)
    return State(
        reference.x + c * x_e - s * y_e,
        reference.y + s * x_e + c * y_e,
        reference.phi + phi_e,
        reference.q,
    )
