"""Speed-up of a sweep on a local process pool of 2 workers over 1, measured in one run.

Runs the same Scenario 2 sweep (random initial errors and a bounded disturbance) with 1 and then
2 worker processes, each into a fresh folder, and prints the wall times, the rates and their
ratio, the load average seen before and after (the machine should be otherwise idle), and whether
the two result sets are identical.

Usage: ``python benchmarks/sweep_speedup.py [--runs N] [--dt DT] [--workers K]``.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from wmm_pin.cli.sweep import run_point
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
    with tempfile.TemporaryDirectory() as tmp:
        serial = timed(sweep, 1, Path(tmp) / "serial")
        parallel = timed(sweep, args.workers, Path(tmp) / "parallel")
        same = metrics_by_id(Path(tmp) / "serial") == metrics_by_id(Path(tmp) / "parallel")
    load_after = os.getloadavg()
    n = len(sweep)
    print(f"Scenario 2 sweep, {n} runs at dt = {args.dt} s, {os.cpu_count()} CPUs")
    print(f"{'workers':<10}{'wall [s]':>10}{'runs/s':>10}")
    print(f"{1:<10}{serial:>10.2f}{n / serial:>10.2f}")
    print(f"{args.workers:<10}{parallel:>10.2f}{n / parallel:>10.2f}")
    print(f"speed-up {serial / parallel:.2f}x (target >= 1.7x with 2 workers on 2 cores)")
    print(f"identical results: {same}")
    print(
        "load average (1, 5, 15 min) before "
        + " ".join(f"{v:.2f}" for v in load_before)
        + ", after "
        + " ".join(f"{v:.2f}" for v in load_after)
    )


if __name__ == "__main__":
    main()
