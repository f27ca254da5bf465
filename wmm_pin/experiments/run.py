"""Running an experiment of any kind, from Python or a sweep's worker."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from wmm_pin.experiments.experiment import Experiment, experiment_from_dict
from wmm_pin.experiments.result import Result, TeamResult, json_metrics


def run_experiment(
    exp: Experiment, progress: Callable[[int, int], None] | None = None
) -> Result | TeamResult:
    """Build and simulate ``exp``; return the robot (or team), the log and the metrics.

    Args:
        exp: The experiment (:func:`~wmm_pin.experiments.load_experiment`).
        progress: Called as ``progress(k, N)`` during the run.

    Raises:
        WmmError: A robot, trajectory or team that cannot be built, or a run that stops
            (:class:`~wmm_pin.errors.SimulationError`).
    """
    if exp.kind == "team":
        from wmm_pin.experiments.team import run_team

        return run_team(exp, progress)
    if exp.kind == "track":
        from wmm_pin.experiments.track import run_track

        return run_track(exp, progress)
    from wmm_pin.experiments.scenario import run_scenario

    return run_scenario(exp, progress)


def run_point(tables: Mapping[str, Any]) -> dict[str, Any]:
    """Run one experiment given as its tables; return its metrics as JSON data.

    The function a sweep sends to its workers (a module-level function, so it pickles).
    """
    return json_metrics(run_experiment(experiment_from_dict(tables)).metrics)
