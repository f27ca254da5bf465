"""Per-step cost of a team run against the number of robots, measured in one run.

For N = 2, 4, 8, 16 robots with the project's compact arm holding a ring of grasps on a plate,
times 3 s of the S-curve (300 steps of 10 ms: measurement, spring equilibrium, coordinator,
plants, logging) and prints the median over ``--repeat`` runs of the cost of one step, the cost
per robot, and the ratios to N = 2: the decentralised mode grows at most linearly when
``cost ratio / (N / 2)`` stays at or below 1. The centralised mode (one QP over all robots) is
timed too, for comparison.

Usage: ``python benchmarks/team_step.py [--repeat R] [--centralised]``.
"""

from __future__ import annotations

import argparse
import statistics

from multi import CentralisedCoordinator, DecentralisedCoordinator, simulate_team
from wmm_pin.experiments import experiment_from_dict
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated time per run [s]")
    parser.add_argument("--centralised", action="store_true", help="also time the one-QP mode")
    args = parser.parse_args()
    modes = ["decentralised"] + (["centralised"] if args.centralised else [])
    for mode in modes:
        print(f"{mode}: step cost against N (median of {args.repeat} runs of {args.seconds} s)")
        print(f"{'N':>4} {'step [us]':>10} {'per robot [us]':>15} {'ratio':>7} {'ratio/(N/2)':>12}")
        base = None
        for count in COUNTS:
            cost = step_cost(count, mode, args.repeat, args.seconds)
            base = base or cost
            ratio = cost / base
            print(
                f"{count:>4} {cost * 1e6:>10.0f} {cost * 1e6 / count:>15.0f} {ratio:>7.2f} "
                f"{ratio / (count / COUNTS[0]):>12.2f}"
            )


if __name__ == "__main__":
    main()
