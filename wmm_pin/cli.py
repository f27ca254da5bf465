"""The ``wmm`` command line (the composition root: it may import every package)."""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from wmm_pin.errors import WmmError


def _cmd_inspect(args: argparse.Namespace) -> int:
    from wmm_pin.robot import WMM

    robot = WMM.from_urdf(args.urdf, ee_frame=args.ee_frame)
    print(robot.summary())
    print("frames      " + ", ".join(robot.frame_names))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wmm``."""
    parser = argparse.ArgumentParser(prog="wmm", description="Wheeled mobile manipulators.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True)

    inspect = sub.add_parser("inspect", help="print a summary of a robot URDF")
    inspect.add_argument("urdf", help="path to the .urdf file")
    inspect.add_argument("--ee-frame", default=None, help="end-effector frame (default: detected)")
    inspect.set_defaults(func=_cmd_inspect)

    demo = sub.add_parser("demo", help="the paper's robot and scenarios")
    demo.add_argument("--out", default="out", help="output folder")
    demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``wmm``; library errors become a one-line message and exit status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING)
    try:
        return args.func(args)
    except WmmError as exc:
        print(f"wmm: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wmm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
