"""``wmm view LOG.npz``: replay a saved run in Meshcat or export it as an HTML animation."""

from __future__ import annotations

import argparse

from wmm_pin.cli._robot_flags import add_robot_flags, from_urdf_options
from wmm_pin.cli._view import add_view_arguments, check_view_arguments, show


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``view`` subcommand."""
    parser = sub.add_parser(
        "view",
        help="replay a saved run (.npz) in Meshcat or write it as an HTML animation",
        description="Replay a run saved with Log.save_npz. Without --html, --view is implied.",
    )
    parser.add_argument("log", help="the .npz file written by Log.save_npz")
    parser.add_argument(
        "--urdf",
        metavar="ROBOT",
        default=None,
        help="the robot: a URDF file, a shipped name or an example-robot-data name (default: "
        "the robot of the experiment the log records, else the URDF it names)",
    )
    add_robot_flags(parser)
    add_view_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the log and its robot, then view and/or export."""
    import os
    from pathlib import Path

    from wmm_pin.cli._output import check_distinct, check_output
    from wmm_pin.errors import InvalidParameter
    from wmm_pin.log import Log

    check_output("--html", args.html)
    check_distinct({"--html": args.html}, {"log": args.log, "--urdf": args.urdf})
    check_view_arguments(args)
    path = Path(args.log)
    if not os.path.isfile(path):  # False, not OSError, for a name too long
        raise InvalidParameter("log", f"no such file: {path}")
    try:
        log = Log.load_npz(path)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidParameter(
            "log", f"{path} is not a log written by Log.save_npz ({exc})"
        ) from None
    robot = _robot(args, log, path)
    if not args.html:
        args.view = True
    show(args, [robot], [log])
    return 0


def _robot(args: argparse.Namespace, log, path):
    """``--urdf`` with the robot flags, else the robot of the log's experiment or URDF."""
    from wmm_pin.arms import resolve_robot
    from wmm_pin.errors import InvalidParameter
    from wmm_pin.experiments.robots import build_robot
    from wmm_pin.robot import WMM
    from wmm_pin.wheels import refuse_wheel_locks

    options = from_urdf_options(args)
    experiment = log.meta.get("experiment")
    if args.urdf is None and not options and isinstance(experiment, dict):
        from wmm_pin.experiments import experiment_from_dict

        if experiment.get("kind") in ("scenario", "track"):
            return build_robot(experiment_from_dict(experiment))
    urdf = args.urdf or log.meta.get("urdf")
    if not urdf:
        raise InvalidParameter("urdf", f"{path} does not name its robot's URDF; pass --urdf")
    robot = WMM.from_urdf(resolve_robot(urdf), **options)
    refuse_wheel_locks(robot.wheels, options.get("locked"), "--lock")
    return robot
