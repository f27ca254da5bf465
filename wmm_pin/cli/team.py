"""``wmm team``: several WMMs carry one object along a path.

From flags, or from a team experiment file (``--config``; flags given on the command line win);
see ``docs/experiments.md`` for the file and :mod:`wmm_pin.experiments.team` for the run. The
perturbation flags set one value for every robot (a file can give one per robot); the robot
flags (``--robot``, ``--base``, ``--ee-frame``, the wheel options) describe every member.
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
    ("--robots", "robots", "team.robots"),
    ("--robot", "robot", "robot.urdf"),
    ("--base", "base", "robot.base"),
    ("--payload", "payload", "payload.kind"),
    ("--path", "path", "path.kind"),
    ("--max-wheel-speed", "max_wheel_speed", "team.max_wheel_speed"),
    ("--stiffness", "stiffness", "team.stiffness"),
    ("--speed", "speed", "path.speed"),
    ("--initial-error", "initial_error", "sim.initial_error"),
    ("--dt", "dt", "sim.dt"),
    ("--duration", "duration", "sim.duration"),
    ("--plant", "plant", "sim.plant"),
)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``team`` subcommand."""
    parser = sub.add_parser("team", help="several WMMs carry one object (coordinated tracking)")
    parser.add_argument("--config", metavar="FILE", help="team experiment file (TOML)")
    parser.add_argument("--robots", type=int, help="number of robots")
    parser.add_argument(
        "--arm", help="arm of every robot, or a comma-separated list (one per robot)"
    )
    parser.add_argument(
        "--robot", metavar="ROBOT", help="a complete mobile manipulator for every member: a URDF "
        "file, a shipped name or an example-robot-data name (not with --arm)",
    )  # fmt: skip
    parser.add_argument("--base", metavar="URDF", help="base URDF the arms are mounted on")
    parser.add_argument("--payload", help="bar, plate or table")
    parser.add_argument("--path", help="s-curve or line")
    parser.add_argument("--centralised", action="store_true", help="one QP over all robots")
    parser.add_argument("--no-slowing", action="store_true", help="never slow the timing law")
    parser.add_argument("--max-wheel-speed", type=float, help="wheel speed limit [rad/s]")
    parser.add_argument("--stiffness", type=float, help="grasp spring stiffness [N/m]")
    parser.add_argument("--speed", type=float, help="object cruise speed [m/s]")
    parser.add_argument("--initial-error", type=float, help="move each base this far [m]")
    parser.add_argument("--dt", type=float, help="control and simulation step [s]")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    add_robot_flags(parser, exclude=("max_wheel_speed",))
    add_plant_flag(parser)
    add_collision_flags(parser)
    add_output_arguments(parser)
    add_sim_flags(parser)
    parser.set_defaults(func=run)


def experiment_from_args(args: argparse.Namespace):
    """The experiment of ``--config`` (or the defaults) with the flags given applied."""
    from wmm_pin.experiments import experiment_from_dict, load_experiment

    if args.config:
        exp = load_experiment(args.config, "team", plant=args.plant)
    else:
        exp = experiment_from_dict({}, "team")
    values, labels = flag_values(args, FLAGS + COLLISION_FLAGS)
    robot, robot_labels = robot_values(args)
    values.update(robot)
    labels.update(robot_labels)
    if args.robot is not None and args.arm is None:
        values["team.arm"] = None  # a complete robot replaces the file's arms
    if args.arm is not None:
        arms = [a.strip() for a in args.arm.split(",")]
        values["team.arm"] = arms if len(arms) > 1 else arms[0]
        labels["team.arm"] = "--arm"
    if args.centralised:
        values["coordinator.mode"] = "centralised"
    if args.no_slowing:
        values["coordinator.slowing"] = False
    return exp.updated(values, labels)


def run(args: argparse.Namespace) -> int:
    """Run the experiment and write what the flags ask for; print a summary."""
    exp = experiment_from_args(args)
    return execute(exp, args, label_of(exp))
