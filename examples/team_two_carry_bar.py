"""Two Pandas on diff-drive bases carry a 1.2 m bar along a 5 m S-curve, turning it by 90 degrees.

Each robot tracks its grasp with its own task-space tracker (decentralised); the coordinator
estimates the bar's pose from the two grasps and keeps them consistent. Run it:

    python examples/team_two_carry_bar.py      # figures into out/team_two_carry_bar
    python examples/team_two_carry_bar.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse
import math

from multi import (
    DecentralisedCoordinator,
    ObjectTrajectory,
    Payload,
    SCurvePath,
    Team,
    simulate_team,
    team_metrics,
)
from wmm_pin import WMM
from wmm_pin.kinematics import ee_position


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--out", default="out/team_two_carry_bar", help="output folder")
    args = parser.parse_args(argv)

    # 1. Two Pandas on the shipped mobile base; wheels limited to 4.8 rad/s (0.48 m/s).
    robots = [WMM.mount("panda", max_wheel_speed=4.8) for _ in range(2)]

    # 2. The bar: grasps 5 cm in from each end, carried at the Panda's ready end-effector height.
    bar = Payload.bar(1.2)
    height = float(ee_position(robots[0], robots[0].ready_state())[2])

    # 3. Its motion: a 5 m S-curve (lane change of about 1.4 m) while the bar turns by 90
    #    degrees, rest to rest at 0.25 m/s.
    trajectory = ObjectTrajectory(SCurvePath(5.0, 0.6), height, turn=math.pi / 2, speed=0.25)

    # 4. The team: start-up places each base with the inverse posture map so that its end
    #    effector sits on its grasp.
    team = Team(robots, bar, trajectory)
    for robot, state, name in zip(team.robots, team.start, team.grasp_names, strict=True):
        print(f"{robot.name} holds {name}: base at ({state.x:.3f}, {state.y:.3f}), phi {state.phi}")

    # 5. Coordinate and simulate (10 ms steps); grasps are 1e4 N/m springs.
    coordinator = DecentralisedCoordinator(team, period=0.01)
    log = simulate_team(team, coordinator, dt=0.01, duration=args.duration)

    # 6. The figures: object errors, grasp consistency and internal forces, time scale.
    for key, value in team_metrics(log).items():
        print(f"{key:32s} {value}")

    # 7. Figures: paths, errors and time scale, internal forces.
    if not args.no_viz:
        from multi.figures import write_team_figures

        for path in write_team_figures(team, log, args.out, "Two Pandas carry a bar"):
            print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
