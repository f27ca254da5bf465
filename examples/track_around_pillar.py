"""A Panda on the base follows a straight end-effector line past a pillar its base would hit.

The line runs 2 m ahead along the base's heading; the pillar (0.1 m radius) stands 0.25 m to
the side of it, clear of the arm but in the way of the base's left wheel. With avoidance the
distance dampers of the task-space QP keep every shape of the robot at least 5 cm off the
pillar, and the base steers round it while the arm keeps the end effector near the line;
``--no-avoidance`` shows the collision they prevent. Run it:

    python examples/track_around_pillar.py                 # figures into out/track_around_pillar
    python examples/track_around_pillar.py --no-avoidance
    python examples/track_around_pillar.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse

import numpy as np

from controllers.distance_limit import CollisionAvoidance
from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM
from wmm_pin.ee_paths import line
from wmm_pin.experiments.collisions import clearance, clearance_series
from wmm_pin.kinematics import ee_position
from wmm_pin.scene import Obstacle, Scene
from wmm_pin.sim import simulate


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--no-avoidance", action="store_true", help="no distance dampers")
    parser.add_argument("--out", default="out/track_around_pillar", help="output folder")
    args = parser.parse_args(argv)

    # 1. The Panda on the shipped base, in its ready posture at the origin.
    robot = WMM.mount("panda")
    state = robot.ready_state()

    # 2. The scene: one pillar beside the line, in the base's way (examples/pillar.toml).
    scene = Scene((Obstacle("cylinder", (0.1, 1.2), (1.2, 0.25, 0.6), name="pillar"),))

    # 3. The path: 2 m straight ahead of the end effector, rest to rest at 0.2 m/s.
    start = ee_position(robot, state)
    path = line(start, start + np.array([2.0, 0.0, 0.0]), speed=0.2, accel=0.2, jerk=1.0)

    # 4. The task-space tracker with the distance dampers (disabled: measured, not avoided).
    avoidance = CollisionAvoidance(robot, scene, enabled=not args.no_avoidance)
    tracker = TaskSpaceTracker(robot, avoidance=avoidance)
    duration = path.duration + 1.0 if args.duration is None else args.duration
    log = simulate(robot, tracker, path, duration=duration, dt=0.01, initial_state=state)

    # 5. The clearance at every step (every shape of the robot against the pillar), and the
    #    end-effector error where the path is clear (no shape within the influence distance
    #    d_i, so no damper in the QP) and overall.
    measured = clearance([robot], [log], scene, every=1)
    clear = np.asarray(measured["obstacle_distance"]) >= avoidance.gains.influence_distance
    print(f"avoidance {'off' if args.no_avoidance else 'on'}: {log.steps} steps")
    print(
        f"min distance to the pillar {measured['min_obstacle_distance_m']:.4f} m "
        f"(d_s = {avoidance.gains.safety_distance} m); collisions {measured['collisions']}"
    )
    print(f"end-effector error: max {log.ee_error[clear].max():.2e} m where the path is clear, "
          f"{log.ee_error.max():.3f} m over the run")  # fmt: skip

    # 6. The distance-over-time figure.
    if not args.no_viz:
        from wmm_pin.viz.clearance_figure import write_clearance_figure

        for path_written in write_clearance_figure(
            clearance_series(measured), avoidance.gains.safety_distance, args.out, "pillar"
        ):
            print("wrote", path_written)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
