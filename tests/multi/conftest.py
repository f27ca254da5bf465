"""Team runs shared by the team tests, each simulated once per test session."""

from __future__ import annotations

import pytest

from wmm_pin.experiments import experiment_from_dict, run_experiment

#: The keyword of ``team_run`` for each team experiment key (any other: the dotted key itself).
TEAM_KEYS = {
    "robots": "team.robots",
    "arm": "team.arm",
    "max_wheel_speed": "team.max_wheel_speed",
    "stiffness": "team.stiffness",
    "payload": "payload.kind",
    "path": "path.kind",
    "mode": "coordinator.mode",
    "slowing": "coordinator.slowing",
    "initial_error": "sim.initial_error",
    "duration": "sim.duration",
    "dt": "sim.dt",
}


@pytest.fixture(scope="session")
def team_run():
    """``team_run(**experiment keys)`` -> (team, log, figures), cached by its arguments."""
    cache = {}

    def run(**fields):
        key = tuple(sorted((k, str(v)) for k, v in fields.items()))
        if key not in cache:
            values = {TEAM_KEYS.get(name, name): value for name, value in fields.items()}
            exp = experiment_from_dict({}, "team").updated(values)
            result = run_experiment(exp)
            cache[key] = (result.team, result.log, result.metrics)
        return cache[key]

    return run
