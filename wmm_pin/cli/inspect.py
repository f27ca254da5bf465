"""``wmm inspect URDF``: print a robot's model summary."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``inspect`` subcommand."""
    parser = sub.add_parser("inspect", help="print a summary of a robot URDF")
    parser.add_argument("urdf", help="path to the .urdf file")
    parser.add_argument("--ee-frame", default=None, help="end-effector frame (default: detected)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the URDF and print its summary and frames."""
    from wmm_pin.robot import WMM

    robot = WMM.from_urdf(args.urdf, ee_frame=args.ee_frame)
    print(robot.summary())
    print("frames      " + ", ".join(robot.frame_names))
    return 0
