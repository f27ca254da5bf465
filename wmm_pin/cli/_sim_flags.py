"""The perturbation flags every run command shares, made from the schema's ``[sim]`` keys.

One flag per key of :data:`wmm_pin.experiments.schema.PERTURBATIONS`: ``--slip`` sets
``sim.slip``, ``--disturbance AV AW`` sets ``sim.disturbance``, ``--odometry-ticks N`` sets
``sim.odometry_ticks`` and so on, with the key's type, unit and doc. A command adds them with
:func:`add_sim_flags` and turns the flags given into dotted values with :func:`sim_values`;
errors about those keys then name the flag (:func:`flag_labels`).
"""

from __future__ import annotations

import argparse

from wmm_pin.experiments.schema import PERTURBATIONS, PLANTS, Key
from wmm_pin.experiments.values import Choice, Flag, Integer, Numbers

#: Metavariables of the vector flags.
METAVARS = {"disturbance": ("AV", "AW"), "pose_noise": ("SX", "SY", "SPHI")}


def flag(key: Key) -> str:
    """The flag of a ``[sim]`` key: ``--`` and the name with dashes."""
    return "--" + key.name.replace("_", "-")


def _help(key: Key) -> str:
    return key.doc + (f" [{key.unit}]" if key.unit else "")


def add_plant_flag(parser: argparse.ArgumentParser) -> None:
    """``--plant {kinematic,mujoco}``: sets ``sim.plant`` (unset: the file's, else kinematic)."""
    parser.add_argument(
        "--plant", choices=PLANTS, default=None,
        help="the plant: the exact kinematic model (default) or the robot in MuJoCo "
        "(pip install 'wmm-pin[physics]'; settings in the file's [physics] table)",
    )  # fmt: skip


def add_sim_flags(parser: argparse.ArgumentParser, exclude: tuple[str, ...] = ()) -> None:
    """Add a flag for every perturbation key not in ``exclude`` (all default to unset)."""
    group = parser.add_argument_group("perturbations and sensing (the [sim] keys)")
    for key in PERTURBATIONS:
        if key.name in exclude:
            continue
        kind = key.type
        options: dict = {"dest": f"sim_{key.name}", "default": None, "help": _help(key)}
        if isinstance(kind, Flag):
            options["action"] = argparse.BooleanOptionalAction
        elif isinstance(kind, Numbers):
            options.update(type=float, nargs=kind.size, metavar=METAVARS.get(key.name))
        elif isinstance(kind, Choice):
            options["choices"] = kind.options
        else:
            options["type"] = int if isinstance(kind, Integer) else float
        group.add_argument(flag(key), **options)


def sim_values(args: argparse.Namespace) -> dict[str, object]:
    """The perturbation flags given, as dotted ``sim.KEY`` values."""
    values = {}
    for key in PERTURBATIONS:
        value = getattr(args, f"sim_{key.name}", None)
        if value is not None:
            values[f"sim.{key.name}"] = list(value) if isinstance(value, list) else value
    return values


def flag_labels(args: argparse.Namespace) -> dict[str, str]:
    """``{"sim.KEY": "--flag"}`` for the perturbation flags given."""
    return {
        f"sim.{key.name}": flag(key)
        for key in PERTURBATIONS
        if getattr(args, f"sim_{key.name}", None) is not None
    }


def flag_values(
    args: argparse.Namespace, flags: tuple[tuple[str, str, str], ...]
) -> tuple[dict[str, object], dict[str, str]]:
    """The experiment values of the flags given, and what to call each key in an error.

    Args:
        args: The parsed arguments.
        flags: The command's own flags, as (flag, dest, dotted key); the perturbation flags
            are added.

    Returns:
        ``({"sim.dt": 0.002, ...}, {"sim.dt": "--dt", ...})``.
    """
    values, labels = sim_values(args), flag_labels(args)
    for name, dest, key in flags:
        value = getattr(args, dest)
        if value is not None:
            values[key] = list(value) if isinstance(value, list) else value
            labels[key] = name
    return values, labels


#: The collision flags of ``wmm track`` and ``wmm team``: (flag, dest, key).
COLLISION_FLAGS = (
    ("--scene", "scene", "collisions.scene"),
    ("--no-avoidance", "avoidance", "collisions.avoidance"),
)


def add_collision_flags(parser: argparse.ArgumentParser) -> None:
    """``--scene FILE`` and ``--no-avoidance``."""
    parser.add_argument(
        "--scene", metavar="FILE", help="scene file of static obstacles ([[obstacles]] tables)"
    )
    parser.add_argument(
        "--no-avoidance", dest="avoidance", action="store_const", const=False, default=None,
        help="no distance dampers (the distances are still measured and reported)",
    )  # fmt: skip
