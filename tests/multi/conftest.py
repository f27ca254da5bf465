"""Team runs shared by the team tests, each simulated once per test session."""

from __future__ import annotations

import pytest

from multi.experiment import TeamExperiment


@pytest.fixture(scope="session")
def team_run():
    """``team_run(**experiment fields)`` -> (team, log, figures), cached by its arguments."""
    cache = {}

    def run(**fields):
        key = tuple(sorted((k, str(v)) for k, v in fields.items()))
        if key not in cache:
            exp = TeamExperiment()
            for name, value in fields.items():
                exp.set(name, value)
            cache[key] = exp.run()
        return cache[key]

    return run
