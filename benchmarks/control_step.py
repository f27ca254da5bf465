"""Cost of the paper's control loop, as ratios to Pinocchio's bare kinematics, measured in one run.

Prints medians of:

- bare: ``pin.forwardKinematics`` + ``pin.computeFrameJacobian`` of the end-effector frame for the
  paper robot (what any Jacobian-based controller pays at least once a step);
- controller: one ``SlidingModeTracker.command``;
- closed-loop step: the marginal cost of one simulated step (controller, plant, log), from the
  difference of two run lengths, with the references sampled beforehand; the same with the
  reference sampling included; and the same in the generic loop (``simulate(fused=False)``:
  the objects and method calls the fused loop over floats leaves out, for the same log);
- Scenario 2: a whole run at 1 ms, as ``wmm scenario 2`` does it, and the same in units of the
  bare call, scaled to the 1.2 us that call takes on issue 18's quiet machine (the issue's
  0.25 s is for that machine; on this project's machine on 2026-12-21 the bare call took
  2.2-2.8 us at low load, and the pure-Python floor of ``python_floor.py`` slowed alike);
- the Python bytecodes one closed-loop step executes (counted by the interpreter's own trace
  hook over a real run, the same count on every machine), by what the loop called: the
  controller, the plant, the log; and how many of them fit in 10 times the bare call at this
  run's mean cost per bytecode (C calls included in that mean).

The measurements take turns batch by batch, so the ratios are of medians over the same stretch
of time (measured one after the other, the ratio followed the machine's load: 9x and 15x in two
runs a minute apart, the bare call 2.5 us in one and 1.35 us in the other).

Usage: ``python benchmarks/control_step.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import Counter

import pinocchio as pin

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin import WMM, State, sim
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import simulate
from wmm_pin.trajectory import PostureTrajectory

#: The bare call on issue 18's quiet machine [s] (the issue: "about 1.2 us on a quiet machine").
QUIET_BARE = 1.2e-6


def batch(fn, number: int) -> float:
    """The time of one call, averaged over one batch of ``number`` calls [s]."""
    start = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - start) / number


def per_call(fn, number: int, repeat: int) -> float:
    """Median over ``repeat`` batches of the time of one call [s] (``plant_step.py`` uses it)."""
    return statistics.median(batch(fn, number) for _ in range(repeat))


def bytecodes(run, short: float, long: float, dt: float) -> Counter:
    """Bytecodes per step of ``run(duration)``'s loop, by the function the loop called.

    Counted with ``sys.settrace`` (opcode events) in two runs, ``short`` and ``long`` seconds
    long; their difference over the extra steps leaves out what a run does once (set-up, the
    log's arrays). The count depends on the steps (the law's branches: a damped solve near a
    singular M, a clamp), so it is taken over the steps the closed-loop step is timed on.
    Each bytecode is charged to the call of the loop it runs under (the controller's
    ``command`` and what it calls, the plant's ``step``, ...), or to the loop.
    """
    loop_codes = (sim._loop.__code__, sim._fused_loop.__code__)  # whichever the run takes
    counts: Counter = Counter()
    under: dict[int, str] = {}  # a live frame's id: the loop call it runs under

    def trace(frame, event, arg):
        parent = frame.f_back
        if frame.f_code in loop_codes:
            label = "the loop itself"
        elif parent is not None and parent.f_code in loop_codes:
            label = frame.f_code.co_qualname
        else:
            label = under.get(id(parent)) if parent is not None else None
        if label is None:  # outside the loop: not counted
            return None
        under[id(frame)] = label
        frame.f_trace_opcodes = True

        def opcode(frame, event, arg):
            if event == "opcode":
                counts[label] += 1
            return opcode

        return opcode

    totals = []
    for duration in (short, long):
        counts.clear()
        sys.settrace(trace)
        try:
            run(duration)
        finally:
            sys.settrace(None)
        totals.append(Counter(counts))
    steps = (long - short) / dt
    return Counter({k: round((totals[1][k] - totals[0][k]) / steps) for k in totals[1]})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="batches per measurement")
    args = parser.parse_args()

    robot = WMM.paper()
    scen = SCENARIOS["2"]
    traj = PostureTrajectory(robot, scen.start, scen.goal)
    ref = traj.at(3.0)
    state = State(ref.x + 0.01, ref.y - 0.02, ref.phi + 0.01, ref.q)
    config = robot.configuration(state)
    model, data, frame = robot.model, robot.data, robot.ee_frame_id

    def bare():
        pin.forwardKinematics(model, data, config)
        pin.computeFrameJacobian(model, data, config, frame, pin.LOCAL_WORLD_ALIGNED)

    tracker = SlidingModeTracker(robot)
    tracker.reset(state, ref)

    def control():
        tracker.command(3.0, state, ref)

    start = displaced_start(traj.at(0.0), scen.initial_error)

    class Presampled:
        """The trajectory with its references computed once, so only the loop is timed.

        ``sample`` hands back the whole run's :class:`~wmm_pin.reference.PostureSamples`, as
        the trajectory's own ``sample`` returns them (a shorter run reads its first rows): a
        plain list would send the log down the slow path that reads the references one by one.
        """

        duration = traj.duration
        refs = traj.sample([k * 1e-3 for k in range(round((traj.duration + 2.0) / 1e-3) + 1)])

        def at(self, t):
            return self.refs[round(t / 1e-3)]

        def sample(self, times):
            assert len(times) <= len(self.refs)
            return self.refs

    presampled = Presampled()

    def run(duration: float, reference=presampled, fused=True):
        simulate(
            robot,
            SlidingModeTracker(robot),
            reference,
            duration=duration,
            initial_state=start,
            fused=fused,
        )

    short, long = 2.0, 8.0
    steps = round((traj.duration + 2.0) / 1e-3)
    # every measurement takes one batch in turn, so a change of load hits them alike (the
    # ratios are of medians over the same stretch of time)
    measurements = {
        "bare": (bare, 20000),
        "control": (control, 20000),
        "short": (lambda: run(short), 1),
        "long": (lambda: run(long), 1),
        "short sampled": (lambda: run(short, traj), 1),
        "long sampled": (lambda: run(long, traj), 1),
        "short generic": (lambda: run(short, fused=False), 1),
        "long generic": (lambda: run(long, fused=False), 1),
        "scenario": (
            lambda: simulate(robot, SlidingModeTracker(robot), traj, initial_state=start),
            1,
        ),
    }
    samples: dict[str, list[float]] = {name: [] for name in measurements}
    for _ in range(args.repeat):
        for name, (fn, number) in measurements.items():
            samples[name].append(batch(fn, number))
    median = {name: statistics.median(values) for name, values in samples.items()}
    t_bare, t_control, t_scenario = median["bare"], median["control"], median["scenario"]
    t_step = (median["long"] - median["short"]) / ((long - short) / 1e-3)
    t_step_sampling = (median["long sampled"] - median["short sampled"]) / ((long - short) / 1e-3)
    t_step_generic = (median["long generic"] - median["short generic"]) / ((long - short) / 1e-3)

    print(f"{'measurement':<34}{'median':>12}{'ratio to bare':>16}")
    rows = [
        ("bare FK + frame Jacobian", t_bare),
        ("SlidingModeTracker.command", t_control),
        ("closed-loop step", t_step),
        ("  + reference sampling", t_step_sampling),
        ("closed-loop step, generic loop", t_step_generic),
    ]
    for name, value in rows:
        print(f"{name:<34}{value * 1e6:>10.2f} us{value / t_bare:>15.1f}x")
    label = f"Scenario 2, {steps} steps at 1 ms"
    print(f"{label:<34}{t_scenario:>10.3f} s {t_scenario / t_bare:>15.0f}x")
    scaled = t_scenario / t_bare * QUIET_BARE
    print(f"{'  at a 1.2 us bare call':<34}{scaled:>10.3f} s  (the issue's quiet machine)")
    print(
        f"targets: closed-loop step <= 10x bare ({10 * t_bare * 1e6:.1f} us); "
        "Scenario 2 < 0.25 s on"
        " a quiet machine"
    )
    per_step = bytecodes(run, short, long, 1e-3)  # the steps the closed-loop step was timed on
    total = sum(per_step.values())
    print(f"\nPython bytecodes per closed-loop step, by what the loop called ({total} in all):")
    small = sum(count for count in per_step.values() if count < 5)
    for name, count in per_step.most_common():
        if count >= 5:
            print(f"  {name:<32}{count:>6}")
    if small:
        print(f"  {'the rest':<32}{small:>6}")
    budget = 10 * t_bare / (t_step / total)
    print(
        f"at this run's {t_step / total * 1e9:.1f} ns per bytecode (C calls included), "
        f"10x the bare call is {budget:.0f} bytecodes"
    )


if __name__ == "__main__":
    main()
