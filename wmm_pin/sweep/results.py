"""Results of sweeps: the JSON-lines file of a results folder, and its summary."""

from __future__ import annotations

import json
import logging
import math
import statistics
from collections.abc import Iterable
from pathlib import Path

import numpy as np

logger = logging.getLogger(__name__)

#: The append-only results file in a sweep's output folder.
RESULTS_FILE = "results.jsonl"
#: The sweep's description, written when it starts.
SWEEP_FILE = "sweep.json"
#: Thresholds of the convergence fractions [m].
CONVERGENCE_KEYS = {"1mm": "time_to_1mm_s", "1cm": "time_to_1cm_s"}
#: Metrics whose distribution over the successful runs the summary gives.
DISTRIBUTION_KEYS = ("peak_w", "peak_v", "tv_w_over_tv_wd", "time_to_1mm_s")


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
        except ValueError:  # not JSON, or an integer of more than 4300 digits
            logger.warning("%s:%d: not a JSON line, skipped", path, number)
            continue
        if is_record(record):
            records.append(record)
        else:
            logger.warning("%s:%d: not a run record, skipped", path, number)
    return records


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def is_record(record: object) -> bool:
    """Whether ``record`` has the shape :func:`~wmm_pin.sweep.execute.execute_run` writes.

    An ``id`` string, a ``status`` of ``"ok"`` or ``"failed"``, an integer ``index`` when
    given, ``metrics`` a table (or ``None``) whose convergence times are numbers or ``None``,
    ``experiment`` and ``params`` tables when given.
    """
    if not isinstance(record, dict) or not isinstance(record.get("id"), str):
        return False
    if record.get("status") not in ("ok", "failed"):
        return False
    index = record.get("index", 0)
    if isinstance(index, bool) or not isinstance(index, int):
        return False
    if any(not isinstance(record.get(k, {}), dict) for k in ("experiment", "params")):
        return False
    metrics = record.get("metrics")
    if metrics is None:
        return record["status"] == "failed"
    if not isinstance(metrics, dict):
        return False
    return all(metrics.get(k) is None or _number(metrics[k]) for k in CONVERGENCE_KEYS.values())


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
        :func:`disturbance_amplitude`), and for each of :data:`DISTRIBUTION_KEYS` its
        distribution ``{"runs", "median", "p95", "max"}`` over the successful runs where it is
        a finite number (``None`` without any; p95 by linear interpolation).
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
    for key in DISTRIBUTION_KEYS:
        result[key] = _distribution([r["metrics"].get(key) for r in ok])
    return result


def _distribution(values: list) -> dict | None:
    finite = np.array(
        [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)], float
    )
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return None
    return {
        "runs": int(finite.size),
        "median": float(np.median(finite)),
        "p95": float(np.percentile(finite, 95.0)),
        "max": float(finite.max()),
    }


def disturbance_amplitude(record: dict) -> float:
    """The run's disturbance amplitude: ``sim.disturbance`` a_v, or a_w when a_v is 0 [m/s]."""
    sim = record.get("experiment", {}).get("sim", {})
    values = sim.get("disturbance", [0.0, 0.0]) if isinstance(sim, dict) else None
    try:
        a_v, a_w = float(values[0]), float(values[1])  # type: ignore[index]
    except (TypeError, ValueError, IndexError, KeyError):
        return 0.0
    amplitude = a_v if a_v > 0 else a_w
    return amplitude if math.isfinite(amplitude) else 0.0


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
        row: dict[str, float | int | None] = {"low": low, "high": high, "runs": len(inside)}
        for label, key in CONVERGENCE_KEYS.items():
            count = sum(
                1
                for r in inside
                if r.get("status") == "ok" and (r.get("metrics") or {}).get(key) is not None
            )
            row[f"converged_{label}_fraction"] = _fraction(count, len(inside))
        rows.append(row)
    return rows
