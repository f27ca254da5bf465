"""Sweeps: many experiments run through any executor, streamed to a results folder, summarised.

:mod:`~wmm_pin.sweep.build` makes the runs (a grid, random samples, content ids),
:mod:`~wmm_pin.sweep.execute` runs them (resume, failed runs recorded, a broken pool stops the
sweep), :mod:`~wmm_pin.sweep.results` reads and summarises what they recorded. Sweep files are
read by :mod:`wmm_pin.experiments.sweep_file`; the function a worker runs is
:func:`wmm_pin.experiments.run_point`.
"""

from wmm_pin.errors import SweepInterrupted
from wmm_pin.sweep.build import (
    MAX_RUNS,
    Sweep,
    SweepRun,
    canonical_json,
    check_json,
    run_id,
    set_path,
)
from wmm_pin.sweep.execute import RunFunction, SweepOutcome, execute_run, run_sweep
from wmm_pin.sweep.results import (
    CONVERGENCE_KEYS,
    RESULTS_FILE,
    SWEEP_FILE,
    disturbance_amplitude,
    read_results,
    summarize,
)

__all__ = [
    "CONVERGENCE_KEYS",
    "MAX_RUNS",
    "RESULTS_FILE",
    "SWEEP_FILE",
    "RunFunction",
    "Sweep",
    "SweepInterrupted",
    "SweepOutcome",
    "SweepRun",
    "canonical_json",
    "check_json",
    "disturbance_amplitude",
    "execute_run",
    "read_results",
    "run_id",
    "run_sweep",
    "set_path",
    "summarize",
]
