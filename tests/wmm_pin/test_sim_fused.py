"""The fused loop over floats (wmm_pin.sim_fused) against the generic loop, bit for bit.

Each case runs ``simulate`` twice, ``fused=False`` (the generic loop, forced) and by default
(the fused loop, when it applies), and compares every array of the two logs with
``np.array_equal`` and the tracker's and the plant's state afterwards: the reference is the
generic loop itself, not a golden number.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from wmm_pin import sim
from wmm_pin.errors import SimulationError
from wmm_pin.plant import KinematicPlant
from wmm_pin.reference import PostureSamples
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import SimOptions, simulate
from wmm_pin.trajectory import PostureTrajectory

LOG_ARRAYS = [f.name for f in dataclasses.fields(sim.Log) if f.name not in ("meta",)]


@pytest.fixture(scope="module")
def scenarios(paper_robot):
    """Scenario name -> (trajectory, displaced start)."""
    out = {}
    for name in ("1", "2"):
        scen = SCENARIOS[name]
        traj = PostureTrajectory(paper_robot, scen.start, scen.goal)
        out[name] = (traj, displaced_start(traj.at(0.0), scen.initial_error))
    return out


@pytest.fixture
def fused_calls(monkeypatch):
    """How many runs took the fused loop (a list that grows by one per run)."""
    calls: list[int] = []
    original = sim._fused_loop

    def counted(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(sim, "_fused_loop", counted)
    return calls


def run(robot, traj, start, gains=None, options=None, fused=True, **kwargs):
    """One run: (log or SimulationError, tracker, plant)."""
    tracker = SlidingModeTracker(robot, gains, period=kwargs.get("dt", 1e-3))
    plant = KinematicPlant(robot, options)
    try:
        result = simulate(
            robot, tracker, traj, plant=plant, initial_state=start, fused=fused, **kwargs
        )
    except SimulationError as exc:
        result = exc
    return result, tracker, plant


def same_floats(a, b) -> bool:
    """Equal bit for bit, NaN included (repr of floats, tuples, arrays)."""
    return repr(a) == repr(b)


def assert_same_log(a, b):
    for name in LOG_ARRAYS:
        left, right = getattr(a, name), getattr(b, name)
        if isinstance(left, np.ndarray):
            assert left.dtype == right.dtype, name
            assert np.array_equal(left, right, equal_nan=left.dtype.kind == "f"), name
        else:
            assert left == right, name


def assert_same_state(first, second):
    (_, tracker_a, plant_a), (_, tracker_b, plant_b) = first, second
    for name in ("v", "w", "saturated", "diagnostics", "_dv", "_qdot", "_dq"):
        assert same_floats(getattr(tracker_a, name), getattr(tracker_b, name)), name
    assert same_floats(tracker_a.qdot, tracker_b.qdot)
    assert plant_a.state == plant_b.state
    for name in ("wheel_angles", "applied", "t"):
        assert same_floats(getattr(plant_a, name), getattr(plant_b, name)), name
    assert type(plant_a.applied) is type(plant_b.applied)
    assert np.array_equal(plant_a._q, plant_b._q)


def compare(robot, traj, start, fused_calls, gains=None, options=None, **kwargs):
    """Run generic then fused; check the fused loop ran once, the logs and states match."""
    generic = run(robot, traj, start, gains, options, fused=False, **kwargs)
    assert not fused_calls
    fused = run(robot, traj, start, gains, options, **kwargs)
    assert len(fused_calls) == 1
    assert_same_log(generic[0], fused[0])
    assert_same_state(generic, fused)
    return generic[0]


@pytest.mark.parametrize(
    "name, gains",
    [
        ("1", {}),
        ("2", {}),
        ("2", {"heading_term": "paper"}),
        ("2", {"solve": "rows"}),
        ("1", {"heading_term": "paper", "solve": "rows"}),
    ],
)
def test_the_fused_loop_gives_the_generic_log(paper_robot, scenarios, fused_calls, name, gains):
    traj, start = scenarios[name]
    log = compare(paper_robot, traj, start, fused_calls, SlidingModeGains(**gains))
    assert log.steps == round((traj.duration + 2.0) / 1e-3)


def test_the_same_log_when_the_limits_bind(paper_robot, scenarios, fused_calls):
    traj, start = scenarios["2"]
    gains = SlidingModeGains(speed_max=0.3, accel_max=0.2)
    log = compare(paper_robot, traj, start, fused_calls, gains)
    assert log.v.max() == pytest.approx(0.3, abs=1e-3)  # the speed limit binds
    dv = np.diff(log.v) / 1e-3
    assert np.abs(dv).max() == pytest.approx(0.2, rel=1e-2)  # and the acceleration limit


def test_the_same_log_when_the_plant_saturates_the_wheels(paper_robot, scenarios, fused_calls):
    traj, start = scenarios["1"]
    log = compare(
        paper_robot, traj, start, fused_calls, options=SimOptions(wheel_speed_limit=6.0), dt=2e-3
    )
    assert log.saturated.any()
    # (the last sample's command is computed, not applied)
    assert np.abs(log.wheel_speeds[:-1]).max() <= 6.0 + 1e-9


@pytest.mark.parametrize(
    "options",
    [
        SimOptions(joint_rate_limit=0.2),
        SimOptions(disturbance=(0.05, 0.1), seed=3),
        SimOptions(slip=0.05, seed=3),
        SimOptions(control_period=2e-3),
    ],
    ids=["joint-rate-limit", "disturbance", "slip", "control-period"],
)
def test_perturbed_or_slower_runs_take_the_generic_loop(
    paper_robot, scenarios, fused_calls, options
):
    traj, start = scenarios["1"]
    gains = SlidingModeGains(speed_max=0.3)
    period = options.control_period or 1e-3
    tracker = SlidingModeTracker(paper_robot, gains, period=period)
    log = simulate(paper_robot, tracker, traj, options=options, initial_state=start, duration=2.0)
    assert not fused_calls
    assert log.steps == 2000


def test_an_observer_or_a_plain_list_of_references_takes_the_generic_loop(
    paper_robot, scenarios, fused_calls
):
    traj, start = scenarios["1"]
    seen = []
    tracker = SlidingModeTracker(paper_robot)
    simulate(paper_robot, tracker, traj, initial_state=start, duration=0.1, observers=[seen.append])
    assert len(seen) == 101 and not fused_calls

    class Listed:
        duration = traj.duration

        def at(self, t):
            return traj.at(t)

        def sample(self, times):
            return list(traj.sample(times))

    simulate(paper_robot, tracker, Listed(), initial_state=start, duration=0.1)
    assert not fused_calls


def test_a_subclass_with_its_own_command_or_step_takes_the_generic_loop(
    paper_robot, scenarios, fused_calls
):
    traj, start = scenarios["1"]

    class Slower(SlidingModeTracker):
        def command(self, t, state, reference):
            command = super().command(t, state, reference)
            return type(command).trusted(0.5 * command.v, command.w, command.qdot)

    class Stuck(KinematicPlant):
        def step(self, command, dt):
            return self.state

    def run_with(tracker, plant=None):
        return simulate(paper_robot, tracker, traj, plant=plant, initial_state=start, duration=0.5)

    slower = run_with(Slower(paper_robot))
    stuck = run_with(SlidingModeTracker(paper_robot), Stuck(paper_robot))
    assert not fused_calls
    assert np.all(stuck.x == start.x)  # the plant's own step ran
    plain = run_with(SlidingModeTracker(paper_robot))
    assert len(fused_calls) == 1  # the tracker and the plant as they are
    assert slower.v[1] == 0.5 * plain.v[1] != 0.0  # the subclass's own command ran


def test_progress_is_reported_alike(paper_robot, scenarios, fused_calls):
    traj, start = scenarios["1"]
    reports: dict[bool, list] = {True: [], False: []}
    for fused in (False, True):
        simulate(
            paper_robot, SlidingModeTracker(paper_robot), traj, initial_state=start,
            duration=0.5, fused=fused, progress=lambda k, n, f=fused: reports[f].append((k, n)),
        )  # fmt: skip
    assert reports[True] == reports[False]
    assert reports[True][-1] == (500, 500)
    assert len(fused_calls) == 1


class Poisoned:
    """A trajectory whose reference x is NaN from one sample on (a non-finite command there)."""

    def __init__(self, traj, first_bad):
        self.traj, self.first_bad, self.duration = traj, first_bad, traj.duration

    def at(self, t):
        return self.traj.at(t)

    def sample(self, times):
        arrays = {k: np.array(v) for k, v in self.traj.sample(times).arrays.items()}
        arrays["x"][self.first_bad :] = math.nan
        return PostureSamples(arrays)


def test_a_non_finite_state_raises_the_same_error_with_the_same_log(
    paper_robot, scenarios, fused_calls
):
    traj, start = scenarios["2"]
    poisoned = Poisoned(traj, 300)
    generic = run(paper_robot, poisoned, start, fused=False, duration=1.0)
    fused = run(paper_robot, poisoned, start, duration=1.0)
    assert len(fused_calls) == 1
    assert isinstance(generic[0], SimulationError) and isinstance(fused[0], SimulationError)
    assert str(fused[0]) == str(generic[0])
    assert "non-finite" in str(fused[0]) and "t = 0.3 s" in str(fused[0])
    assert fused[0].log.steps == generic[0].log.steps == 299
    assert_same_log(generic[0].log, fused[0].log)
    assert_same_state(generic, fused)


def test_a_run_pauses_the_garbage_collector_and_restores_it():
    """The collector is off during a run (its records made it scan: 0.35 s against 0.29 s,
    median of 12 Scenario 2 runs each in turn) and as it was after, an error included."""
    import gc

    from wmm_pin.sim import collector_paused

    seen = []
    with collector_paused():
        seen.append(gc.isenabled())
    assert seen == [False] and gc.isenabled()
    gc.disable()
    try:
        with collector_paused():
            pass
        assert not gc.isenabled()  # a caller's choice is kept
    finally:
        gc.enable()
    with pytest.raises(RuntimeError), collector_paused():
        raise RuntimeError("in the run")
    assert gc.isenabled()


def test_the_fused_loop_keeps_no_container_per_step(paper_robot, scenarios, fused_calls):
    """Its samples are flat floats and its reference rows live for their step: the objects the
    collector tracks do not grow with the steps taken (the generic loop's records do)."""
    import gc

    traj, start = scenarios["1"]

    def growth(duration, fused):
        """Objects tracked at the last step less those at the first (the collector is paused)."""
        counts = {}

        def progress(k, steps):
            if k in (0, steps):
                counts[k] = len(gc.get_objects())

        simulate(paper_robot, SlidingModeTracker(paper_robot), traj, initial_state=start,
                 duration=duration, fused=fused, progress=progress)  # fmt: skip
        return counts[round(duration / 1e-3)] - counts[0]

    fused = growth(1.0, True), growth(4.0, True)
    assert fused_calls == [1, 1]
    assert max(fused) < 100, fused  # 1000 and 4000 steps
    generic = growth(1.0, False), growth(4.0, False)
    assert generic[0] > 1000 and generic[1] > 4000, generic  # a tuple or more a step
