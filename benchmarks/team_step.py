"""Per-step cost of a team run against the number of robots, measured in one run.

For N = 2, 4, 8, 16 robots with the project's compact arm holding a ring of grasps on a plate,
times 3 s of the S-curve (300 steps of 10 ms: measurement, spring equilibrium, coordinator,
plants, logging) and prints the median over ``--repeat`` runs of the cost of one step, the cost
per robot, and the ratios to N = 2: the decentralised mode grows at most linearly when
``cost ratio / (N / 2)`` stays at or below 1. The reference is one robot of the same arm
tracking a line alone (``wmm track``, same step), run in turn with each team so that a change
of load hits both alike: the last column is the cost per robot over that single robot's step
(target: at most 1.2 decentralised; the centralised step at 16 robots at most 1.5 x 16 single
steps). The centralised mode (one QP over all robots) is timed with ``--centralised``.

Usage: ``python benchmarks/team_step.py [--repeat R] [--centralised]``.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Callable

from multi import CentralisedCoordinator, DecentralisedCoordinator, simulate_team
from wmm_pin.experiments import experiment_from_dict, run_experiment
from wmm_pin.experiments.team import build_team

COUNTS = (2, 4, 8, 16)


def team_run(count: int, mode: str, seconds: float) -> Callable[[], float]:
    """A function that runs the team once and returns the wall time of one of its steps [s]."""
    exp = experiment_from_dict(
        {"team": {"robots": count, "arm": "compact_arm"}, "coordinator": {"mode": mode}}, "team"
    )
    team, _, _ = build_team(exp)
    dt = exp.get("sim.dt")
    kind = CentralisedCoordinator if mode == "centralised" else DecentralisedCoordinator

    def run() -> float:
        log = simulate_team(team, kind(team, period=dt), dt=dt, duration=seconds)
        return log.meta["wall_s"] / (log.steps + 1)

    return run


def single_run(seconds: float, dt: float) -> Callable[[], float]:
    """The same for one compact-arm robot tracking a line alone (``wmm track``)."""
    exp = experiment_from_dict(
        {
            "robot": {"arm": "compact_arm"},
            "path": {"kind": "line"},
            "sim": {"dt": dt, "duration": seconds},
        },
        "track",
    )

    def run() -> float:
        log = run_experiment(exp).log
        return log.meta["wall_s"] / len(log.t)

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated time per run [s]")
    parser.add_argument("--centralised", action="store_true", help="also time the one-QP mode")
    args = parser.parse_args()
    modes = ["decentralised"] + (["centralised"] if args.centralised else [])
    dt = experiment_from_dict({"team": {"robots": 2}}, "team").get("sim.dt")
    single = single_run(args.seconds, dt)
    print(f"single robot: compact arm, line, dt {dt} s, run in turn with each team")
    for mode in modes:
        print(f"{mode}: step cost against N (median of {args.repeat} runs of {args.seconds} s)")
        print(
            f"{'N':>4} {'step [us]':>10} {'per robot [us]':>15} {'single [us]':>12}"
            f" {'ratio':>7} {'ratio/(N/2)':>12} {'per robot/single':>17}"
        )
        base = None
        for count in COUNTS:
            team = team_run(count, mode, args.seconds)
            singles, teams = [], []
            for _ in range(args.repeat):  # in turn: a change of load hits both alike
                singles.append(single())
                teams.append(team())
            cost, alone = statistics.median(teams), statistics.median(singles)
            base = base or cost
            ratio = cost / base
            print(
                f"{count:>4} {cost * 1e6:>10.0f} {cost * 1e6 / count:>15.0f} {alone * 1e6:>12.0f}"
                f" {ratio:>7.2f} {ratio / (count / COUNTS[0]):>12.2f}"
                f" {cost / count / alone:>17.2f}"
            )


if __name__ == "__main__":
    main()
