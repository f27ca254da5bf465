"""Four robots with the project's compact arm carry a table top, one with slower wheels.

The rear-left robot's wheels are limited to half the others' speed: the coordinator slows the
table's timing law so that the team moves no faster than that robot, and the internal forces
stay small. Run it:

    python examples/team_four_carry_table.py              # figures into out/team_four_carry_table
    python examples/team_four_carry_table.py --no-slowing # the same without slowing: forces rise
    python examples/team_four_carry_table.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse

from multi import (
    DecentralisedCoordinator,
    ObjectTrajectory,
    Payload,
    SCurvePath,
    SlowingLaw,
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
    parser.add_argument("--no-slowing", action="store_true", help="never slow the table")
    parser.add_argument("--out", default="out/team_four_carry_table", help="output folder")
    args = parser.parse_args(argv)

    # 1. Four compact arms; robot 1 (rear left) with half the wheel speed limit.
    limits = (4.8, 2.4, 4.8, 4.8)
    robots = [WMM.mount("compact_arm", max_wheel_speed=limit) for limit in limits]

    # 2. A 1.6 m x 1.0 m table top held at its four corners.
    table = Payload.table(1.6, 1.0)
    height = float(ee_position(robots[0], robots[0].ready_state())[2])

    # 3. The S-curve with a 90 degree turn; the grasps are springs of 1e4 N/m.
    team = Team(robots, table, ObjectTrajectory(SCurvePath(5.0, 0.6), height), stiffness=1e4)

    # 4. The coordinator slows the timing law when a robot nears a limit (unless told not to).
    coordinator = DecentralisedCoordinator(
        team, slowing=SlowingLaw(enabled=not args.no_slowing), period=0.01
    )
    log = simulate_team(team, coordinator, dt=0.01, duration=args.duration)

    # 5. The figures: min_time_scale below 1 says the team slowed down for robot 1.
    for key, value in team_metrics(log).items():
        print(f"{key:32s} {value}")

    # 6. Figures.
    if not args.no_viz:
        from multi.figures import write_team_figures

        for path in write_team_figures(team, log, args.out, "Four robots carry a table"):
            print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
