"""Sweep files: a base experiment, a grid and random ranges.

The grid and the ranges name parameters by dotted keys into the experiment's tables::

    [sweep]
    samples = 100           # runs per grid point
    seed = 1

    [experiment]            # the base experiment: the tables of an experiment file
    kind = "scenario"       # optional, as in an experiment file
    [experiment.scenario]
    name = "2"
    [experiment.sim]
    dt = 0.002

    [grid]                  # every combination
    "gains.gamma_y" = [4.0, 6.0]

    [random]                # [low, high], or a list of pairs for a vector
    "scenario.initial_error" = [[-0.4, 0.0], [-0.8, -0.4], [-0.2, 0.2]]
    "sim.disturbance" = [[0.0, 0.05], [0.0, 0.1]]

Every run's experiment is checked as an experiment file would be (no robot is loaded) when the
sweep is read; relative file names are found in the sweep file's folder.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from wmm_pin.config import read_toml
from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.experiment import experiment_from_dict, experiment_kind, resolve_file
from wmm_pin.experiments.keys import Schema
from wmm_pin.experiments.schema import NON_NEGATIVE, SCHEMAS, SWEEP, SWEEP_SECTIONS
from wmm_pin.sweep.build import Sweep


def load_sweep(path: str | Path) -> Sweep:
    """Read a sweep file (see the module docstring).

    Raises:
        InvalidParameter: The file is missing or not TOML, or a section, key, path or value is
            wrong (the message names it); a run's experiment error names the run too.
    """
    path = Path(path)
    return sweep_from_tables(read_toml(path, "sweep"), folder=path.parent)


def sweep_from_tables(data: Mapping[str, Any], *, folder: Path | None = None) -> Sweep:
    """The sweep of a sweep file's tables (``folder``: where relative file names are found).

    Raises:
        InvalidParameter: As :func:`load_sweep`.
    """
    tables: dict[str, dict[str, Any]] = {}
    for name, table in data.items():
        if name not in SWEEP_SECTIONS:
            valid = ", ".join(SWEEP_SECTIONS)
            raise InvalidParameter(name, f"unknown section; valid sections: {valid}")
        if not isinstance(table, Mapping):
            raise InvalidParameter(name, "expected a table")
        tables[name] = copy.deepcopy(dict(table))
    options = {k.name: k.default for k in SWEEP.keys}
    for name, value in tables.get("sweep", {}).items():
        options[name] = SWEEP.key(name).type.check(value, f"sweep.{name}")
    samples, seed = options["samples"], options["seed"]
    assert isinstance(samples, int) and isinstance(seed, int)  # checked as integers
    base = tables.get("experiment", {})
    grid = tables.get("grid", {})
    if folder is not None:
        _resolve_files(base, grid, folder)
    sweep = Sweep.build(
        base, grid=grid, ranges=tables.get("random", {}), samples=samples, seed=seed
    )
    check_sweep(sweep)
    return sweep


def _resolve_files(base: dict[str, Any], grid: dict[str, Any], folder: Path) -> None:
    """File names in the base experiment and on the grid, found in ``folder`` first."""
    try:
        schema = SCHEMAS[experiment_kind(base)]
    except InvalidParameter:
        return  # reported, naming the key, when the runs are checked
    for section, table in base.items():
        if isinstance(table, dict):
            for name, value in table.items():
                base[section][name] = _file(schema, f"{section}.{name}", value, folder)
    for dotted, values in grid.items():
        if isinstance(values, list):
            grid[dotted] = [_file(schema, dotted, v, folder) for v in values]


def _file(schema: Schema, dotted: str, value: object, folder: Path) -> object:
    try:
        key = schema.key(dotted)
    except InvalidParameter:
        return value
    return resolve_file(key, value, folder) if isinstance(value, str) else value


def check_sweep(sweep: Sweep) -> None:
    """Check every run's experiment tables as an experiment file (no robot is loaded).

    Raises:
        InvalidParameter: Naming the field, the run in its reason.
    """
    for run in sweep.runs:
        try:
            experiment_from_dict(copy.deepcopy(run.experiment))
        except InvalidParameter as exc:
            raise type(exc)(exc.field, f"in run {run.index}: {exc.reason}") from None


def scenario_sweep(
    name: str,
    *,
    sim: Mapping[str, Any] | None = None,
    initial_error_range: tuple[float, float, float] | None = None,
    disturbance: tuple[float, float] | None = None,
    samples: int = 100,
    seed: int = 0,
) -> Sweep:
    """Random runs of a paper scenario.

    Args:
        name: The scenario (``"1"`` or ``"2"``).
        sim: ``[sim]`` values of every run.
        initial_error_range: Each run's initial error is drawn uniformly within the
            scenario's own plus or minus these [m, m, rad].
        disturbance: Each run's disturbance amplitudes are drawn uniformly in [0, AV] m/s and
            [0, AW] rad/s.
        samples: Number of runs.
        seed: Seed of the draws and of each run's seed.

    Raises:
        InvalidParameter: A negative range (fields ``initial_error_range``, ``disturbance``),
            or a run's experiment is invalid (named by its key).
    """
    from wmm_pin.scenarios import scenario

    table = scenario(name)
    ranges: dict[str, Any] = {}
    if initial_error_range is not None:
        halves = [NON_NEGATIVE.check(v, f"initial_error_range[{i}]")
                  for i, v in enumerate(initial_error_range)]  # fmt: skip
        ranges["scenario.initial_error"] = [
            [centre - half, centre + half]
            for centre, half in zip(table.initial_error, halves, strict=True)
        ]
    if disturbance is not None:
        highs = [NON_NEGATIVE.check(v, f"disturbance[{i}]") for i, v in enumerate(disturbance)]
        ranges["sim.disturbance"] = [[0.0, high] for high in highs]
    base = {"scenario": {"name": name}, "sim": dict(sim or {})}
    sweep = Sweep.build(base, ranges=ranges, samples=samples, seed=seed)
    check_sweep(sweep)
    return sweep
