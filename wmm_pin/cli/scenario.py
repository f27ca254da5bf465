"""``wmm scenario {1,2}``: the paper's manoeuvres, tracked (flags mapped to an experiment)."""

from __future__ import annotations

import argparse

from wmm_pin.cli._report import add_output_arguments, execute
from wmm_pin.cli._robot_flags import add_robot_flags, robot_values
from wmm_pin.cli._sim_flags import add_plant_flag, add_sim_flags, flag_values

#: Encoder resolution used by ``--odometry`` when ``--ticks`` is not given.
DEFAULT_TICKS = 2048
#: Flags of this command that set one experiment key each: (flag, dest, key).
FLAGS = (
    ("--dt", "dt", "sim.dt"),
    ("--duration", "duration", "sim.duration"),
    ("--initial-error", "initial_error", "scenario.initial_error"),
    ("--plant", "plant", "sim.plant"),
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``scenario``."""
    parser = sub.add_parser("scenario", help="run one of the paper's scenarios (Tables 1, 2)")
    parser.add_argument("number", choices=("1", "2"), help="scenario number")
    add_plant_flag(parser)
    add_output_arguments(parser)
    parser.add_argument("--dt", type=float, help="simulation step [s] (default 0.001)")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    parser.add_argument(
        "--initial-error", nargs=3, type=float, metavar=("XE", "YE", "PHIE"),
        help="initial base error in the desired frame [m m rad]",
    )  # fmt: skip
    parser.add_argument(
        "--odometry", action="store_true", help="feed the controller odometry (--ticks per rev)"
    )
    parser.add_argument("--ticks", type=int, default=None, help="with --odometry")
    add_robot_flags(parser, exclude=("ee_frame",))  # the paper's robot: its ee_link
    add_sim_flags(parser)
    parser.set_defaults(func=run_scenario)


def run_scenario(args: argparse.Namespace) -> int:
    """Build the experiment from the flags and run it."""
    from wmm_pin.errors import InvalidParameter
    from wmm_pin.experiments import experiment_from_dict

    values, labels = flag_values(args, FLAGS)
    robot, robot_labels = robot_values(args)
    values.update(robot)
    labels.update(robot_labels)
    if args.ticks is not None and not args.odometry:
        raise InvalidParameter("--ticks", "needs --odometry (or give --odometry-ticks alone)")
    if args.odometry and "sim.odometry_ticks" not in values:
        values["sim.odometry_ticks"] = DEFAULT_TICKS if args.ticks is None else args.ticks
        labels["sim.odometry_ticks"] = "--ticks"
    exp = experiment_from_dict({"scenario": {"name": args.number}}, "scenario")
    return execute(exp.updated(values, labels), args, f"Scenario {args.number}")
