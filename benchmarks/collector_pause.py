"""What pausing Python's garbage collector saves a run: Scenario 2 with and without, in turn.

``simulate`` pauses the cyclic collector for the length of a run
(:func:`wmm_pin.sim.collector_paused`); here every other run replaces the pause with nothing,
so the collector runs as it would, and the median and the fastest of each are printed.

Usage: ``python benchmarks/collector_pause.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin import WMM, sim
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.trajectory import PostureTrajectory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=12, help="runs of each, in turn")
    args = parser.parse_args()
    robot = WMM.paper()
    scen = SCENARIOS["2"]
    traj = PostureTrajectory(robot, scen.start, scen.goal)
    start = displaced_start(traj.at(0.0), scen.initial_error)
    paused = sim.collector_paused
    times: dict[str, list[float]] = {"paused": [], "running": []}
    try:
        for _ in range(args.repeat):
            for mode in times:
                sim.collector_paused = paused if mode == "paused" else contextlib.nullcontext
                t0 = time.perf_counter()
                sim.simulate(robot, SlidingModeTracker(robot), traj, initial_state=start)
                times[mode].append(time.perf_counter() - t0)
    finally:
        sim.collector_paused = paused
    print(f"Scenario 2 at 1 ms, {args.repeat} runs each in turn:")
    for mode, values in times.items():
        print(f"  collector {mode:<8} median {statistics.median(values):.3f} s, "
              f"fastest {min(values):.3f} s")  # fmt: skip


if __name__ == "__main__":
    main()
