"""Per-step cost of a team run against the number of robots, measured in one run.

For N = 2, 4, 8, 16 robots with the project's compact arm holding a ring of grasps on a plate,
times 3 s of the S-curve (300 steps of 10 ms: measurement, spring equilibrium, coordinator,
plants, logging) and prints the median over ``--repeat`` runs of the cost of one step, the cost
per robot, and the ratios to N = 2: the decentralised mode grows at most linearly when
``cost ratio / (N / 2)`` stays at or below 1. The reference is one robot of the same arm
tracking a line alone (``wmm track``, same step): the last column is the cost per robot over
that single robot's step (target: at most 1.2 decentralised; the centralised step at 16 robots
at most 1.5 x 16 single steps). The centralised mode (one QP over all robots) is timed with
``--centralised``.

Usage: ``python benchmarks/team_step.py [--repeat R] [--centralised]``.
"""

from __future__ import annotations

import argparse
import statistics

from multi import CentralisedCoordinator, DecentralisedCoordinator, simulate_team
from wmm_pin.experiments import experiment_from_dict, run_experiment
from wmm_pin.experiments.team import build_team

COUNTS = (2, 4, 8, 16)


def step_cost(count: int, mode: str, repeat: int, seconds: float) -> float:
    """Median wall time of one team step [s] over ``repeat`` runs of ``seconds``."""
    exp = experiment_from_dict(
        {"team": {"robots": count, "arm": "compact_arm"}, "coordinator": {"mode": mode}}, "team"
    )
    team, _, _ = build_team(exp)
    dt = exp.get("sim.dt")
    samples = []
    for _ in range(repeat):
        if mode == "centralised":
            coordinator = CentralisedCoordinator(team, period=dt)
        else:
            coordinator = DecentralisedCoordinator(team, period=dt)
        log = simulate_team(team, coordinator, dt=dt, duration=seconds)
        samples.append(log.meta["wall_s"] / (log.steps + 1))
    return statistics.median(samples)


def single_cost(repeat: int, seconds: float, dt: float) -> float:
    """Median wall time of one step of a single compact-arm robot tracking a line [s]."""
    exp = experiment_from_dict(
        {
            "robot": {"arm": "compact_arm"},
            "path": {"kind": "line"},
            "sim": {"dt": dt, "duration": seconds},
        },
        "track",
    )
    samples = []
    for _ in range(repeat):
        log = run_experiment(exp).log
        samples.append(log.meta["wall_s"] / len(log.t))
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated time per run [s]")
    parser.add_argument("--centralised", action="store_true", help="also time the one-QP mode")
    args = parser.parse_args()
    modes = ["decentralised"] + (["centralised"] if args.centralised else [])
    dt = experiment_from_dict({"team": {"robots": 2}}, "team").get("sim.dt")
    single = single_cost(args.repeat, args.seconds, dt)
    print(f"single robot (compact arm, line, dt {dt} s): {single * 1e6:.0f} us per step")
    for mode in modes:
        print(f"{mode}: step cost against N (median of {args.repeat} runs of {args.seconds} s)")
        print(
            f"{'N':>4} {'step [us]':>10} {'per robot [us]':>15} {'ratio':>7} {'ratio/(N/2)':>12}"
            f" {'per robot/single':>17}"
        )
        base = None
        for count in COUNTS:
            cost = step_cost(count, mode, args.repeat, args.seconds)
            base = base or cost
            ratio = cost / base
            print(
                f"{count:>4} {cost * 1e6:>10.0f} {cost * 1e6 / count:>15.0f} {ratio:>7.2f} "
                f"{ratio / (count / COUNTS[0]):>12.2f} {cost / count / single:>17.2f}"
            )


if __name__ == "__main__":
    main()
