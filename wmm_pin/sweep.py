"""Sweeps: many experiments (a grid, random samples, or both) run through any executor.

A sweep is a list of runs, each one a complete experiment description (the tables of an
experiment file, as a dict) with the varied parameters set and its own seed. Runs are keyed by a
stable id, a hash of their experiment, so the same sweep built twice has the same ids in any
process. :func:`run_sweep` sends them to a :class:`concurrent.futures.Executor` (a local process
pool by default, or a Dask cluster's ``Client.get_executor()``) and appends one JSON line per
finished run to ``results.jsonl`` in the output folder: an interrupted sweep started again skips
every run already in the file, and a run that raises is recorded with its error.

This module knows nothing of controllers: the caller passes the function that turns one
experiment dict into its metrics (``wmm sweep`` passes :func:`wmm_pin.cli.sweep.run_point`).

Parameters are named by dotted paths into the experiment tables, ``"sim.disturbance"``,
``"scenario.initial_error"``, ``"gains.gamma_y"``, ``"robot.half_track"``. A grid gives each path
a list of values (every combination is run); random ranges give each path ``[low, high]`` (a
number drawn uniformly) or a list of such pairs (a vector drawn component-wise).
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import functools
import hashlib
import itertools
import json
import logging
import math
import os
import statistics
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wmm_pin.errors import InvalidParameter, WmmError

logger = logging.getLogger(__name__)

#: The append-only results file in a sweep's output folder.
RESULTS_FILE = "results.jsonl"
#: The sweep's description, written when it starts.
SWEEP_FILE = "sweep.json"
#: Thresholds of the convergence fractions [m].
CONVERGENCE_KEYS = {"1mm": "time_to_1mm_s", "1cm": "time_to_1cm_s"}

#: Largest number of runs of one sweep.
MAX_RUNS = 1_000_000

RunFunction = Callable[[dict], dict]


class SweepInterrupted(WmmError):
    """The executor stopped running runs (a worker died, a future was cancelled).

    The runs recorded so far are kept; starting the sweep again resumes it.
    """


def canonical_json(value: object) -> str:
    """JSON with sorted keys and no spaces: the same text for equal data."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_id(experiment: Mapping) -> str:
    """The stable id of an experiment: the first 16 hex digits of its canonical JSON's SHA-256."""
    return hashlib.sha256(canonical_json(experiment).encode()).hexdigest()[:16]


