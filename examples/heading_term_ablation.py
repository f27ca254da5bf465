"""What the paper's base law does across gains: heading term x gamma_0 x damping x solve form.

Every cell runs Scenario 2 (Table 2's error) and a set of random starts around it (uniform in
+-0.6 m, +-0.6 m, +-0.5 rad around Table 2's error, seeded) with the paper's law as the
independent implementation of issue 13 ran it: gamma_x = gamma_y = 2 1/s, p = 1 1/s,
q = 0.2 m/s^2, Phi = 0.002 m/s, the linear lateral term, no command limits but |v'| <= 2 m/s^2
and reversing at most 0.05 m/s, damping lambda_max equal to the threshold. The grid is

- heading term: the paper's sigma = sgn(y_e), or sigma = 1;
- gamma_0 in {0.1, 0.3, 0.5, 1.2} m/s;
- damping threshold in {0.05, 0.1, 0.4} m/s;
- solve: the 2 x 2 system solved jointly, or the paper's eq. (14) row by row;

and the last rows are this library's default tracker. A run "flips" when its heading error
exceeds pi/2 at some time (the base turned its back on the path's direction). The table is
printed in Markdown; ``--write-docs`` puts it into docs/equations.md between its markers.

Usage: ``python examples/heading_term_ablation.py [--starts 100] [--workers 2] [--write-docs]``
(about 25 minutes on two cores with the defaults).
"""

from __future__ import annotations

import argparse
import itertools
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from controllers.sliding_mode_gains import PAPER_LAW
from wmm_pin import WMM
from wmm_pin.errors import SimulationError
from wmm_pin.metrics import metrics
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import simulate
from wmm_pin.trajectory import PostureTrajectory

HEADINGS = {"paper": "sgn(y_e)", "consistent": "1"}
GAMMA_0 = (0.1, 0.3, 0.5, 1.2)
THRESHOLDS = (0.05, 0.1, 0.4)
SOLVES = ("joint", "rows")
DOCS = Path(__file__).resolve().parents[1] / "docs" / "equations.md"
BEGIN, END = "<!-- ablation table: begin -->", "<!-- ablation table: end -->"
HALF_BOX = (0.6, 0.6, 0.5)

_WORKER: dict = {}


def _setup() -> tuple[WMM, PostureTrajectory]:
    if not _WORKER:
        robot = WMM.paper()
        table = SCENARIOS["2"]
        _WORKER["robot"] = robot
        _WORKER["traj"] = PostureTrajectory(robot, table.start, table.goal)
    return _WORKER["robot"], _WORKER["traj"]


def one_run(gains: dict, error: tuple, dt: float, duration: float | None) -> dict:
    """Scenario 2 from ``error`` with ``gains``: the figures the table needs."""
    robot, traj = _setup()
    tracker = SlidingModeTracker(robot, SlidingModeGains(**gains), period=dt)
    start = displaced_start(traj.at(0.0), error)
    try:
        log = simulate(robot, tracker, traj, dt=dt, initial_state=start, duration=duration)
    except SimulationError as exc:  # a command went non-finite: count it, from its log
        log = exc.log
    m = metrics(log)
    return {
        "t1mm": m["time_to_1mm_s"],
        "peak_w": m["peak_w"],
        "flip": m["max_heading_error_rad"] > math.pi / 2,
        "tv": m["tv_w_over_tv_wd"],
        "peak_v": m["peak_v"],
    }


def cell(args: tuple) -> dict:
    """Scenario 2 at ``dt`` and the random ``starts`` at ``starts_dt`` for one grid cell."""
    gains, starts, dt, starts_dt = args
    _, traj = _setup()
    table2 = one_run(gains, SCENARIOS["2"].initial_error, dt, None)
    runs = [one_run(gains, e, starts_dt, traj.duration + 0.5) for e in starts]
    times = [r["t1mm"] for r in runs if r["t1mm"] is not None]
    return {
        "table2": table2,
        "converged": len(times),
        "t1mm_median": float(np.median(times)) if times else None,
        "peak_w": max((r["peak_w"] for r in runs), default=math.nan),
        "flips": sum(r["flip"] for r in runs),
        "tv": max((r["tv"] for r in runs), default=math.nan),
        "peak_v": max((r["peak_v"] for r in runs), default=math.nan),
    }


