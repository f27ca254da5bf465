"""Mount an arm URDF of your own on the base and follow waypoints with its end effector.

The arm is the project's ``urdf/compact_arm.urdf`` (6 joints and a 2-finger gripper); replace its
path with yours. Run it:

    python examples/custom_arm_urdf.py
    python examples/custom_arm_urdf.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM, State, urdf_path
from wmm_pin.ee_paths import spline
from wmm_pin.kinematics import arm_reach, ee_position
from wmm_pin.sim import simulate
from wmm_pin.tracking import tracking_figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--out", default="out/custom_arm_urdf", help="output folder")
    parser.add_argument("--arm", default=str(urdf_path("compact_arm")), help="your arm's URDF")
    args = parser.parse_args(argv)

    # 1. Mount the arm 5 cm behind the mount frame, turned by 0.1 rad, gripper half open.
    #    The end effector is found from the leaf names ("tool"); pass ee_frame= to choose.
    ours = Path(args.arm).resolve() == urdf_path("compact_arm").resolve()
    fingers = {"finger_left_slide": 0.015, "finger_right_slide": 0.015} if ours else None
    robot = WMM.mount(args.arm, mount=(-0.05, 0.0, 0.0, 0.0, 0.0, 0.1), locked=fingers)
    print(robot.summary())
    print("renamed to keep base and arm names apart:", robot.renamed or "nothing")
    inner, outer = arm_reach(robot)
    print(f"arm reach about its first joint: {inner:.3f} .. {outer:.3f} m")

    # 2. A start posture: elbow bent, tool pointing forward (the ready posture of compact_arm;
    #    for an arm of yours, give WMM.mount(..., ready=[...]) or build the State yourself).
    state = State(0.0, 0.0, 0.0, robot.ready_state().q)

    # 3. Waypoints as offsets from the start of the end effector [m]: a 2 m S-curve that climbs
    #    5 cm, far beyond the arm's reach, so the base has to drive.
    start = ee_position(robot, state)
    offsets = np.array([[0.0, 0.0, 0.0], [0.7, 0.25, 0.02], [1.4, -0.25, 0.05], [2.0, 0.0, 0.05]])
    trajectory = spline(start + offsets, speed=0.2)

    # 4. Track it with the whole-body QP, starting 10 cm off the path (below 1 mm within 5 s).
    tracker = TaskSpaceTracker(robot, period=0.01)
    state = state.replace(x=-0.06, y=0.08)
    duration = args.duration or trajectory.duration + 3.0
    log = simulate(robot, tracker, trajectory, duration=duration, dt=0.01, initial_state=state)
    for key, value in tracking_figures(robot, log).items():
        print(f"{key:32s} {value}")

    # 5. Figures, and the combined URDF to look at in any viewer.
    if not args.no_viz:
        from wmm_pin.viz.meshcat_view import export_html
        from wmm_pin.viz.tracking_figures import write_tracking_figures

        out = Path(args.out)
        print("wrote", robot.write_urdf(out / "compact_arm_on_base.urdf"))
        for path in write_tracking_figures(robot, log, out, "Custom arm on the diff-drive base"):
            print("wrote", path)
        # a self-contained Meshcat animation of the run (open it in a browser)
        print("wrote", export_html(robot, log, Path(args.out) / "compact_arm_on_base.html"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
