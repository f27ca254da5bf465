"""``wmm track``: an arm on a base tracking an end-effector path with the task-space tracker.

From flags, or from a track experiment file (``--config``; flags given on the command line
win); see ``docs/experiments.md`` for the file and :mod:`wmm_pin.experiments.track` for the
paths.
"""

from __future__ import annotations

import argparse

from wmm_pin.cli._report import add_output_arguments, execute, label_of
from wmm_pin.cli._robot_flags import add_robot_flags, robot_values
from wmm_pin.cli._sim_flags import (
    COLLISION_FLAGS,
    add_collision_flags,
    add_plant_flag,
    add_sim_flags,
    flag_values,
)

#: Flags that set one experiment key each: (flag, dest, key).
FLAGS = (
    ("--base", "base", "robot.base"),
    ("--mount", "mount", "robot.mount"),
    ("--path", "path", "path.kind"),
    ("--radius", "radius", "path.radius"),
    ("--length", "length", "path.length"),
    ("--speed", "speed", "path.speed"),
    ("--heading", "heading", "path.heading"),
    ("--initial-error", "initial_error", "path.initial_error"),
    ("--dt", "dt", "sim.dt"),
    ("--duration", "duration", "sim.duration"),
    ("--plant", "plant", "sim.plant"),
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``track`` subcommand."""
    parser = sub.add_parser(
        "track", help="track an end-effector path with an arm on a base (task-space QP)"
    )
    parser.add_argument("--config", metavar="FILE", help="track experiment file (TOML)")
    parser.add_argument("--arm", help="example-robot-data name, arm URDF, 'compact_arm' or 'paper'")
    parser.add_argument(
        "--robot", metavar="ROBOT", help="a complete mobile manipulator: a URDF file, a shipped "
        "name or an example-robot-data name ('tiago')",
    )  # fmt: skip
    parser.add_argument("--base", metavar="URDF", help="base URDF (default: mobile_base)")
    parser.add_argument(
        "--mount", nargs=6, type=float, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="arm placement on the base's mount frame [m, rad]",
    )  # fmt: skip
    parser.add_argument("--path", help="line, circle or a CSV file of waypoints (offsets)")
    parser.add_argument("--radius", type=float, help="circle radius [m]")
    parser.add_argument("--length", type=float, help="line length [m]")
    parser.add_argument("--speed", type=float, help="cruise speed [m/s]")
    parser.add_argument("--heading", type=float, help="direction the path leaves in [rad]")
    parser.add_argument(
        "--initial-error", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
        help="the path starts this far from the end effector [m]",
    )  # fmt: skip
    parser.add_argument("--dt", type=float, help="control and simulation step [s]")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    add_robot_flags(parser)
    add_plant_flag(parser)
    add_collision_flags(parser)
    add_output_arguments(parser)
    add_sim_flags(parser)
    parser.set_defaults(func=run)


def experiment_from_args(args: argparse.Namespace):
    """The experiment of ``--config`` (or the defaults) with the flags given applied."""
    from wmm_pin.errors import InvalidParameter
    from wmm_pin.experiments import experiment_from_dict, load_experiment

    if args.config:
        exp = load_experiment(args.config, "track", plant=args.plant)
    else:
        exp = experiment_from_dict({}, "track")
    values, labels = flag_values(args, FLAGS + COLLISION_FLAGS)
    robot, robot_labels = robot_values(args)
    values.update(robot)
    labels.update(robot_labels)
    if args.robot is not None and args.arm is not None:
        raise InvalidParameter("--robot", "give --robot (a whole robot) or --arm, not both")
    if args.robot is not None:
        values.update({"robot.urdf": args.robot, "robot.arm": None})
        labels["robot.urdf"] = "--robot"
    if args.arm is not None:
        values.update({"robot.arm": args.arm, "robot.urdf": None})
        labels["robot.arm"] = "--arm"
    return exp.updated(values, labels)


def run(args: argparse.Namespace) -> int:
    """Run the experiment and write what the flags ask for; print a summary."""
    exp = experiment_from_args(args)
    return execute(exp, args, label_of(exp))
