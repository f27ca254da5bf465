"""``wmm inspect ROBOT``: what wmm-pin reads off a robot description, and what it lacks.

``ROBOT`` is a URDF file, a shipped name or an example-robot-data name. The report
(:func:`wmm_pin.inspection.inspect_urdf`) is printed for every well-formed URDF, usable as a
WMM or not; the exit status is non-zero only for a malformed file or a bad flag.
"""

from __future__ import annotations

import argparse

from wmm_pin.cli._robot_flags import add_robot_flags, from_urdf_options


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``inspect`` subcommand."""
    parser = sub.add_parser(
        "inspect",
        help="print what wmm-pin reads off a robot URDF and what it still needs",
        description="Print a robot description's tree, its wheel and end-effector candidates, "
        "the values read off it with their sources, and what is missing with the flag that "
        "supplies it.",
    )
    parser.add_argument(
        "urdf", metavar="ROBOT", help="a URDF file, a shipped name or an example-robot-data name"
    )
    add_robot_flags(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the report of :func:`~wmm_pin.inspection.inspect_urdf`."""
    from wmm_pin.arms import resolve_robot
    from wmm_pin.inspection import inspect_urdf

    print(inspect_urdf(resolve_robot(args.urdf), **from_urdf_options(args)))
    return 0
