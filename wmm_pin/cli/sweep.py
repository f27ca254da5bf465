"""``wmm sweep`` and ``wmm sweep-report``: many experiments on a local pool or a Dask cluster.

A sweep file holds the base experiment (the tables of an experiment file, under
``[experiment]``), the grid and the random ranges, by dotted paths into those tables::

    [sweep]
    samples = 100           # runs per grid point
    seed = 1

    [experiment.scenario]
    name = "2"
    [experiment.sim]
    dt = 0.002

    [grid]                  # every combination
    "gains.gamma_y" = [4.0, 6.0]

    [random]                # [low, high], or a list of pairs for a vector
    "scenario.initial_error" = [[-0.4, 0.0], [-0.8, -0.4], [-0.2, 0.2]]
    "sim.disturbance" = [[0.0, 0.05], [0.0, 0.1]]

The run function :func:`run_point` lives here, in the composition root, because it builds the
tracker (``controllers``); :mod:`wmm_pin.sweep` only receives it.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

from wmm_pin.cli._output import ProgressBar, clean_json, report_stream, write_json
from wmm_pin.cli.scenario import add_perturbation_arguments, perturbations_from_args
from wmm_pin.config import read_toml
from wmm_pin.errors import InvalidParameter

SWEEP_SECTIONS = ("sweep", "experiment", "grid", "random")
SWEEP_KEYS = ("samples", "seed")


def run_point(experiment: dict) -> dict:
    """Run one experiment given as its tables; return its metrics as JSON data.

    This is the function ``wmm sweep`` sends to the workers.
    """
    from wmm_pin.cli.experiment import Experiment, run_experiment

    result = run_experiment(Experiment.from_dict(copy.deepcopy(experiment)))
    return clean_json(result.metrics)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``sweep`` and ``sweep-report``."""
    parser = sub.add_parser(
        "sweep", help="run many experiments (a grid or random samples) on a pool or a cluster"
    )
    parser.add_argument("sweep_file", nargs="?", help="a sweep .toml file (or use --scenario)")
    parser.add_argument("--out", required=True, help="results folder (resumed if it exists)")
    parser.add_argument("--scenario", choices=("1", "2"), help="sweep a paper scenario")
    parser.add_argument("--samples", type=int, default=100, help="random runs (--scenario)")
    parser.add_argument(
        "--initial-error-range", nargs=3, type=float, metavar=("XE", "YE", "PHIE"),
        help="initial error drawn uniformly within the scenario's +- these [m m rad]",
    )  # fmt: skip
    parser.add_argument(
        "--disturbance", nargs=2, type=float, metavar=("AV", "AW"),
        help="disturbance amplitudes drawn uniformly in [0, AV] m/s and [0, AW] rad/s",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="seed of the sweep's draws")
    parser.add_argument("--dt", type=float, help="simulation step [s] (--scenario)")
    parser.add_argument("--duration", type=float, help="simulated time [s] (--scenario)")
    parser.add_argument(
        "--odometry-ticks", type=int, help="feed the controller odometry from these encoders"
    )
    add_perturbation_arguments(parser)
    parser.add_argument("--workers", type=int, help="local processes (default: CPU count)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="a Dask scheduler")
    parser.add_argument(
        "--connect-timeout", type=float, default=15.0, help="wait for the scheduler [s]"
    )
    parser.add_argument("--retry-failed", action="store_true", help="run failed runs again")
    parser.set_defaults(func=run_sweep_command)

    report = sub.add_parser("sweep-report", help="summarise a sweep's results folder")
    report.add_argument("folder", help="the folder given to wmm sweep --out")
    report.add_argument("--json", metavar="FILE", help="write the summary as JSON ('-': stdout)")
    report.add_argument("--plots", metavar="DIR", help="where the figures go (default: folder)")
    report.add_argument("--no-plots", action="store_true", help="write no figure")
    report.set_defaults(func=report_command)


# ----------------------------------------------------------------------------- building sweeps
def sweep_from_args(args: argparse.Namespace):
    """The sweep the ``--scenario`` flags describe."""
    from wmm_pin.scenarios import scenario
    from wmm_pin.sweep import Sweep

    scen = scenario(args.scenario)
    sim: dict = {}
    if args.dt is not None:
        sim["dt"] = args.dt
    if args.duration is not None:
        sim["duration"] = args.duration
    if args.odometry_ticks is not None:
        sim["odometry_ticks"] = args.odometry_ticks
    sim.update(perturbations_from_args(args))
    base = {"scenario": {"name": args.scenario}, "sim": sim}
    ranges = {}
    if args.initial_error_range is not None:
        for name, value in zip(("XE", "YE", "PHIE"), args.initial_error_range, strict=True):
            if not value >= 0:
                raise InvalidParameter("--initial-error-range", f"{name} must be >= 0, got {value}")
        ranges["scenario.initial_error"] = [
            [centre - half, centre + half]
            for centre, half in zip(scen.initial_error, args.initial_error_range, strict=True)
        ]
    if args.disturbance is not None:
        for name, value in zip(("AV", "AW"), args.disturbance, strict=True):
            if not value >= 0:
                raise InvalidParameter("--disturbance", f"{name} must be >= 0, got {value}")
        ranges["sim.disturbance"] = [[0.0, args.disturbance[0]], [0.0, args.disturbance[1]]]
    return Sweep.build(base, ranges=ranges, samples=args.samples, seed=args.seed)


def load_sweep(path: str | Path):
    """Read a sweep file (see the module docstring).

    Raises:
        InvalidParameter: The file is missing or not TOML, or a section, key, path or value is
            wrong (the message names it); each run's experiment is checked as an experiment
            file would be.
    """
    from wmm_pin.sweep import Sweep

    path = Path(path)
    data = read_toml(path, "sweep")
    for key in data:
        if key not in SWEEP_SECTIONS:
            valid = ", ".join(SWEEP_SECTIONS)
            raise InvalidParameter(key, f"unknown section; valid sections: {valid}")
    tables = {}
    for name in SWEEP_SECTIONS:
        table = data.get(name, {})
        if not isinstance(table, dict):
            raise InvalidParameter(name, "expected a table")
        tables[name] = table
    for key in tables["sweep"]:
        if key not in SWEEP_KEYS:
            raise InvalidParameter(f"sweep.{key}", "unknown key; valid keys: samples, seed")
    samples = tables["sweep"].get("samples", 1)
    seed = tables["sweep"].get("seed", 0)
    base = copy.deepcopy(tables["experiment"])
    grid = copy.deepcopy(tables["grid"])
    urdf = base.get("robot", {}).get("urdf") if isinstance(base.get("robot"), dict) else None
    if isinstance(urdf, str):
        base["robot"]["urdf"] = _relative_to(urdf, path)
    if isinstance(grid.get("robot.urdf"), list):
        grid["robot.urdf"] = [
            _relative_to(v, path) if isinstance(v, str) else v for v in grid["robot.urdf"]
        ]
    sweep = Sweep.build(base, grid=grid, ranges=tables["random"], samples=samples, seed=seed)
    check_sweep(sweep)
    return sweep


def _relative_to(urdf: str, sweep_file: Path) -> str:
    candidate = sweep_file.parent / urdf
    if not Path(urdf).is_absolute() and candidate.is_file() and not Path(urdf).is_file():
        return str(candidate)
    return urdf


def check_sweep(sweep) -> None:
    """Check every run's experiment tables as an experiment file (no robot is loaded).

    Raises:
        InvalidParameter: Naming the run and the field.
    """
    from wmm_pin.cli.experiment import Experiment

    for run in sweep.runs:
        try:
            Experiment.from_dict(copy.deepcopy(run.experiment))
        except InvalidParameter as exc:
            raise InvalidParameter(exc.field, f"in run {run.index}: {exc}") from None


# ----------------------------------------------------------------------------- commands
def executor_for(address: str, timeout: float = 15.0):
    """A ``concurrent.futures`` executor on the Dask scheduler at ``address``, and its client."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise InvalidParameter(
            "--scheduler", "needs dask.distributed: pip install 'wmm-pin[dist]'"
        ) from None
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InvalidParameter("--scheduler", f"cannot connect to {address}: {exc}") from None
    return client.get_executor(), client


def run_sweep_command(args: argparse.Namespace) -> int:
    """Build the sweep from the file or the flags, run it, print a summary."""
    from wmm_pin.sweep import run_sweep

    if args.sweep_file and args.scenario:
        raise InvalidParameter("--scenario", "give a sweep file or --scenario, not both")
    if args.sweep_file:
        sweep = load_sweep(args.sweep_file)
    elif args.scenario:
        sweep = sweep_from_args(args)
        check_sweep(sweep)
    else:
        raise InvalidParameter("sweep", "give a sweep file or --scenario")
    if args.workers is not None and args.workers < 1:
        raise InvalidParameter("--workers", f"must be at least 1, got {args.workers}")
    executor = client = None
    if args.scheduler:
        if args.workers is not None:
            raise InvalidParameter("--workers", "the Dask cluster has its own workers")
        executor, client = executor_for(args.scheduler, args.connect_timeout)
    bar = ProgressBar(f"sweep {Path(args.out).name}", delay=0.0)
    try:
        outcome = run_sweep(
            sweep,
            run_point,
            args.out,
            executor=executor,
            workers=args.workers,
            progress=bar,
            retry_failed=args.retry_failed,
        )
    finally:
        bar.close()
        if client is not None:
            client.close()
    print(
        f"sweep: {outcome.total} runs, {outcome.skipped} already done, {outcome.ran} run now "
        f"({outcome.failed} failed) -> {outcome.results}"
    )
    return 0


def report_command(args: argparse.Namespace) -> int:
    """Print the table of a results folder, write its figures and (optionally) its JSON."""
    from wmm_pin.sweep import RESULTS_FILE, read_results, summarize

    folder = Path(args.folder)
    if not (folder / RESULTS_FILE).is_file():
        raise InvalidParameter("folder", f"{folder} has no {RESULTS_FILE}")
    records = read_results(folder)
    summary = summarize(records)
    out = report_stream(args.json)
    print(format_summary(summary), file=out)
    if not args.no_plots:
        from wmm_pin.viz.sweep_figures import write_sweep_figures

        latest = {r["id"]: r for r in records}
        for path in write_sweep_figures(summary, list(latest.values()), args.plots or folder):
            print(f"wrote {path}", file=out)
    if args.json:
        write_json(summary, args.json)
    return 0


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def format_summary(summary: dict) -> str:
    """The summary as a text table."""
    median = summary["time_to_1mm_s_median"]
    lines = [
        f"runs {summary['runs']}  ok {summary['ok']}  failed {summary['failed']}",
        f"converged to 1 cm: {summary['converged_1cm']} "
        f"({_percent(summary['converged_1cm_fraction'])})   to 1 mm: "
        f"{summary['converged_1mm']} ({_percent(summary['converged_1mm_fraction'])})",
        "median time to 1 mm: " + ("-" if median is None else f"{median:.3f} s"),
        "",
        f"{'disturbance amplitude':>24}  {'runs':>6}  {'1 cm':>7}  {'1 mm':>7}",
    ]
    for row in summary["by_disturbance"]:
        lines.append(
            f"{row['low']:>11.4f} - {row['high']:<10.4f}  {row['runs']:>6}  "
            f"{_percent(row['converged_1cm_fraction']):>7}  "
            f"{_percent(row['converged_1mm_fraction']):>7}"
        )
    return "\n".join(lines)
