"""A complete mobile manipulator URDF (PAL's TIAGo) with its own base, wheels, torso and head.

``WMM.from_urdf`` finds the wheels (eq. 15 drives them from v and w), keeps the joints between the
base and the end effector (the prismatic torso lift and the 7 arm joints) and locks the head and
the hand. The end effector follows a line while the torso, arm and base share the motion. Run it:

    python examples/mobile_manipulator_urdf.py
    python examples/mobile_manipulator_urdf.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM, State
from wmm_pin.arms import resolve_arm
from wmm_pin.ee_paths import line
from wmm_pin.kinematics import ee_position
from wmm_pin.sim import simulate
from wmm_pin.tracking import tracking_figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--out", default="out/mobile_manipulator_urdf", help="output folder")
    args = parser.parse_args(argv)

    # 1. TIAGo's URDF from example-robot-data, used as published (its root link base_footprint
    #    lies under the centre of its wheel axle). Name the wheels and hold the head still.
    urdf = resolve_arm("tiago").path
    robot = WMM.from_urdf(
        urdf,
        ee_frame="arm_tool_link",
        wheel_joints=("wheel_left_joint", "wheel_right_joint"),
        locked={"head_1_joint": 0.0, "head_2_joint": -0.3},
    )
    print(robot.summary().split("\nlocked")[0])
    print(f"locked joints: {len(robot.locked)} (head, hand fingers, wheels)")

    # 2. Torso 15 cm up, arm joints mid-range.
    q = 0.5 * (robot.q_lower + robot.q_upper)
    q[robot.arm_joints.index("torso_lift_joint")] = 0.15
    state = State(0.0, 0.0, 0.0, q)

    # 3. A 2 m line at 0.25 rad from the heading, 5 cm higher at its end: the torso joins in.
    start = ee_position(robot, state)
    end = start + np.array([2.0 * np.cos(0.25), 2.0 * np.sin(0.25), 0.05])
    trajectory = line(start, end, speed=0.2)

    # 4. Track it; the simulator integrates the wheel angles from the commanded wheel speeds.
    tracker = TaskSpaceTracker(robot, period=0.01)
    duration = args.duration or trajectory.duration + 3.0
    log = simulate(robot, tracker, trajectory, duration=duration, dt=0.01, initial_state=state)
    for key, value in tracking_figures(robot, log).items():
        print(f"{key:32s} {value}")
    left, right = log.wheel_angles[-1]
    print(f"wheel angles at the end: left {left:.2f} rad, right {right:.2f} rad")

    # 5. The full configuration (wheels turned, head and hand locked) is what a viewer draws.
    final = State(log.x[-1], log.y[-1], log.phi[-1], log.q[-1])
    full = robot.full_configuration(final, wheel_angles=(left, right))
    print(f"full model: nq = {full.shape[0]} (reduced model nq = {robot.model.nq})")

    if not args.no_viz:
        from wmm_pin.viz.meshcat_view import export_html
        from wmm_pin.viz.tracking_figures import write_tracking_figures

        for path in write_tracking_figures(robot, log, Path(args.out), "TIAGo"):
            print("wrote", path)
        # a self-contained Meshcat animation of the run (open it in a browser)
        print("wrote", export_html(robot, log, Path(args.out) / "tiago.html"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
