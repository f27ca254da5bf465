"""The closed loop of :func:`wmm_pin.sim.simulate` over floats, when the controller and plant allow.

The generic loop hands the controller a :class:`~wmm_pin.state.State` and the plant a
:class:`~wmm_pin.state.Command` each step, and records both; most of a step of the paper's
tracker on the kinematic plant goes into building and reading those objects. Here the
controller's ``float_law`` and the plant's ``float_step`` (the functions their own
``command`` and ``step`` call: the law and the integration exist once) are called on the floats
the loop keeps, and the recorder gets the floats (its flat buffers, :meth:`Recorder.flat`). The
log, the controller's and the plant's state afterwards and the error on a non-finite state are
those of the generic loop, bit for bit.

The hooks (any controller and plant may offer them):

- ``controller.float_law(refs, samples)``: ``(law, rows)``, ``rows`` the first ``samples``
  references as rows the law reads (an iterable, read once, in order) and
  ``law(x, y, phi, q, row) -> (v, w, qdot, diagnostics)`` the law at a row from the true pose
  and joints (floats, a tuple of floats), or ``None``;
- ``plant.float_step()``: ``step(x, y, phi, q, wheel_angles, v, w, qdot, dt) -> (x, y, phi, q,
  wheel_angles, applied)``, changing nothing, or ``None`` (the plant perturbs the motion, or
  its sensors are not exact);
- ``plant.float_settle(state, wheel_angles, applied, steps, dt)``: take the state the loop
  reached after ``steps`` steps.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from wmm_pin.plant import unapplied
from wmm_pin.recorder import Recorder
from wmm_pin.reference import Controller, Reference
from wmm_pin.state import Command

#: The law is timed at one step in this many (the log's ``controller_us_median``).
TIMED_EVERY = 16


def fused_hooks(
    controller: object,
    plant: object,
    refs: Sequence[Reference],
    every: int,
    steps: int,
    observers: Sequence[object],
) -> tuple[tuple[Callable[..., Any], Iterable[tuple]], Callable[..., Any]] | None:
    """The controller's float law and the plant's float step, when the fused loop applies.

    It applies when the controller is called every step, no observer watches, the controller
    offers ``float_law`` and the plant ``float_step`` and ``float_settle``, and neither
    declines (returns ``None``).
    """
    if every != 1 or observers:
        return None
    float_law = getattr(controller, "float_law", None)
    float_step = getattr(plant, "float_step", None)
    if float_law is None or float_step is None or not hasattr(plant, "float_settle"):
        return None
    move = float_step()
    if move is None:
        return None
    law = float_law(refs, steps + 1)
    return None if law is None else (law, move)


def fused_loop(
    plant: Any,
    controller: Controller,
    hooks: tuple[tuple[Callable[..., Any], Iterable[tuple]], Callable[..., Any]],
    refs: Sequence[Reference],
    dt: float,
    steps: int,
    recorder: Recorder,
    control_s: list[float],
    progress: Callable[[int, int], None] | None,
) -> None:
    """Steps 0..N of :func:`~wmm_pin.sim.simulate` over floats (see the module docstring).

    The samples go into the recorder's flat buffers (:meth:`Recorder.flat`), after both the
    law and the step of a sample returned (so they hold whole samples when either raises).
    """
    (law, rows), move = hooks
    rows = iter(rows)
    controller.reset(plant.measure(), refs[0])
    state = plant.state
    x, y, phi, q = state.x, state.y, state.phi, tuple(state.q.tolist())
    angles, applied = plant.wheel_angles, plant.applied
    keep = bool(recorder.diagnostic_names)  # else no diagnostics are logged
    add_pose, add_applied, add_angles, add_q, add_qdot, add_diagnostics = recorder.flat()
    stride = max(1, steps // 100)
    clock, time_control = time.perf_counter, control_s.append
    try:
        for k, row in zip(range(steps), rows, strict=False):  # stops before it reads row N
            if k % TIMED_EVERY:
                v, w, qdot, diagnostics = law(x, y, phi, q, row)
            else:
                tick = clock()
                v, w, qdot, diagnostics = law(x, y, phi, q, row)
                time_control(clock() - tick)
            moved = move(x, y, phi, q, angles, v, w, qdot, dt)
            add_pose((x, y, phi, x, y, phi))  # the sensors report the true state
            add_angles(angles)
            add_q(q)
            add_qdot(qdot)
            if keep:
                add_diagnostics(diagnostics)
            x, y, phi, q, angles, applied = moved
            add_applied(applied)
            if progress is not None and k % stride == 0:
                progress(k, steps)
        v, w, qdot, diagnostics = law(x, y, phi, q, next(rows))  # computed, not applied
        add_pose((x, y, phi, x, y, phi))
        add_applied(unapplied(plant.robot, Command.trusted(v, w, np.array(qdot))))
        add_angles(angles)
        add_q(q)
        add_qdot(qdot)
        if keep:
            add_diagnostics(diagnostics)
        if progress is not None:
            progress(steps, steps)
    finally:
        # the steps taken: one sample each (the last sample, when reached, applies nothing)
        taken = min(len(recorder), steps)
        plant.float_settle((x, y, phi, q), angles, applied, taken, dt)