def set_path(tables: dict, path: str, value: object) -> None:
    """Set ``tables[a][b]... = value`` for the dotted ``path`` ``"a.b..."``, creating tables."""
    parts = path.split(".")
    if not path or any(not p for p in parts):
        raise InvalidParameter(path or "(empty)", "expected a dotted path like 'sim.disturbance'")
    node = tables
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise InvalidParameter(path, f"{part!r} is not a table")
        node = child
    node[parts[-1]] = value


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep.

    Attributes:
        index: Position in the sweep.
        params: The varied parameters, by dotted path.
        seed: The run's seed (also set as ``sim.seed`` in ``experiment``).
        experiment: The complete experiment tables.
        run_id: Stable id (see :func:`run_id`).
    """

    index: int
    params: dict
    seed: int
    experiment: dict
    run_id: str


def _draw(spec: object, path: str, rng: np.random.Generator) -> float | list[float]:
    """A uniform draw from ``[low, high]`` or a list of such pairs."""
    if _is_pair(spec):
        low, high = _bounds(spec, path)
        return float(rng.uniform(low, high))
    if isinstance(spec, list | tuple) and spec and all(_is_pair(s) for s in spec):
        bounds = [_bounds(s, f"{path}[{i}]") for i, s in enumerate(spec)]
        return [float(rng.uniform(lo, hi)) for lo, hi in bounds]
    raise InvalidParameter(path, f"expected [low, high] or a list of them, got {spec!r}")


def _is_pair(spec: object) -> bool:
    return (
        isinstance(spec, list | tuple)
        and len(spec) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in spec)
    )


def _bounds(spec: Sequence, path: str) -> tuple[float, float]:
    low, high = float(spec[0]) + 0.0, float(spec[1]) + 0.0  # + 0.0: no negative zero
    if not (math.isfinite(low) and math.isfinite(high)) or low > high:
        raise InvalidParameter(path, f"expected finite low <= high, got {list(spec)}")
    return low, high


class Sweep:
    """A list of runs sharing a base experiment.

    Args:
        base: The experiment tables every run starts from.
        runs: The runs.
    """

    def __init__(self, base: Mapping, runs: Sequence[SweepRun]) -> None:
        """Hold ``runs``; most users call :meth:`build`."""
        self.base = copy.deepcopy(dict(base))
        self.runs = tuple(runs)
        ids = [r.run_id for r in self.runs]
        if len(set(ids)) != len(ids):
            raise InvalidParameter("runs", "two runs are the same experiment with the same seed")

    @classmethod
    def build(
        cls,
        base: Mapping,
        *,
        grid: Mapping[str, Sequence] | None = None,
        ranges: Mapping[str, object] | None = None,
        samples: int = 1,
        seed: int = 0,
    ) -> Sweep:
        """Every grid point, ``samples`` times, each time with fresh draws and a fresh seed.

        Args:
            base: The experiment tables every run starts from.
            grid: Values of each parameter; every combination is a grid point.
            ranges: ``[low, high]`` (or a list of pairs) of each randomly drawn parameter.
            samples: Runs per grid point.
            seed: Seed of the draws and of the runs' seeds.

        Raises:
            InvalidParameter: A malformed path, range or value list, or ``samples`` < 1.
        """
        grid = dict(grid or {})
        ranges = dict(ranges or {})
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise InvalidParameter("samples", f"expected an integer >= 1, got {samples!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InvalidParameter("seed", f"expected an integer >= 0, got {seed!r}")
        for path, values in grid.items():
            if not isinstance(values, list | tuple) or not values:
                raise InvalidParameter(path, f"expected a non-empty list of values, got {values!r}")
        count = samples * math.prod(len(v) for v in grid.values())
        if count > MAX_RUNS:
            raise InvalidParameter(
                "samples", f"the sweep would have {count} runs, more than {MAX_RUNS}"
            )
        both = set(grid) & set(ranges)
        if both:
            raise InvalidParameter(sorted(both)[0], "is both on the grid and drawn at random")
        rng = np.random.default_rng(seed)
        runs = []
        points = itertools.product(*grid.values()) if grid else [()]
        for point in points:
            for _ in range(samples):
                params = dict(zip(grid, point, strict=True))
                run_seed = int(rng.integers(0, 2**31 - 1))
                for path, spec in ranges.items():
                    params[path] = _draw(spec, path, rng)
                runs.append(_make_run(base, params, run_seed, len(runs)))
        return cls(base, runs)

    def __len__(self) -> int:
        """Number of runs."""
        return len(self.runs)

    def digest(self) -> str:
        """A hash of every run id, in order: equal for the same sweep."""
        return hashlib.sha256(",".join(r.run_id for r in self.runs).encode()).hexdigest()[:16]

    def describe(self) -> dict:
        """The sweep as JSON-serialisable data (what ``sweep.json`` holds)."""
        return {
            "digest": self.digest(),
            "base": self.base,
            "runs": [
                {"index": r.index, "id": r.run_id, "seed": r.seed, "params": r.params}
                for r in self.runs
            ],
        }


def _make_run(base: Mapping, params: Mapping, seed: int, index: int) -> SweepRun:
    experiment = copy.deepcopy(dict(base))
    for path, value in params.items():
        set_path(experiment, path, value)
    set_path(experiment, "sim.seed", seed)
    check_json(experiment)
    return SweepRun(index, dict(params), seed, experiment, run_id(experiment))


def check_json(value: object, path: str = "") -> None:
    """Raise :class:`InvalidParameter` naming the first entry of ``value`` that JSON cannot hold.

    Accepted: tables with string keys, lists, strings, booleans, integers and finite floats.
    """
    name = path or "experiment"
    if isinstance(value, dict):
        for key, item in value.items():
            if not isinstance(key, str):
                raise InvalidParameter(name, f"has a key that is not a string: {key!r}")
            check_json(item, f"{path}.{key}" if path else key)
    elif isinstance(value, list | tuple):
        for i, item in enumerate(value):
            check_json(item, f"{name}[{i}]")
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidParameter(name, f"must be finite, got {value}")
    elif value is not None and not isinstance(value, str | int | bool):
        raise InvalidParameter(name, f"is not JSON data: {value!r}")


def execute_run(run_fn: RunFunction, run: SweepRun) -> dict:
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


def _record(run: SweepRun, status: str, metrics, error, wall: float) -> dict:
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


def read_results(folder: str | Path, *, repair: bool = False) -> list[dict]:
    """The records of a results folder, in file order.

    A last line cut short (the sweep was killed while writing it) is ignored, and removed from
    the file when ``repair`` is set; any other line that is not a JSON record is skipped with a
    warning.
    """
    path = Path(folder) / RESULTS_FILE
    if not path.is_file():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        logger.warning("%s: ignoring a truncated last line (%d bytes)", path, len(data) - cut)
        data = data[:cut]
        if repair:
            with path.open("r+b") as handle:
                handle.truncate(cut)
    records = []
    for number, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            logger.warning("%s:%d: not a JSON line, skipped", path, number)
            continue
        if isinstance(record, dict) and isinstance(record.get("id"), str):
            records.append(record)
        else:
            logger.warning("%s:%d: not a run record, skipped", path, number)
    return records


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
        folder: The output folder (created); it holds ``sweep.json`` and ``results.jsonl``.
        executor: Where runs go; a local :class:`~concurrent.futures.ProcessPoolExecutor` of
            ``workers`` processes (shut down at the end) when ``None``.
        workers: Processes of the local pool (the CPU count by default).
        max_in_flight: Runs submitted ahead of the results (twice the workers for the local
            pool, 256 for another executor), so that an interrupt stops soon.
        progress: Called as ``progress(done, total)`` after every run, ``done`` counting the
            runs skipped.
        retry_failed: Run again the runs recorded as failed.

    Returns:
        The counts of runs skipped, run and failed.

    Raises:
        InvalidParameter: ``folder`` holds the results of a different sweep, or ``workers`` is
            not a positive integer.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    description = folder / SWEEP_FILE
    if description.is_file():
        try:
            previous = json.loads(description.read_text(encoding="utf-8")).get("digest")
        except (json.JSONDecodeError, AttributeError):
            previous = None
        if previous != sweep.digest():
            raise InvalidParameter(
                "out",
                f"{folder} holds the results of a different sweep (digest {previous}, this one "
                f"{sweep.digest()}); give another folder",
            )
    else:
        description.write_text(json.dumps(sweep.describe(), indent=1) + "\n", encoding="utf-8")
    finished = {
        r["id"]
        for r in read_results(folder, repair=True)
        if r.get("status") == "ok" or not retry_failed
    }
    todo = [run for run in sweep.runs if run.run_id not in finished]
    skipped = len(sweep.runs) - len(todo)
    total = len(sweep.runs)
    if skipped:
        logger.info("%s: %d of %d runs already done", folder, skipped, total)
    own = executor is None
    if own:
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
        ):
            raise InvalidParameter("workers", f"expected an integer >= 1, got {workers!r}")
        workers = workers or os.cpu_count() or 1
        executor = cf.ProcessPoolExecutor(max_workers=workers)
        window = max_in_flight or 2 * workers
    else:
        window = max_in_flight or 256
    task = functools.partial(execute_run, run_fn)
    done = skipped
    ran = failed = 0
    if progress is not None:
        progress(done, total)
    pending: dict[cf.Future, SweepRun] = {}
    queue = iter(todo)
    try:
        with (folder / RESULTS_FILE).open("a", encoding="utf-8") as out:
            _fill(executor, task, queue, pending, window)
            while pending:
                finished_now, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                for future in finished_now:
                    run = pending.pop(future)
                    record = _outcome(future, run)
                    out.write(json.dumps(record, allow_nan=False) + "\n")
                    out.flush()
                    ran += 1
                    failed += record["status"] != "ok"
                    done += 1
                    if progress is not None:
                        progress(done, total)
                _fill(executor, task, queue, pending, window)
    finally:
        for future in pending:
            future.cancel()
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    return SweepOutcome(total, skipped, ran, failed, folder / RESULTS_FILE)


def _fill(executor, task, queue, pending: dict, window: int) -> None:
    while len(pending) < window:
        run = next(queue, None)
        if run is None:
            return
        pending[executor.submit(task, run)] = run


def _outcome(future: cf.Future, run: SweepRun) -> dict:
    """The record of a finished future.

    A run's own exceptions are already records (:func:`execute_run`); an exception here comes
    from the executor. A broken pool or a cancelled future stops the sweep (the runs it took
    down never ran, so recording them as failed would keep them from being resumed); any
    other executor error is recorded as the run's failure.
    """
    try:
        return future.result()
    except (cf.CancelledError, cf.BrokenExecutor) as exc:
        raise SweepInterrupted(
            f"the executor stopped at run {run.index} ({type(exc).__name__}: {exc}); the runs "
            "recorded so far are kept, start the sweep again to resume"
        ) from exc
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        return _record(run, "failed", None, f"{type(exc).__name__}: {exc}", math.nan)


def _fraction(count: int, total: int) -> float | None:
    return count / total if total else None


def summarize(records: Iterable[dict]) -> dict:
    """Figures of a sweep's records (the last record of each run id counts).

    Convergence to 1 mm (1 cm) means the run's base position error stays below it from some
    time to the end of the run (``time_to_1mm_s`` is not ``None``); a failed run has not
    converged. Fractions are over every run recorded.

    Returns:
        ``runs``, ``ok``, ``failed``, ``converged_1mm``, ``converged_1cm``,
        ``converged_1mm_fraction``, ``converged_1cm_fraction``, ``time_to_1mm_s_median`` and
        ``time_to_1cm_s_median`` (over converged runs; ``None`` without any), and
        ``by_disturbance``: rows ``{"low", "high", "runs", "converged_1mm_fraction",
        "converged_1cm_fraction"}`` over 8 equal bins of the disturbance amplitude (see
        :func:`disturbance_amplitude`).
    """
    latest: dict[str, dict] = {}
    for record in records:
        latest[record["id"]] = record
    runs = sorted(latest.values(), key=lambda r: r.get("index", 0))
    ok = [r for r in runs if r.get("status") == "ok" and isinstance(r.get("metrics"), dict)]
    result: dict = {"runs": len(runs), "ok": len(ok), "failed": len(runs) - len(ok)}
    for label, key in CONVERGENCE_KEYS.items():
        times = [r["metrics"][key] for r in ok if r["metrics"].get(key) is not None]
        result[f"converged_{label}"] = len(times)
        result[f"converged_{label}_fraction"] = _fraction(len(times), len(runs))
        result[f"time_to_{label}_s_median"] = statistics.median(times) if times else None
    result["by_disturbance"] = _by_disturbance(runs)
    return result


def disturbance_amplitude(record: dict) -> float:
    """The run's disturbance amplitude: ``sim.disturbance`` a_v, or a_w when a_v is 0 [m/s]."""
    values = record.get("experiment", {}).get("sim", {}).get("disturbance", [0.0, 0.0])
    try:
        a_v, a_w = float(values[0]), float(values[1])
    except (TypeError, ValueError, IndexError):
        return 0.0
    return a_v if a_v > 0 else a_w


def _by_disturbance(runs: list[dict], bins: int = 8) -> list[dict]:
    if not runs:
        return []
    amplitudes = np.array([disturbance_amplitude(r) for r in runs])
    top = float(amplitudes.max())
    edges = np.linspace(0.0, top, bins + 1) if top > 0 else np.array([0.0, 0.0])
    rows = []
    for i in range(len(edges) - 1):
        low, high = float(edges[i]), float(edges[i + 1])
        last = i == len(edges) - 2
        inside = [
            r
            for r, a in zip(runs, amplitudes, strict=True)
            if low <= a < high or (last and a == high)
        ]
        row = {"low": low, "high": high, "runs": len(inside)}
        for label, key in CONVERGENCE_KEYS.items():
            count = sum(
                1
                for r in inside
                if r.get("status") == "ok" and (r.get("metrics") or {}).get(key) is not None
            )
            row[f"converged_{label}_fraction"] = _fraction(count, len(inside))
        rows.append(row)
    return rows
