"""``wmm demo``: the paper's robot and scenarios (what ``make demo`` runs)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    parser = sub.add_parser("demo", help="the paper's robot and scenarios")
    parser.add_argument("--out", default="out", help="output folder")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the paper robot's summary and the base poses of Tables 1 and 2."""
    from wmm_pin.kinematics import base_pose_for, ee_position
    from wmm_pin.robot import WMM
    from wmm_pin.scenarios import SCENARIOS

    robot = WMM.paper()
    print(robot.summary())
    print("frames      " + ", ".join(robot.frame_names))
    for scen in SCENARIOS.values():
        for label, posture in (("start", scen.start), ("goal", scen.goal)):
            state = base_pose_for(robot, posture.ee_xy, posture.phi, posture.q)
            ee = ee_position(robot, state)
            print(
                f"scenario {scen.name} {label:<5} base ({state.x:+.6f}, {state.y:+.6f}, "
                f"{state.phi:+.6f})  ee ({ee[0]:+.6f}, {ee[1]:+.6f}, {ee[2]:.3f})"
            )
    return 0