def random_starts(count: int, seed: int) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    centre = SCENARIOS["2"].initial_error
    return [
        tuple(float(c + rng.uniform(-h, h)) for c, h in zip(centre, HALF_BOX, strict=True))
        for _ in range(count)
    ]


def _time(value: float | None) -> str:
    return "never" if value is None else f"{value:.2f}"


def _w(value: float) -> str:
    return f"{value:.3g}" if value < 1e4 else f"{value:.0e}"


def _cells(result: dict, starts: int) -> list[str]:
    t2 = result["table2"]
    flip = " (flips)" if t2["flip"] else ""
    return [
        f"{_time(t2['t1mm'])}{flip}",
        _w(t2["peak_w"]),
        f"{result['converged']}/{starts}",
        _time(result["t1mm_median"]),
        _w(result["peak_w"]),
        str(result["flips"]),
    ]


def table(results: dict, starts: int) -> list[str]:
    """The Markdown table: a row per (heading term, gamma_0, threshold), both solve forms."""
    sub = ["S2: 1 mm [s]", "S2: max abs w", "conv.", "median 1 mm [s]", "max abs w", "flips"]
    head = ["sigma", "gamma_0", "threshold"] + [f"{s} {c}" for s in SOLVES for c in sub]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * 3 + " ---: |" * (2 * len(sub))]
    for heading, g0, thr in itertools.product(HEADINGS, GAMMA_0, THRESHOLDS):
        row = [HEADINGS[heading], f"{g0}", f"{thr}"]
        for solve in SOLVES:
            row += _cells(results[(heading, g0, thr, solve)], starts)
        lines.append("| " + " | ".join(row) + " |")
    return lines


def default_rows(result: dict, starts: int) -> list[str]:
    """The default tracker on the same starts, with its own acceptance figures."""
    t2 = result["table2"]
    return [
        "| default tracker | S2: 1 mm [s] | S2: max abs w | conv. | median 1 mm [s] | max abs w "
        "| flips | max TV(w)/TV(w_d) | max abs v [m/s] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        f"| sigma = 1, tanh band, command limits | {_time(t2['t1mm'])} | {_w(t2['peak_w'])} | "
        f"{result['converged']}/{starts} | {_time(result['t1mm_median'])} | "
        f"{_w(result['peak_w'])} | {result['flips']} | {result['tv']:.2f} | "
        f"{result['peak_v']:.3f} |",
    ]


def write_docs(block: list[str]) -> None:
    text = DOCS.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOCS.write_text(head + BEGIN + "\n" + "\n".join(block) + "\n" + END + tail)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dt", type=float, default=1e-3, help="Scenario 2's step [s]")
    parser.add_argument("--starts-dt", type=float, default=2e-3, help="the starts' step [s]")
    parser.add_argument("--starts", type=int, default=100, help="random starts per cell")
    parser.add_argument("--seed", type=int, default=13, help="seed of the random starts")
    parser.add_argument("--workers", type=int, default=2, help="processes")
    parser.add_argument("--write-docs", action="store_true", help="update docs/equations.md")
    args = parser.parse_args()
    starts = random_starts(args.starts, args.seed)
    keys = list(itertools.product(HEADINGS, GAMMA_0, THRESHOLDS, SOLVES))
    jobs = [
        (dict(PAPER_LAW, heading_term=h, gamma_0=g0, authority=thr, damping=thr, solve=solve),
         starts, args.dt, args.starts_dt)
        for h, g0, thr, solve in keys
    ] + [({}, starts, args.dt, args.starts_dt)]  # fmt: skip
    began = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        outcome = list(pool.map(cell, jobs))
    minutes = (time.perf_counter() - began) / 60.0
    results = dict(zip(keys, outcome[:-1], strict=True))
    block = [
        f"Scenario 2 at dt = {args.dt * 1e3:g} ms; {args.starts} random starts (seed "
        f"{args.seed}) around Table 2's error at dt = {args.starts_dt * 1e3:g} ms, each run to "
        "0.5 s past the motion's end. Regenerate with `python examples/heading_term_ablation.py "
        "--write-docs`.",
        "",
        *table(results, args.starts),
        "",
        *default_rows(outcome[-1], args.starts),
    ]
    print("\n".join(block))
    print(f"\n({len(jobs)} cells in {minutes:.1f} min on {args.workers} workers)")
    if args.write_docs:
        write_docs(block)
        print(f"wrote {DOCS}")


if __name__ == "__main__":
    main()
