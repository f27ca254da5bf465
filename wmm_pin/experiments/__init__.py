"""Experiments: files that describe whole runs, and the runs they describe.

The composition layer of wmm-pin (with the command line, the only package that imports
``controllers`` and ``multi``). An experiment file (TOML) holds everything a run needs; its
sections and keys are declared once in :mod:`wmm_pin.experiments.schema` and documented in
``docs/experiments.md``::

    from wmm_pin.experiments import load_experiment, run_experiment

    exp = load_experiment("examples/team_halved_wheels.toml")
    exp = exp.updated({"sim.duration": 2.0, "sim.slip": 0.05})
    result = run_experiment(exp)
    print(result.metrics)

Three kinds of run: ``scenario`` (the paper's manoeuvre, sliding-mode tracked), ``track`` (an
end-effector path, task-space tracked) and ``team`` (several robots carrying one object);
:mod:`wmm_pin.experiments.sweep_file` reads sweep files, whose runs are experiments too.
"""

from wmm_pin.experiments.experiment import (
    Experiment,
    PerRobot,
    experiment_from_dict,
    load_experiment,
)
from wmm_pin.experiments.result import Result, TeamResult
from wmm_pin.experiments.run import run_experiment, run_point
from wmm_pin.experiments.schema import KINDS, SCHEMAS

__all__ = [
    "KINDS",
    "SCHEMAS",
    "Experiment",
    "PerRobot",
    "Result",
    "TeamResult",
    "experiment_from_dict",
    "load_experiment",
    "run_experiment",
    "run_point",
]
