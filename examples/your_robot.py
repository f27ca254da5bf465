"""Your robot, as its makers publish it: inspect the URDF, load it, track a circle.

The robot is Clearpath's Husky with a UR5 (the xacro output kept in
``tests/fixtures/robots/husky_ur5/``): four wheels, skid steer, a root link 13 cm above the
ground, no wheel velocity limits, no meshes on disk. ``wmm inspect`` says what it reads off the
file and where from; the options it names are the same in Python, on the command line
(``--track-multiplier``) and in an experiment file (``[robot] track_multiplier``). Run it:

    python examples/your_robot.py
    python examples/your_robot.py --no-viz --duration 5
    python examples/your_robot.py --urdf path/to/your_robot.urdf --ee-frame tool0
"""

from __future__ import annotations

import argparse
from pathlib import Path

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM
from wmm_pin.arms import resolve_robot
from wmm_pin.ee_paths import circle
from wmm_pin.experiments.robots import start_state
from wmm_pin.inspection import inspect_urdf
from wmm_pin.kinematics import ee_position
from wmm_pin.sim import simulate
from wmm_pin.tracking import tracking_figures

HUSKY = Path(__file__).resolve().parents[1] / "tests/fixtures/robots/husky_ur5/husky_ur5.urdf"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", default=str(HUSKY), help="a URDF file or a robot name")
    parser.add_argument("--ee-frame", default=None, help="end-effector frame (default: detected)")
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--out", default="out/your_robot", help="output folder")
    args = parser.parse_args(argv)

    # 1. What wmm-pin reads off the file, and from where (`wmm inspect FILE` prints the same,
    #    with the whole tree first). Clearpath's own controller turns this base as if its
    #    track were 1.875 times wider (husky_control/config/control.yaml): say so.
    urdf = resolve_robot(args.urdf)
    options = {"track_multiplier": 1.875} if urdf == HUSKY else {}
    report = inspect_urdf(urdf, ee_frame=args.ee_frame, **options)
    print(report[report.index("wheel joint candidates") :])

    # 2. Load it. The base frame sits on the ground under the axle centre; the root link hangs
    #    from it at robot.root_to_base, so world poses are those of the published file.
    robot = WMM.from_urdf(urdf, args.ee_frame, **options)
    print(f"root link in the base frame: {robot.root_to_base[:3, 3]} m")

    # 3. A 0.5 m circle at 0.2 m/s from the end effector's start (arm joints mid-range).
    state = start_state(robot)
    path = circle(ee_position(robot, state), radius=0.5, heading=-1.5708, speed=0.2)

    # 4. Track it with the task-space QP; the wheel limit (no <limit> in this URDF: the default
    #    0.5 m/s at the rim) is one of its constraints, and the figures name it.
    duration = args.duration or path.duration + 3.0
    tracker = TaskSpaceTracker(robot, period=0.01)
    log = simulate(robot, tracker, path, duration=duration, dt=0.01, initial_state=state)
    for key, value in tracking_figures(robot, log, settle_from=min(5.0, duration)).items():
        print(f"{key:32s} {value}")

    if not args.no_viz:
        from wmm_pin.viz.tracking_figures import write_tracking_figures

        for written in write_tracking_figures(robot, log, Path(args.out), robot.name):
            print("wrote", written)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
