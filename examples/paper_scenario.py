"""The paper's Scenarios 1 and 2 (Tables 1 and 2), step by step with the Python API.

Usage: ``python examples/paper_scenario.py [--scenario {1,2}] [--no-viz] [--duration S]``
"""

from __future__ import annotations

import argparse

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from wmm_pin import WMM
from wmm_pin.metrics import metrics
from wmm_pin.scenarios import displaced_start, scenario
from wmm_pin.sim import simulate
from wmm_pin.trajectory import MotionLimits, PostureTrajectory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: all)")
    parser.add_argument("--scenario", choices=("1", "2"), default="2", help="Table 1 or 2")
    parser.add_argument("--out", help="figure folder (default out/example_scenario_N)")
    args = parser.parse_args()

    # 1. The robot: the paper's WMM, loaded from urdf/paper_wmm.urdf into Pinocchio.
    robot = WMM.paper()

    # 2. The manoeuvre of the table: initial and final end-effector position and posture.
    table = scenario(args.scenario)
    trajectory = PostureTrajectory(robot, table.start, table.goal, MotionLimits(v_max=0.5))

    # 3. The real base starts with the table's pose error (none in Scenario 1, 0.63 m in 2).
    start = displaced_start(trajectory.at(0.0), table.initial_error)

    # 4. The sliding-mode tracker, with its default gains, at the simulation step.
    tracker = SlidingModeTracker(robot, SlidingModeGains(), period=1e-3)

    # 5. The closed loop, and the figures of merit.
    log = simulate(robot, tracker, trajectory, dt=1e-3, initial_state=start, duration=args.duration)
    for key, value in metrics(log).items():
        print(f"{key:<32} {value}")

    # 6. The paper's figures.
    if not args.no_viz:
        from wmm_pin.viz.figures import write_figures

        numbers = {"1": (6, 7, 8), "2": (9, 10, 11)}[args.scenario]
        out = args.out or f"out/example_scenario_{args.scenario}"
        for path in write_figures(robot, log, out, numbers, f"Scenario {args.scenario}"):
            print("wrote", path)


if __name__ == "__main__":
    main()
