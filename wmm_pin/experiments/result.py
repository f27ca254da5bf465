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
    """The outcome of :func:`~wmm_pin.experiments.run_experiment`.

    Attributes:
        experiment: What was run.
        robots: The robot (one for a scenario or track run, every member for a team).
        log: The run's :class:`~wmm_pin.log.Log` (a :class:`~multi.team_log.TeamLog` for a
            team).
        metrics: The run's figures: :func:`wmm_pin.metrics.metrics` for a scenario,
            :func:`wmm_pin.tracking.tracking_figures` for a track,
            :func:`multi.team_log.team_metrics` for a team.
        trajectory: The reference the robot tracked (the object's trajectory for a team).
        team: The team of a team run (``None`` otherwise).
    """

    experiment: Experiment
    robots: tuple[WMM, ...]
    log: Log | TeamLog
    metrics: dict[str, Any]
    trajectory: Trajectory | Any
    team: Team | None = None

    @property
    def robot(self) -> WMM:
        """The (first) robot."""
        return self.robots[0]


def json_metrics(value: Any) -> Any:
    """``value`` with every non-finite float as ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_metrics(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_metrics(v) for v in value]
    return value
