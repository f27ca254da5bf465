"""Executing sweeps: runs sent to any executor, one JSON line appended per finished run.

:func:`run_sweep` sends the runs of a :class:`~wmm_pin.sweep.build.Sweep` to a
:class:`concurrent.futures.Executor` (a local process pool by default, or a Dask cluster's
``Client.get_executor()``) and appends one JSON line per finished run to ``results.jsonl`` in
the output folder: an interrupted sweep started again skips every run already in the file, and a
run that raises is recorded with its error. A broken pool stops the sweep
(:class:`~wmm_pin.errors.SweepInterrupted`).

This module knows nothing of controllers: the caller passes the function that turns one
experiment dict into its metrics (``wmm sweep`` passes :func:`wmm_pin.experiments.run_point`).
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import json
import logging
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wmm_pin.errors import InvalidParameter, SweepInterrupted
from wmm_pin.sweep.build import Sweep, SweepRun
from wmm_pin.sweep.lock import die_with_parent, hold_lock
from wmm_pin.sweep.results import RESULTS_FILE, SWEEP_FILE, read_results

logger = logging.getLogger(__name__)

RunFunction = Callable[[dict], dict]
#: Most worker processes of the local pool per CPU core.
MAX_WORKERS_PER_CORE = 4


def execute_run(run_fn: RunFunction, run: SweepRun) -> dict[str, Any]:
    """Run one experiment and return its record; an exception becomes a failed record.

    Args:
        run_fn: Maps the experiment tables to a dict of metrics.
        run: The run.

    Returns:
        ``{"id", "index", "seed", "params", "status" ("ok" or "failed"), "metrics", "error",
        "wall_s", "experiment"}``.
    """
    start = time.perf_counter()
    metrics, error = None, None
    try:
        metrics = run_fn(run.experiment)
        status = "ok"
    except Exception as exc:  # noqa: BLE001 - a failing run is data, not a crash of the sweep
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    return _record(run, status, metrics, error, time.perf_counter() - start)


def _record(
    run: SweepRun, status: str, metrics: dict | None, error: str | None, wall: float
) -> dict[str, Any]:
    return {
        "id": run.run_id,
        "index": run.index,
        "seed": run.seed,
        "params": run.params,
        "status": status,
        "metrics": metrics,
        "error": error,
        "wall_s": wall,
        "experiment": run.experiment,
    }


@dataclass(frozen=True)
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes:
        total: Runs in the sweep.
        skipped: Runs found already finished in the results file.
        ran: Runs finished now.
        failed: Of those, how many failed.
        results: The results file.
    """

    total: int
    skipped: int
    ran: int
    failed: int
    results: Path


def run_sweep(
    sweep: Sweep,
    run_fn: RunFunction,
    folder: str | Path,
    *,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    max_in_flight: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    retry_failed: bool = False,
) -> SweepOutcome:
    """Run every run of ``sweep`` not yet in ``folder``'s results, appending one line each.

    Args:
        sweep: The sweep.
        run_fn: Maps an experiment's tables to its metrics (a dict of JSON data); it must be
            picklable (a module-level function) for a process pool or a cluster.
        folder: The output folder (created); it holds ``sweep.json`` and ``results.jsonl``,
            and a lock file while a sweep runs on it (see :mod:`wmm_pin.sweep.lock`).
        executor: Where runs go; a local :class:`~concurrent.futures.ProcessPoolExecutor` of
            ``workers`` processes (shut down at the end; each dies with this process, whatever
            kills it) when ``None``.
        workers: Processes of the local pool (the CPU count by default; never more than the
            runs to do, at most :data:`MAX_WORKERS_PER_CORE` per core).
        max_in_flight: Runs submitted ahead of the results (twice the workers for the local
            pool, 256 for another executor), so that an interrupt stops soon.
        progress: Called as ``progress(done, total)`` after every run, ``done`` counting the
            runs skipped.
        retry_failed: Run again the runs recorded as failed.

    Returns:
        The counts of runs skipped, run and failed.

    Raises:
        InvalidParameter: ``folder`` holds the results of a different sweep (its
            ``sweep.json`` says so, or without one, records of runs not in ``sweep``) or another
            sweep is running on it (field ``out``), or ``workers`` is not an integer from 1 to 4
            per core.
    """
    folder = Path(folder)
    with hold_lock(folder):
        return _run(sweep, run_fn, folder, executor, workers, max_in_flight, progress, retry_failed)


def _run(
    sweep: Sweep,
    run_fn: RunFunction,
    folder: Path,
    executor: cf.Executor | None,
    workers: int | None,
    max_in_flight: int | None,
    progress: Callable[[int, int], None] | None,
    retry_failed: bool,
) -> SweepOutcome:
    _claim(folder, sweep)
    finished = {
        r["id"]
        for r in read_results(folder, repair=True)
        if r.get("status") == "ok" or not retry_failed
    }
    todo = [run for run in sweep.runs if run.run_id not in finished]
    total = len(sweep.runs)
    skipped = total - len(todo)
    if skipped:
        logger.info("%s: %d of %d runs already done", folder, skipped, total)
    own = executor is None
    if executor is None:
        count = min(_workers(workers), max(1, len(todo)))
        executor = cf.ProcessPoolExecutor(
            max_workers=count, initializer=die_with_parent, initargs=(os.getpid(),)
        )
        window = max_in_flight or 2 * count
    else:
        window = max_in_flight or 256
    counts = _Counts(skipped, total, progress)
    try:
        _drain(executor, functools.partial(execute_run, run_fn), iter(todo), window, folder, counts)
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    return SweepOutcome(total, skipped, counts.ran, counts.failed, folder / RESULTS_FILE)


