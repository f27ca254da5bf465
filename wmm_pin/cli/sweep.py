"""``wmm sweep`` and ``wmm sweep-report``: many experiments on a local pool or a Dask cluster.

A sweep file (``wmm sweep SWEEP.toml``) is read by :mod:`wmm_pin.experiments.sweep_file`;
``--scenario`` builds the random sweep of a paper scenario
(:func:`wmm_pin.experiments.sweep_file.scenario_sweep`). Each worker runs
:func:`wmm_pin.experiments.run_point`.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from wmm_pin.cli._output import ProgressBar, check_distinct, report_stream, write_json
from wmm_pin.cli._sim_flags import add_sim_flags, sim_values
from wmm_pin.errors import InvalidParameter

#: Longest wait for a Dask scheduler [s] (1e300 waited until the command was killed).
MAX_CONNECT_TIMEOUT = 86_400.0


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
    add_sim_flags(parser, exclude=("disturbance", "seed"))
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
    from wmm_pin.experiments.sweep_file import scenario_sweep

    sim = {key.partition(".")[2]: value for key, value in sim_values(args).items()}
    for name in ("dt", "duration"):
        if getattr(args, name) is not None:
            sim[name] = getattr(args, name)
    try:
        return scenario_sweep(
            args.scenario,
            sim=sim,
            initial_error_range=args.initial_error_range,
            disturbance=args.disturbance,
            samples=args.samples,
            seed=args.seed,
        )
    except InvalidParameter as exc:
        flag = {"initial_error_range": "--initial-error-range", "disturbance": "--disturbance"}
        name = exc.field.split("[")[0]
        raise exc.renamed(flag[name]) if name in flag else exc from None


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
    from wmm_pin.experiments import run_point
    from wmm_pin.sweep import read_results, run_sweep

    if args.sweep_file and args.scenario:
        raise InvalidParameter("--scenario", "give a sweep file or --scenario, not both")
    if args.sweep_file:
        from wmm_pin.experiments.sweep_file import load_sweep

        sweep = load_sweep(args.sweep_file)
    elif args.scenario:
        sweep = sweep_from_args(args)
    else:
        raise InvalidParameter("sweep", "give a sweep file or --scenario")
    if args.workers is not None and args.workers < 1:
        raise InvalidParameter("--workers", f"must be at least 1, got {args.workers}")
    executor = client = None
    if not 0 < args.connect_timeout <= MAX_CONNECT_TIMEOUT:  # (NaN too)
        raise InvalidParameter(
            "--connect-timeout",
            f"must be a positive number of seconds up to {MAX_CONNECT_TIMEOUT:g} (a day), "
            f"got {args.connect_timeout}",
        )
    if args.scheduler:
        if args.workers is not None:
            raise InvalidParameter("--workers", "the Dask cluster has its own workers")
        executor, client = executor_for(args.scheduler, args.connect_timeout)
    bar = ProgressBar(f"sweep {Path(args.out).name}", delay=0.0)
    if client is not None:  # SIGTERM: close the client, which cancels the runs not yet done
        signal.signal(signal.SIGTERM, _interrupt)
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
    # the folder's runs, those of earlier calls included (a resumed sweep skips its failures)
    latest = {record["id"]: record["status"] for record in read_results(outcome.results.parent)}
    failed = sum(status != "ok" for status in latest.values())
    if failed:  # the records keep each error; a script must not take this for success
        print(
            f"wmm: error: sweep: {failed} of {len(latest)} runs failed (their errors are in "
            "the results; --retry-failed runs them again)",
            file=sys.stderr,
        )
        return 1
    return 0


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def report_command(args: argparse.Namespace) -> int:
    """Print the table of a results folder, write its figures and (optionally) its JSON."""
    from wmm_pin.sweep import RESULTS_FILE, SWEEP_FILE, read_results, summarize

    folder = Path(args.folder)
    if not (folder / RESULTS_FILE).is_file():
        raise InvalidParameter("folder", f"{folder} has no {RESULTS_FILE}")
    written: dict[str, str | None] = {}  # the figures, then --json (named if it is one of them)
    if not args.no_plots:
        from wmm_pin.viz.sweep_figures import SWEEP_FIGURES, write_sweep_figures

        written = {
            f"{name} (a figure)": str(Path(args.plots or folder) / name) for name in SWEEP_FIGURES
        }
    read = {"results": folder / RESULTS_FILE, "sweep description": folder / SWEEP_FILE}
    check_distinct({**written, "--json": args.json}, read)
    if not args.no_plots:
        for name in SWEEP_FIGURES:  # the results folder may come from elsewhere
            target = Path(args.plots or folder) / name
            if target.is_symlink() or (target.exists() and not target.is_file()):
                raise InvalidParameter("--plots", f"{target} is a link or not a regular file")
    records = read_results(folder)
    summary = summarize(records)
    out = report_stream(args.json)
    print(format_summary(summary), file=out)
    if not args.no_plots:
        latest = {r["id"]: r for r in records}
        for path in write_sweep_figures(summary, list(latest.values()), args.plots or folder):
            print(f"wrote {path}", file=out)
    if args.json:
        write_json(summary, args.json)
    return 0


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def format_summary(summary: dict) -> str:
    """The summary as a text table: convergence, by disturbance, and each metric's spread."""
    from wmm_pin.sweep.results import DISTRIBUTION_KEYS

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
    header = f"{'runs':>6}  {'median':>10}  {'p95':>10}  {'max':>10}"
    lines += ["", f"{'metric, over the ok runs':>24}  {header}"]
    for key in DISTRIBUTION_KEYS:
        spread = summary.get(key)
        if spread is None:
            lines.append(f"{key:>24}  {0:>6}  {'-':>10}  {'-':>10}  {'-':>10}")
        else:
            lines.append(
                f"{key:>24}  {spread['runs']:>6}  {spread['median']:>10.4g}  "
                f"{spread['p95']:>10.4g}  {spread['max']:>10.4g}"
            )
    return "\n".join(lines)
