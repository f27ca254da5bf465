"""``wmm run EXPERIMENT.toml``: any kind of experiment file (scenario, track, team)."""

from __future__ import annotations

import argparse

from wmm_pin.cli._report import add_output_arguments, execute, label_of
from wmm_pin.cli._sim_flags import add_plant_flag


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``run``."""
    run = sub.add_parser("run", help="run an experiment file (scenario, track or team)")
    run.add_argument("experiment", help="the .toml file (see docs/experiments.md)")
    add_plant_flag(run)
    add_output_arguments(run)
    run.set_defaults(func=run_file)


def run_file(args: argparse.Namespace) -> int:
    """Read the experiment file and run it."""
    from wmm_pin.experiments import load_experiment

    exp = load_experiment(args.experiment, plant=args.plant)
    return execute(exp, args, label_of(exp, args.experiment))