def _claim(folder: Path, sweep: Sweep) -> None:
    """Create ``folder`` with the sweep's description, or check it holds this sweep's results."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in (SWEEP_FILE, RESULTS_FILE):  # written, appended to, truncated by a repair
        path = folder / name
        if path.is_symlink() or (path.exists() and not path.is_file()):
            # a fifo hangs the sweep; a link points the writes at a file elsewhere
            raise InvalidParameter("out", f"{path} is a link or not a regular file")
    description = folder / SWEEP_FILE
    if not description.is_file():
        # results without their description: this sweep's own (resumed), or another's that
        # the new records would be appended to (and a report would count with them)
        ours = {run.run_id for run in sweep.runs}
        foreign = sum(record["id"] not in ours for record in read_results(folder))
        if foreign:
            raise InvalidParameter(
                "out",
                f"{folder} holds {RESULTS_FILE} records of {foreign} runs not in this sweep, "
                f"and no {SWEEP_FILE}; give another folder",
            )
        description.write_text(json.dumps(sweep.describe(), indent=1) + "\n", encoding="utf-8")
        return
    try:
        previous = json.loads(description.read_text(encoding="utf-8")).get("digest")
    except (ValueError, AttributeError):  # not JSON (or an integer too long), not a table
        previous = None
    if previous != sweep.digest():
        raise InvalidParameter(
            "out",
            f"{folder} holds the results of a different sweep (digest {previous}, this one "
            f"{sweep.digest()}); give another folder",
        )


def _workers(workers: object) -> int:
    cores = os.cpu_count() or 1
    if workers is None:
        return cores
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidParameter("workers", f"expected an integer >= 1, got {workers!r}")
    if workers > MAX_WORKERS_PER_CORE * cores:
        raise InvalidParameter(
            "workers",
            f"{workers} is more than {MAX_WORKERS_PER_CORE} per core ({cores} cores here); "
            f"give at most {MAX_WORKERS_PER_CORE * cores}",
        )
    return workers


class _Counts:
    """Runs done (skipped ones included), run now and failed; reports progress."""

    def __init__(self, done: int, total: int, progress: Callable[[int, int], None] | None):
        self.done, self.total, self.progress = done, total, progress
        self.ran = self.failed = 0
        if progress is not None:
            progress(done, total)

    def add(self, record: dict[str, Any]) -> None:
        self.ran += 1
        self.failed += record["status"] != "ok"
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


def _drain(
    executor: cf.Executor,
    task: Callable[[SweepRun], dict[str, Any]],
    queue: Iterator[SweepRun],
    window: int,
    folder: Path,
    counts: _Counts,
) -> None:
    """Keep ``window`` runs in flight; append each record as its run finishes."""
    pending: dict[cf.Future, SweepRun] = {}
    try:
        with (folder / RESULTS_FILE).open("a", encoding="utf-8") as out:
            _fill(executor, task, queue, pending, window)
            while pending:
                finished_now, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                for future in finished_now:
                    record = _outcome(future, pending.pop(future))
                    out.write(json.dumps(record, allow_nan=False) + "\n")
                    out.flush()
                    counts.add(record)
                _fill(executor, task, queue, pending, window)
    finally:
        for future in pending:
            future.cancel()


def _fill(
    executor: cf.Executor,
    task: Callable[[SweepRun], dict[str, Any]],
    queue: Iterator[SweepRun],
    pending: dict[cf.Future, SweepRun],
    window: int,
) -> None:
    while len(pending) < window:
        run = next(queue, None)
        if run is None:
            return
        try:
            pending[executor.submit(task, run)] = run
        except cf.BrokenExecutor as exc:  # a worker died since the last results came back
            raise _interrupted(run, exc) from exc


def _outcome(future: cf.Future, run: SweepRun) -> dict[str, Any]:
    """The record of a finished future.

    A run's own exceptions are already records (:func:`execute_run`); an exception here comes
    from the executor. A broken pool or a cancelled future stops the sweep (the runs it took
    down never ran, so recording them as failed would keep them from being resumed); any
    other executor error is recorded as the run's failure.
    """
    try:
        return future.result()
    except (cf.CancelledError, cf.BrokenExecutor) as exc:
        raise _interrupted(run, exc) from exc
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        return _record(run, "failed", None, f"{type(exc).__name__}: {exc}", math.nan)


def _interrupted(run: SweepRun, exc: BaseException) -> SweepInterrupted:
    return SweepInterrupted(
        f"the executor stopped at run {run.index} ({type(exc).__name__}: {exc}); the runs "
        "recorded so far are kept, start the sweep again to resume"
    )
