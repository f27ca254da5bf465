"""A Franka Panda mounted on the differential-drive base follows a circle with its end effector.

The circle (0.5 m radius, 0.2 m/s) reaches beyond the arm, so the whole-body QP of the
task-space tracker drives the base too. Run it:

    python examples/panda_on_diff_drive.py      # figures into out/panda_on_diff_drive
    python examples/panda_on_diff_drive.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse
from pathlib import Path

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM
from wmm_pin.ee_paths import circle
from wmm_pin.kinematics import ee_position
from wmm_pin.sim import simulate
from wmm_pin.tracking import tracking_figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--out", default="out/panda_on_diff_drive", help="output folder")
    args = parser.parse_args(argv)

    # 1. Mount the Panda (an example-robot-data name) on the shipped base
    #    (urdf/diff_drive_base.urdf, frame "arm_mount"). Its fingers are off the path to the end
    #    effector: they are locked.
    robot = WMM.mount("panda")
    print(robot.summary())

    # 2. Save the combined description (meshes resolved to absolute paths): any URDF tool loads it.
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("wrote", robot.write_urdf(out / "panda_on_diff_drive.urdf"))

    # 3. Start in the Panda's ready posture; the circle starts at the end effector and its centre
    #    lies 0.5 m further out, so its far side is 1.3 m from the arm's shoulder.
    state = robot.ready_state()
    start = ee_position(robot, state)
    trajectory = circle(start, radius=0.5, heading=-1.5708, speed=0.2)

    # 4. Track it: one osqp QP per step over (v, w, 7 joint rates), 10 ms period (the simulator
    #    times each controller call).
    tracker = TaskSpaceTracker(robot, period=0.01)
    duration = args.duration or trajectory.duration + 3.0
    log = simulate(robot, tracker, trajectory, duration=duration, dt=0.01, initial_state=state)

    # 5. The figures of the run: errors and how close each limit came (at most 1: within it).
    figures = tracking_figures(robot, log)
    for key, value in figures.items():
        print(f"{key:32s} {value}")

    # 6. Figures: top view of the base and end-effector paths, error and limit ratios.
    if not args.no_viz:
        from wmm_pin.viz.meshcat_view import export_html
        from wmm_pin.viz.tracking_figures import write_tracking_figures

        for path in write_tracking_figures(robot, log, out, "Panda on the diff-drive base"):
            print("wrote", path)
        # a self-contained Meshcat animation of the run (open it in a browser)
        print("wrote", export_html(robot, log, Path(args.out) / "panda_on_diff_drive.html"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
