"""Output helpers shared by the run commands: JSON metrics, figures, logs, a progress bar."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

STDOUT_NAMES = ("-", "/dev/stdout")


def clean_json(value):
    """Metrics with non-finite floats as ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: clean_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean_json(v) for v in value]
    return value


def write_json(data: dict, target: str) -> None:
    """Write ``data`` as JSON to a file, or to standard output for ``-`` and ``/dev/stdout``."""
    text = json.dumps(clean_json(data), indent=2)
    if target in STDOUT_NAMES:
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
        return
    path = Path(target)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + "\n")


def report_stream(json_target: str | None):
    """Where human-readable lines go: standard error when the JSON goes to standard output."""
    return sys.stderr if json_target in STDOUT_NAMES else sys.stdout


class ProgressBar:
    """A progress bar on standard error, shown once a run has taken more than ``delay`` seconds.

    It draws only on a terminal, or when the environment sets ``WMM_PROGRESS=1``.
    """

    def __init__(self, label: str, delay: float = 1.0, width: int = 30) -> None:
        """Start the clock."""
        self.label, self.delay, self.width = label, delay, width
        self.start = time.perf_counter()
        self.enabled = sys.stderr.isatty() or os.environ.get("WMM_PROGRESS") == "1"
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        """Update with ``done`` of ``total`` steps."""
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        if elapsed < self.delay and not self.drawn:
            return
        fraction = done / total if total else 1.0
        filled = int(self.width * fraction)
        rate = done / elapsed if elapsed > 0 else 0.0
        bar = "#" * filled + "." * (self.width - filled)
        sys.stderr.write(
            f"\r{self.label} [{bar}] {100 * fraction:5.1f}% {done}/{total} ({rate:,.0f}/s)"
        )
        sys.stderr.flush()
        self.drawn = True

    def close(self) -> None:
        """End the line if anything was drawn."""
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
