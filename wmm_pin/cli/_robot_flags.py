"""The robot flags every command that loads a robot shares, made from the ``[robot]`` keys.

One flag per option of :meth:`~wmm_pin.robot.WMM.from_urdf`
(:data:`~wmm_pin.experiments.schema.ROBOT_OPTIONS`), named like its key with dashes:
``--ee-frame``, ``--wheel-joints LEFT RIGHT``, ``--left-wheels J...``, ``--right-wheels J...``,
``--wheel-radius``, ``--half-track``, ``--max-wheel-speed``, ``--track-multiplier``, and
``--lock NAME=VALUE`` (repeatable) for ``locked``. :func:`robot_values` gives the dotted
``robot.KEY`` values of an experiment, :func:`from_urdf_options` the keywords of a direct load
(``wmm inspect``, ``wmm view``), checked by the keys' own types.
"""

from __future__ import annotations

import argparse
from typing import Any

from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.schema import ROBOT_OPTIONS, Key
from wmm_pin.experiments.values import Names

#: The flag of each option whose flag is not its key's name with dashes.
FLAG_NAMES = {"locked": "--lock"}
#: Metavariables of the list flags.
METAVARS: dict[str, Any] = {"wheel_joints": ("LEFT", "RIGHT"), "locked": "NAME=VALUE"}


def flag(key: Key) -> str:
    """The flag of a ``[robot]`` option key."""
    return FLAG_NAMES.get(key.name, "--" + key.name.replace("_", "-"))


def add_robot_flags(parser: argparse.ArgumentParser, exclude: tuple[str, ...] = ()) -> None:
    """Add a flag for every ``[robot]`` option not in ``exclude`` (all default to unset)."""
    group = parser.add_argument_group("robot options (the [robot] keys, WMM.from_urdf's options)")
    for key in ROBOT_OPTIONS:
        if key.name in exclude:
            continue
        options: dict[str, Any] = {"dest": f"robot_{key.name}", "default": None}
        options["help"] = key.doc + (f" [{key.unit}]" if key.unit else "")
        if key.name == "locked":
            options.update(action="append", metavar=METAVARS["locked"])
        elif isinstance(key.type, Names):
            options.update(nargs=key.type.size or "+", metavar=METAVARS.get(key.name, "JOINT"))
        elif key.name != "ee_frame":
            options["type"] = float
        else:
            options["metavar"] = "FRAME"
        group.add_argument(flag(key), **options)


def _given(args: argparse.Namespace) -> dict[str, Any]:
    """The robot flags given, by option name (``--lock`` pairs parsed into a table)."""
    given: dict[str, Any] = {}
    for key in ROBOT_OPTIONS:
        value = getattr(args, f"robot_{key.name}", None)
        if value is None:
            continue
        if key.name == "locked":
            value = dict(_lock(item) for item in value)
        given[key.name] = list(value) if isinstance(value, list) else value
    return given


def _lock(item: str) -> tuple[str, float]:
    name, sep, value = item.partition("=")
    try:
        if not sep or not name.strip():
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise InvalidParameter("--lock", "expected NAME=VALUE with a number") from None


def robot_values(args: argparse.Namespace) -> tuple[dict[str, object], dict[str, str]]:
    """The robot flags given as ``robot.KEY`` values, and the flag to name in an error."""
    given = _given(args)
    keys = {key.name: key for key in ROBOT_OPTIONS}
    values = {f"robot.{name}": value for name, value in given.items()}
    labels = {f"robot.{name}": flag(keys[name]) for name in given}
    return values, labels


def from_urdf_options(args: argparse.Namespace) -> dict[str, Any]:
    """The robot flags given as keywords of :meth:`WMM.from_urdf`, checked by their keys.

    Raises:
        InvalidParameter: A value its key refuses, named by the flag.
    """
    keys = {key.name: key for key in ROBOT_OPTIONS}
    return {
        name: keys[name].type.check(value, flag(keys[name])) for name, value in _given(args).items()
    }
