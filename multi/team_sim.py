"""The team's closed loop: a coordinator, the team's plant, observers, and a :class:`TeamLog`.

Each step k: when a control period starts, the coordinator is given every robot's measured
state and returns their commands (it slows the object's timing law when a robot nears a limit);
the plant holds them over the step; every robot's sample, the object's and the coordinator's are
recorded (the same :class:`~wmm_pin.recorder.Recorder` as one robot's run) and handed to the
observers. The run lasts until the (possibly slowed) timing law has ended plus ``settle``
seconds, or ``duration`` seconds when given.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import NamedTuple, Protocol

import numpy as np

from multi.coordination import Coordinator, CoordinatorSignals
from multi.team import Team
from multi.team_log import CoordinatorLog, ObjectLog, TeamLog
from multi.team_plant import KinematicTeamPlant, ObjectState, TeamPlant
from wmm_pin.errors import InvalidTeam, SimulationError, WmmError
from wmm_pin.geometry import require_positive
from wmm_pin.plant import unapplied
from wmm_pin.recorder import Recorder
from wmm_pin.sim import chosen_plant, collector_paused, control_steps, step_count
from wmm_pin.sim_options import MAX_STEPS, SimOptions, whole_steps
from wmm_pin.state import Command, State


class TeamStepRecord(NamedTuple):
    """One sample of a team run, as observers receive it.

    Attributes:
        k: Sample index.
        t: Time [s].
        states: Each robot's true state at t.
        commands: The commands held over the step from t.
        wheel_angles: Each robot's (left, right) wheel angles at t [rad].
        object: The object at t.
    """

    k: int
    t: float
    states: list[State]
    commands: list[Command]
    wheel_angles: list[tuple[float, float]]
    object: ObjectState


class TeamObserver(Protocol):
    """Called with every sample of a team run."""

    def __call__(self, record: TeamStepRecord) -> None:
        """Look at one sample; must not change the run."""
        ...


class _TeamRecorder:
    """The robots' recorders and the object's and coordinator's rows."""

    def __init__(self, team: Team, names: tuple[str, ...]) -> None:
        self.team = team
        self.robots = [Recorder(robot, names) for robot in team.robots]
        self.ee_d: list[list[list[float]]] = []
        self.object: list[ObjectState] = []
        self.signals: list[CoordinatorSignals] = []

    def __len__(self) -> int:
        return len(self.object)

    def finish(self, dt: float, meta: dict) -> TeamLog:
        n, size = len(self.object), self.team.size
        ee_d = np.array(self.ee_d, dtype=float).reshape(n, size, 3)
        robots = [
            recorder.finish(dt, {**meta, "robot": robot.name, "urdf": robot.source},
                            ee_d=ee_d[:, i])
            for i, (recorder, robot) in enumerate(zip(self.robots, self.team.robots, strict=True))
        ]  # fmt: skip
        uses = np.array([s.uses for s in self.signals], dtype=float).reshape(n, size, 2)

        def rows(name: str) -> np.ndarray:
            values = [getattr(o, name) for o in self.object]
            return np.array(values, dtype=float).reshape(n, size, 3)

        obj = ObjectLog(
            pose=np.array([o.pose for o in self.object], dtype=float).reshape(n, 4),
            pose_d=np.array([s.pose_d for s in self.signals], dtype=float).reshape(n, 4),
            forces=rows("forces"),
            stretch=np.array([o.stretch for o in self.object], dtype=float).reshape(n, size),
            grasp_distance_deviation=np.array(
                [o.grasp_distance_deviation for o in self.object], dtype=float
            ),
            spring_forces=rows("spring_forces"),
            grasp_forces=rows("grasp_forces"),
        )
        coordinator = CoordinatorLog(
            tau=np.array([s.tau for s in self.signals], dtype=float),
            time_scale=np.array([s.time_scale for s in self.signals], dtype=float),
            rate_use=uses[:, :, 0].copy(),
            position_use=uses[:, :, 1].copy(),
        )
        return TeamLog(np.arange(n) * dt, robots, obj, coordinator, meta)


