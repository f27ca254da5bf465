"""``wmm view LOG.npz``: replay a saved run in Meshcat or export it as an HTML animation."""

from __future__ import annotations

import argparse

from wmm_pin.cli._view import add_view_arguments, show


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand."""
    parser = sub.add_parser(
        "view",
        help="replay a saved run (.npz) in Meshcat or write it as an HTML animation",
        description="Replay a run saved with Log.save_npz. Without --html, --view is implied.",
    )
    parser.add_argument("log", help="the .npz file written by Log.save_npz")
    parser.add_argument(
        "--urdf", default=None, help="the robot's URDF (default: the one the log names)"
    )
    parser.add_argument("--ee-frame", default=None, help="end-effector frame (default: detected)")
    add_view_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the log and its robot, then view and/or export."""
    from pathlib import Path

    from wmm_pin.errors import InvalidParameter
    from wmm_pin.log import Log
    from wmm_pin.robot import WMM

    path = Path(args.log)
    if not path.is_file():
        raise InvalidParameter("log", f"no such file: {path}")
    try:
        log = Log.load_npz(path)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidParameter(
            "log", f"{path} is not a log written by Log.save_npz ({exc})"
        ) from None
    urdf = args.urdf or log.meta.get("urdf")
    if not urdf:
        raise InvalidParameter("urdf", f"{path} does not name its robot's URDF; pass --urdf")
    robot = WMM.from_urdf(urdf, ee_frame=args.ee_frame)
    if not args.html:
        args.view = True
    show(args, [robot], [log])
    return 0
