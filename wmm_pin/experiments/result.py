"""What a run of an experiment produced."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from wmm_pin.log import Log
from wmm_pin.robot import WMM

if TYPE_CHECKING:
    from multi.team import Team
    from multi.team_log import TeamLog
    from wmm_pin.experiments.experiment import Experiment
    from wmm_pin.reference import Trajectory


@dataclass(frozen=True)
class Result:
    """The outcome of a scenario or track run (:func:`~wmm_pin.experiments.run_experiment`).

    Attributes:
        experiment: What was run.
        robots: The robot, as a one-tuple (as a team's result has every member).
        log: The run's log.
        metrics: The run's figures: :func:`wmm_pin.metrics.metrics` for a scenario,
            :func:`wmm_pin.tracking.tracking_figures` for a track.
        trajectory: The reference the robot tracked (a
            :class:`~wmm_pin.trajectory.PostureTrajectory` for a scenario, an
            :class:`~wmm_pin.ee_paths.EETrajectory` for a track).
    """

    experiment: Experiment
    robots: tuple[WMM, ...]
    log: Log
    metrics: dict[str, Any]
    trajectory: Trajectory

    @property
    def robot(self) -> WMM:
        """The robot."""
        return self.robots[0]


@dataclass(frozen=True)
class TeamResult:
    """The outcome of a team run (:func:`~wmm_pin.experiments.run_experiment`).

    Attributes:
        experiment: What was run.
        team: The team (its robots, payload and object trajectory).
        log: The run's log.
        metrics: :func:`multi.team_log.team_metrics`.
    """

    experiment: Experiment
    team: Team
    log: TeamLog
    metrics: dict[str, Any]

    @property
    def robots(self) -> tuple[WMM, ...]:
        """Every member."""
        return tuple(self.team.robots)


def json_metrics(value: Any) -> Any:
    """``value`` with every non-finite float as ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_metrics(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_metrics(v) for v in value]
    return value
