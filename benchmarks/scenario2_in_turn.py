"""Scenario 2 on two source trees of the library, run by run in turn: the ratio of their times.

A run's time swings twofold with this machine's state within minutes, so two trees are compared
in one stretch of time: two interpreters (one per tree, ``PYTHONPATH`` set to it) stay up, and
each round runs Scenario 2 at 1 ms once in each (``simulate``, as ``benchmarks/control_step.py``
times it). Prints each tree's median and fastest run and the median of the per-round ratios.

Issue 18's 0.25 s is for its quiet machine, on which the code of the day it was set took
0.31 s: with that code checked out beside this one, the ratio carries the figure over::

    git worktree add --detach /tmp/filed cd64db6   # benchmarks/control_step.py gains the targets
    python benchmarks/scenario2_in_turn.py /tmp/filed .

Usage: ``python benchmarks/scenario2_in_turn.py TREE_A TREE_B [--rounds N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path


def serve() -> None:
    """Run Scenario 2 once per line read on stdin and print its time [s] (after a warm-up)."""
    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin import WMM
    from wmm_pin.scenarios import SCENARIOS, displaced_start
    from wmm_pin.sim import simulate
    from wmm_pin.trajectory import PostureTrajectory

    robot = WMM.paper()
    scenario = SCENARIOS["2"]
    trajectory = PostureTrajectory(robot, scenario.start, scenario.goal)
    start = displaced_start(trajectory.at(0.0), scenario.initial_error)

    def run() -> float:
        begin = time.perf_counter()
        simulate(robot, SlidingModeTracker(robot), trajectory, initial_state=start)
        return time.perf_counter() - begin

    run()
    for _ in sys.stdin:
        print(run(), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs=2, type=Path, help="two source trees (repository roots)")
    parser.add_argument("--rounds", type=int, default=15, help="runs in each tree")
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    servers = []
    for tree in args.trees:
        if not (tree / "wmm_pin" / "__init__.py").is_file():
            parser.error(f"{tree} is not a source tree of wmm-pin (no wmm_pin/__init__.py)")
        env = {**os.environ, "PYTHONPATH": str(tree.resolve())}
        servers.append(subprocess.Popen(
            [sys.executable, __file__, *map(str, args.trees), "--serve"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, text=True, env=env, cwd=Path(__file__).parent,
        ))  # fmt: skip
    times: list[list[float]] = [[], []]
    try:
        for _ in range(args.rounds):
            for server, out in zip(servers, times, strict=True):
                assert server.stdin is not None and server.stdout is not None
                server.stdin.write("run\n")
                server.stdin.flush()
                out.append(float(server.stdout.readline()))
    finally:
        for server in servers:
            server.kill()
    ratios = [b / a for a, b in zip(*times, strict=True)]
    for tree, values in zip(args.trees, times, strict=True):
        print(f"{str(tree):<24} median {statistics.median(values):.3f} s, "
              f"fastest {min(values):.3f} s")  # fmt: skip
    print(f"second / first, median of {args.rounds} rounds: {statistics.median(ratios):.3f}")


if __name__ == "__main__":
    if "--serve" in sys.argv:
        serve()
    else:
        main()