def simulate_team(
    team: Team,
    coordinator: Coordinator,
    *,
    initial_states: Sequence[State] | None = None,
    plant: TeamPlant | None = None,
    options: SimOptions | Sequence[SimOptions] | None = None,
    dt: float = 0.01,
    duration: float | None = None,
    settle: float = 2.0,
    max_steps: int = MAX_STEPS,
    observers: Sequence[TeamObserver] = (),
    progress: Callable[[int, int], None] | None = None,
) -> TeamLog:
    """Run ``coordinator`` on ``team``.

    Args:
        team: The team.
        coordinator: A :class:`~multi.coordination.Coordinator` built for ``team`` whose
            period is the control period (the options' ``control_period``, or ``dt``).
        initial_states: Where the robots start; ``team.start`` by default.
        plant: The team's plant; a :class:`~multi.team_plant.KinematicTeamPlant` with
            ``options`` by default.
        options: Options of the default plant: one :class:`SimOptions` for every robot, or one
            per robot (a given plant has its own).
        dt: Step length [s].
        duration: Simulated time [s]; by default until the timing law ends plus ``settle``
            (at most three times its nominal duration plus ``settle``).
        settle: Time simulated after the timing law has ended [s].
        max_steps: Largest number of steps to run.
        observers: Called with each sample's :class:`TeamStepRecord`.
        progress: Called as ``progress(k, N)`` now and then (N the largest step count).

    Raises:
        InvalidParameter: A non-positive ``dt`` or ``duration``, a coordinator of another
            period or built for another team, options given with a plant, the wrong number of
            states or one that is not a :class:`~wmm_pin.state.State`.
        SimulationError: A non-finite state or a solver failure; its ``log`` holds the run.
    """
    plant = chosen_plant(
        plant,
        options,
        lambda: KinematicTeamPlant(team, options),
        lambda p: p.team is team,
        InvalidTeam,
    )
    if getattr(coordinator, "team", team) is not team:
        # it would carry the object along its own team's path, the log measured against it
        raise InvalidTeam("coordinator", "is built for another team")
    dt = require_positive(dt, "dt", error=InvalidTeam)
    every = control_steps(plant.control_period, dt, coordinator)
    whole_steps(plant.sensing_delay, dt, "sensing_delay")
    if duration is not None:
        steps = step_count(require_positive(duration, "duration", error=InvalidTeam), dt, max_steps)
        ending = _Ending(steps, steps, 0)
    else:
        limit = 3.0 * team.trajectory.duration + require_positive(settle, "settle")
        ending = _Ending(None, step_count(limit, dt, max_steps), max(1, round(settle / dt)))
    states = _start_states(team, initial_states)
    wall_start = time.perf_counter()
    plant.reset(states)
    rec = _TeamRecorder(team, tuple(coordinator.diagnostic_names))
    meta = {
        "robots": [r.name for r in team.robots],
        "grasps": team.grasp_names,
        "payload": team.payload.shape,
        "coordinator": type(coordinator).__name__,
        "trajectory_duration_s": float(team.trajectory.duration),
        "dt": dt,
        **plant.describe(),
    }
    try:
        _loop(plant, coordinator, rec, dt, every, ending, observers, progress)
    except WmmError as exc:
        log = _finish(rec, dt, meta, plant, wall_start)
        stopped = len(rec) * dt
        raise SimulationError(f"team run stopped at t = {stopped:.6g} s: {exc}", log) from exc
    return _finish(rec, dt, meta, plant, wall_start)


def _start_states(team: Team, given: Sequence[State] | None) -> list[State]:
    """The robots' start: ``given`` (one :class:`State` each), else the team's own."""
    states = list(given) if given is not None else list(team.start)
    if len(states) != team.size:
        raise InvalidTeam("initial_states", f"expected {team.size} states, got {len(states)}")
    for i, state in enumerate(states):  # as simulate() refuses one
        if not isinstance(state, State):
            raise InvalidTeam(
                f"initial_states[{i}]", f"expected a State, got {type(state).__name__}"
            )
    return states


class _Ending:
    """When a team run ends: at a fixed step, or ``settle`` steps after the timing law ends."""

    def __init__(self, last: int | None, cap: int, settle: int) -> None:
        self.last, self.cap, self.settle = last, cap, settle

    @property
    def end(self) -> int:
        return self.last if self.last is not None else self.cap

    def update(self, k: int, finished: bool) -> None:
        if self.last is None and finished:
            self.last = min(self.cap, k + self.settle)


@collector_paused()  # as in wmm_pin.sim.simulate: the records made the collector scan
def _loop(
    plant: TeamPlant,
    coordinator: Coordinator,
    rec: _TeamRecorder,
    dt: float,
    every: int,
    ending: _Ending,
    observers: Sequence[TeamObserver],
    progress: Callable[[int, int], None] | None,
) -> None:
    """The steps of :func:`simulate_team` (the hot loop)."""
    measured = plant.measure()
    coordinator.reset(measured)
    commands: list[Command] = []
    k = 0
    while True:
        t = k * dt
        true_states = [p.state for p in plant.robots]
        angles = [p.wheel_angles for p in plant.robots]
        obj = plant.object_state()
        if k % every == 0:
            measured = plant.measure()
            commands = coordinator.step(t, measured)
            signals = coordinator.signals
        end = ending.end
        if k < end:
            plant.step(commands, dt)
        for robot, recorder, state, seen, command, angle, diagnostics in zip(
            plant.robots, rec.robots, true_states, measured, commands, angles,
            coordinator.diagnostics, strict=True,
        ):  # fmt: skip
            applied = robot.applied if k < end else unapplied(robot.robot, command)
            recorder.add(state, seen, applied, command.qdot, angle, diagnostics)
        rec.ee_d.append(signals.desired_points)
        rec.object.append(obj)
        rec.signals.append(signals)
        for observer in observers:
            observer(TeamStepRecord(k, t, true_states, commands, angles, obj))
        if progress is not None and k % max(1, end // 100) == 0:
            progress(k, end)
        if k >= end:
            break
        ending.update(k, coordinator.finished)
        k += 1


def _finish(
    rec: _TeamRecorder, dt: float, meta: dict, plant: TeamPlant, wall_start: float
) -> TeamLog:
    meta = {**meta, "seed": plant.seed, "wall_s": time.perf_counter() - wall_start}
    return rec.finish(dt, meta)
