"""Speed-up of a sweep on a local process pool of 2 workers over 1, measured in one run.

Runs the same Scenario 2 sweep (random initial errors and a bounded disturbance) with 1 and 2
worker processes, alternately ``--repeat`` times, each into a fresh folder, and prints the
fastest and median wall times, the rates, the speed-up of the fastest times (the least disturbed
by other work on the machine; the median ratio is printed too), the load average seen before and
after, and whether all result sets are identical.

Usage: ``python benchmarks/sweep_speedup.py [--runs N] [--dt DT] [--workers K] [--repeat R]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

from wmm_pin.experiments import run_point
from wmm_pin.sweep import RESULTS_FILE, Sweep, run_sweep


def timed(sweep: Sweep, workers: int, folder: Path) -> float:
    start = time.perf_counter()
    outcome = run_sweep(sweep, run_point, folder, workers=workers)
    elapsed = time.perf_counter() - start
    assert outcome.ran == len(sweep) and outcome.failed == 0, outcome
    return elapsed


def metrics_by_id(folder: Path) -> dict:
    records = [json.loads(line) for line in (folder / RESULTS_FILE).read_text().splitlines()]
    return {r["id"]: {k: v for k, v in r["metrics"].items() if k != "wall_s"} for r in records}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=40, help="runs in the sweep")
    parser.add_argument("--dt", type=float, default=0.002, help="simulation step [s]")
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel pool")
    parser.add_argument("--repeat", type=int, default=3, help="alternating measurements")
    args = parser.parse_args()

    sweep = Sweep.build(
        {"scenario": {"name": "2"}, "sim": {"dt": args.dt}},
        ranges={
            "scenario.initial_error": [[-0.5, 0.1], [-0.9, -0.3], [-0.3, 0.3]],
            "sim.disturbance": [[0.0, 0.05], [0.0, 0.1]],
        },
        samples=args.runs,
        seed=1,
    )
    load_before = os.getloadavg()
    times: dict[int, list[float]] = {1: [], args.workers: []}
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for workers in (1, args.workers) if i % 2 == 0 else (args.workers, 1):
                folder = Path(tmp) / f"{workers}-{i}"
                times[workers].append(timed(sweep, workers, folder))
                results.append(metrics_by_id(folder))
    load_after = os.getloadavg()
    same = all(r == results[0] for r in results)
    n = len(sweep)
    print(f"Scenario 2 sweep, {n} runs at dt = {args.dt} s, {os.cpu_count()} CPUs, "
          f"{args.repeat} alternating repeats")  # fmt: skip
    print(f"{'workers':<10}{'best [s]':>10}{'median [s]':>12}{'runs/s':>10}")
    for workers, values in times.items():
        best = min(values)
        print(f"{workers:<10}{best:>10.2f}{statistics.median(values):>12.2f}{n / best:>10.2f}")
    best_ratio = min(times[1]) / min(times[args.workers])
    median_ratio = statistics.median(times[1]) / statistics.median(times[args.workers])
    print(
        f"speed-up {best_ratio:.2f}x best, {median_ratio:.2f}x median "
        f"(target >= 1.7x with 2 workers on 2 cores)"
    )
    print(f"identical results: {same}")
    print(
        "load average (1, 5, 15 min) before "
        + " ".join(f"{v:.2f}" for v in load_before)
        + ", after "
        + " ".join(f"{v:.2f}" for v in load_after)
    )


if __name__ == "__main__":
    main()
