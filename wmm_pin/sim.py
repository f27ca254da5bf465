"""The closed loop of one robot: a controller, a plant, observers, and the :class:`Log` of the run.

Each step k: the controller, when a control period starts, is given what the plant measures and
the reference at t_k; the plant holds the command over the step (zero-order hold, as a digital
controller does); the sample is recorded and handed to every observer. The loop knows neither
the law (any :class:`~wmm_pin.reference.Controller`) nor the physics (any
:class:`~wmm_pin.plant.Plant`; the exact :class:`~wmm_pin.plant.KinematicPlant` by default).

When the controller and the plant offer float hooks (the paper's tracker on the kinematic
plant), the loop runs over floats instead (:mod:`wmm_pin.sim_fused`): the same log, bit for bit.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict
from typing import Any, NamedTuple, Protocol, TypeVar

import numpy as np

from wmm_pin.errors import InvalidParameter, SimulationError, WmmError
from wmm_pin.geometry import require_non_negative, require_positive
from wmm_pin.log import Log
from wmm_pin.plant import KinematicPlant, Plant, unapplied
from wmm_pin.recorder import Recorder
from wmm_pin.reference import (
    Controller,
    EEReference,
    PostureReference,
    PostureSamples,
    Reference,
    Trajectory,
)
from wmm_pin.robot import WMM
from wmm_pin.sim_fused import fused_hooks
from wmm_pin.sim_fused import fused_loop as _fused_loop
from wmm_pin.sim_options import MAX_STEPS, SimOptions, whole_steps
from wmm_pin.state import Command, State

logger = logging.getLogger(__name__)

__all__ = ["Observer", "SimOptions", "StepRecord", "simulate"]


class StepRecord(NamedTuple):
    """One sample of a run, as observers receive it.

    Attributes:
        k: Sample index.
        t: Time [s].
        state: The true state at t.
        measured: What the controller was last given.
        reference: The reference at t.
        command: The command held over the step from t (as the controller gave it).
        wheel_angles: (left, right) wheel angles at t [rad].
    """

    k: int
    t: float
    state: State
    measured: State
    reference: Reference
    command: Command
    wheel_angles: tuple[float, float]


class Observer(Protocol):
    """Called with every sample of a run (a live viewer, a progress display, a timer)."""

    def __call__(self, record: StepRecord) -> None:
        """Look at one sample; must not change the run."""
        ...


def control_steps(period: float | None, dt: float, controller: object) -> int:
    """Steps per control period, checking the controller's own period against it.

    Raises:
        InvalidParameter: A period shorter than ``dt``, not a whole number of steps, or not the
            controller's ``period``.
    """
    control_period = dt if period is None else period
    every = whole_steps(control_period, dt, "control_period")
    if every < 1:
        raise InvalidParameter("control_period", f"{control_period} s is shorter than dt = {dt} s")
    own = getattr(controller, "period", control_period)
    if abs(own - control_period) > 1e-12 * max(1.0, control_period):
        name = "dt" if period is None else "control_period"
        raise InvalidParameter(
            name, f"the control period is {control_period} s but the controller's is {own} s"
        )
    return every


P = TypeVar("P")


def chosen_plant(
    plant: P | None,
    options: object | None,
    default: Callable[[], P],
    fits: Callable[[P], bool],
    error: type[InvalidParameter] = InvalidParameter,
) -> P:
    """The plant a run steps: the one given, else ``default()`` (built with ``options``).

    Raises:
        InvalidParameter: (or ``error``) Options given with a plant (the plant has its own), or
            a plant that ``fits`` says is not the run's (another robot or team).
    """
    if plant is None:
        return default()
    if options is not None:
        raise error("options", "give the options to the plant, not to the simulation")
    if not fits(plant):
        raise error("plant", "simulates another robot or team")
    return plant


def step_count(duration: float, dt: float, max_steps: int) -> int:
    """Steps of ``dt`` in ``duration``; a named error past ``max_steps`` or if dt > duration."""
    ratio = duration / dt
    if ratio < 1.0 - 1e-9:
        raise InvalidParameter("dt", f"{dt:g} s is longer than the run ({duration:g} s)")
    if not ratio <= max_steps:
        raise InvalidParameter(
            "duration",
            f"{duration} s at dt = {dt} s is {ratio:.6g} steps, more than max_steps = {max_steps}",
        )
    return max(1, round(ratio))


def simulate(
    robot: WMM,
    controller: Controller,
    trajectory: Trajectory,
    *,
    plant: Plant | None = None,
    options: SimOptions | None = None,
    duration: float | None = None,
    dt: float = 1e-3,
    initial_state: State | None = None,
    settle: float = 2.0,
    observers: Sequence[Observer] = (),
    progress: Callable[[int, int], None] | None = None,
    max_steps: int = MAX_STEPS,
    fused: bool = True,
) -> Log:
    """Run ``controller`` on ``plant`` tracking ``trajectory``.

    Args:
        robot: The robot.
        controller: Any :class:`~wmm_pin.reference.Controller`; its ``period`` must equal the
            control period (the plant's ``options.control_period``, or ``dt``).
        trajectory: The reference.
        plant: The plant; a :class:`~wmm_pin.plant.KinematicPlant` with ``options`` by default.
        options: Options of the default plant (a given plant has its own).
        duration: Simulated time [s]; the trajectory's duration plus ``settle`` by default.
        dt: Step length [s].
        initial_state: Where the robot starts; on the reference at t = 0 by default.
        settle: Time simulated after the trajectory ends when ``duration`` is not given [s].
        observers: Called with each sample's :class:`StepRecord`.
        progress: Called as ``progress(k, N)`` about a hundred times during the run.
        max_steps: Largest number of steps to run; a longer run is refused.
        fused: Run the loop over floats when the controller and the plant offer their float
            hooks and the run allows it (:func:`~wmm_pin.sim_fused.fused_hooks`): the same
            log, state and errors as the generic loop, bit for bit. ``False``: the generic
            loop always.

    Returns:
        The log, with ``meta`` holding the parameters, the plant, the seed and the wall time.

    Raises:
        InvalidParameter: A non-positive or non-finite ``dt`` or ``duration``, a negative
            ``settle`` (without ``duration``), more steps than ``max_steps``, a controller whose
            period differs from the control period, a control period or delay that is not a
            whole number of steps, options given with a plant, or no initial state for a
            reference without a base pose.
        SimulationError: A non-finite command or state; its ``log`` holds the run until then.
    """
    plant = chosen_plant(
        plant, options, lambda: KinematicPlant(robot, options), lambda p: p.robot is robot
    )
    dt = require_positive(dt, "dt")
    every = control_steps(plant.options.control_period, dt, controller)
    whole_steps(plant.options.sensing_delay, dt, "sensing_delay")
    if duration is None:
        duration = trajectory.duration + require_non_negative(settle, "settle")
    steps = step_count(require_positive(duration, "duration"), dt, max_steps)
    with collector_paused():  # the loop makes no cycle; its records made the collector scan
        wall_start = time.perf_counter()
        times = np.arange(steps + 1) * dt
        refs = _sampled(trajectory, times)
        plant.reset(_start(initial_state, refs))
        recorder = Recorder(robot, tuple(getattr(controller, "diagnostic_names", ())))
        control_s: list[float] = []
        run = (robot, controller, trajectory, plant, refs, dt, recorder, control_s, wall_start)
        hooks = fused_hooks(controller, plant, refs, every, steps, observers) if fused else None
        try:
            if hooks is None:
                _loop(plant, controller, refs, dt, every, steps, recorder, control_s, observers,
                      progress)  # fmt: skip
            else:
                _fused_loop(plant, controller, hooks, refs, dt, steps, recorder, control_s,
                            progress)  # fmt: skip
        except WmmError as exc:
            log = _finish(*run)
            stopped = len(recorder) * dt
            raise SimulationError(f"simulation stopped at t = {stopped:.6g} s: {exc}", log) from exc
        return _finish(*run)


def _sampled(trajectory: Trajectory, times: np.ndarray) -> Sequence[Reference]:
    """The trajectory's references at ``times``; a named error when it gives fewer."""
    refs = trajectory.sample(times)
    if len(refs) < len(times):
        raise InvalidParameter(
            "trajectory", f"sample gave {len(refs)} references for {len(times)} times"
        )
    return refs


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off for the length of a run, as it was after.

    A run's steps make no reference cycle, but the generic loop's records (tuples a step) are
    objects the collector tracks: it scanned them again and again, 0.03-0.2 s of a Scenario 2
    of 0.3-0.5 s (the fused loop keeps none). Reference counting still frees what a step drops.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _start(initial_state: object, refs: Sequence[Reference]) -> State:
    """The state a run starts from: ``initial_state``, or on the first reference."""
    if initial_state is None:
        first = refs[0]
        if not isinstance(first, PostureReference):
            raise InvalidParameter("initial_state", "the reference has no base pose to start on")
        initial_state = State(first.x, first.y, first.phi, first.q)
    if not isinstance(initial_state, State):
        raise InvalidParameter("initial_state", f"expected a State, got {initial_state!r}")
    return initial_state


def _loop(
    plant: Plant,
    controller: Controller,
    refs: Sequence[Reference],
    dt: float,
    every: int,
    steps: int,
    recorder: Recorder,
    control_s: list[float],
    observers: Sequence[Observer],
    progress: Callable[[int, int], None] | None,
) -> None:
    """Steps 0..N of :func:`simulate` (the hot loop)."""
    measured = plant.measure()
    controller.reset(measured, refs[0])
    has_diagnostics = bool(recorder.diagnostic_names)
    diagnostics: Sequence[float] = ()
    stride = max(1, steps // 100)
    clock, add = time.perf_counter, recorder.add
    command = Command.trusted(0.0, 0.0, measured.q * 0.0)  # replaced at k = 0
    # simulate checked that refs has steps + 1 references at least (a longer one is read in part)
    for k, reference in zip(range(steps + 1), refs, strict=False):
        t = k * dt
        state = plant.state
        angles = plant.wheel_angles
        if k % every == 0:
            measured = plant.measure()
            tick = clock()
            command = controller.command(t, measured, reference)
            control_s.append(clock() - tick)
            if type(command) is not Command:
                _check_command(command)
            if has_diagnostics:
                diagnostics = controller.diagnostics
        if k < steps:
            plant.step(command, dt)
            applied = plant.applied
        else:  # the last command is computed, not applied
            applied = unapplied(plant.robot, command)
        add(state, measured, applied, command.qdot, angles, diagnostics)
        for observer in observers:
            observer(StepRecord(k, t, state, measured, reference, command, angles))
        if progress is not None and (k % stride == 0 or k == steps):
            progress(k, steps)


def _check_command(command: object) -> None:
    """Refuse what a controller returned instead of a :class:`Command`."""
    if not isinstance(command, Command):
        raise InvalidParameter(
            "command", f"the controller returned a {type(command).__name__}, not a Command"
        )


def _finish(
    robot: WMM,
    controller: Controller,
    trajectory: Trajectory,
    plant: Plant,
    refs: Sequence[Reference],
    dt: float,
    recorder: Recorder,
    control_s: list[float],
    wall_start: float,
) -> Log:
    n = len(recorder)
    first = refs[0] if refs else None
    posture = None
    ee_d = None
    if isinstance(refs, PostureSamples):
        posture = {f"{k}_d": refs.arrays[k][:n] for k in ("x", "y", "phi", "v", "w", "q")}
    elif isinstance(first, PostureReference):
        posture = _posture_arrays([r for r in refs[:n] if isinstance(r, PostureReference)])
    elif first is not None:
        positions = [r.position for r in refs[:n] if isinstance(r, EEReference)]
        ee_d = np.array(positions, dtype=float).reshape(n, 3)
    gains: Any = getattr(controller, "gains", None)
    meta = {
        "robot": robot.name,
        "urdf": robot.source,
        "controller": type(controller).__name__,
        "gains": asdict(gains) if hasattr(gains, "__dataclass_fields__") else None,
        "trajectory": type(trajectory).__name__,
        "trajectory_duration_s": float(trajectory.duration),
        "dt": dt,
        "control_period": plant.options.control_period or dt,
        **plant.describe(),
        "seed": plant.seed,
        "controller_us_median": float(np.median(control_s) * 1e6) if control_s else math.nan,
    }
    log = recorder.finish(dt, meta, posture=posture, ee_d=ee_d)
    log.meta["wall_s"] = time.perf_counter() - wall_start
    return log


def _posture_arrays(refs: Sequence[PostureReference]) -> dict[str, np.ndarray]:
    n = len(refs)
    columns = np.array([(r.x, r.y, r.phi, r.v, r.w) for r in refs], dtype=float).reshape(n, 5)
    arm = refs[0].q.shape[0] if n else 0
    return {
        "x_d": columns[:, 0],
        "y_d": columns[:, 1],
        "phi_d": columns[:, 2],
        "v_d": columns[:, 3],
        "w_d": columns[:, 4],
        "q_d": np.array([r.q for r in refs], dtype=float).reshape(n, arm),
    }
