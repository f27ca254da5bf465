"""A Panda, a UR5 and the project's compact arm carry a plate together (mixed arms).

The arms reach different heights in their ready postures: start-up moves each arm until its end
effector is at the plate's height, then places its base with the inverse posture map. Run it:

    python examples/team_three_carry_plate.py              # decentralised, figures into out/
    python examples/team_three_carry_plate.py --centralised
    python examples/team_three_carry_plate.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse

import numpy as np

from multi import (
    CentralisedCoordinator,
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
    parser.add_argument("--centralised", action="store_true", help="one QP over all robots")
    parser.add_argument("--out", default="out/team_three_carry_plate", help="output folder")
    args = parser.parse_args(argv)

    # 1. Three different arms on the shipped base (example-robot-data names and a shipped URDF).
    robots = [WMM.mount(arm, max_wheel_speed=4.8) for arm in ("panda", "ur5", "compact_arm")]

    # 2. A plate with three grasps on a 0.6 m circle, at the median of the arms' ready heights.
    plate = Payload.plate(0.6, 3)
    heights = [float(ee_position(r, r.ready_state())[2]) for r in robots]
    height = float(np.median(heights))
    print("ready end-effector heights", np.round(heights, 3).tolist(), "-> plate at", height)

    # 3. The S-curve with a 90 degree turn of the plate, and the team.
    team = Team(robots, plate, ObjectTrajectory(SCurvePath(5.0, 0.6), height))

    # 4. Decentralised (a task-space tracker per robot) or centralised (one QP for all).
    if args.centralised:
        coordinator = CentralisedCoordinator(team, period=0.01)
    else:
        coordinator = DecentralisedCoordinator(team, period=0.01)
    log = simulate_team(team, coordinator, dt=0.01, duration=args.duration)

    # 5. The figures: object errors, grasp consistency, internal forces, time scale (1: the
    #    team never had to slow down), and how often a wheel saturated.
    for key, value in team_metrics(log).items():
        print(f"{key:32s} {value}")

    # 6. Figures.
    if not args.no_viz:
        from multi.figures import write_team_figures

        for path in write_team_figures(team, log, args.out, "Panda, UR5 and compact arm"):
            print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
