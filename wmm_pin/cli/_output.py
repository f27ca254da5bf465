"""Output helpers shared by the run commands: JSON metrics, figures, logs, a progress bar."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path

from wmm_pin.errors import InvalidParameter

STDOUT_NAMES = ("-", "/dev/stdout")
#: Longest name of one file or folder most file systems take [characters].
NAME_MAX = 255


def check_output(field: str, target: str | None, *, folder: bool = False) -> None:
    """Refuse, before a run, an output path that cannot be written.

    Args:
        field: The flag (``"--json"``).
        target: The path given (``None``: the flag was not given; ``-`` is standard output).
        folder: The output is a folder (``--plots``), else a file.

    Raises:
        InvalidParameter: An empty name, a name too long, a folder where a file is expected
            (or a file where a folder is), a device or other special file, or a place where
            nothing can be created.
    """
    if target is None or (target in STDOUT_NAMES and not folder):
        return
    if not target.strip():
        raise InvalidParameter(field, "is an empty path")
    path = Path(target)
    if any(len(part.encode()) > NAME_MAX for part in path.parts):
        raise InvalidParameter(field, f"has a name longer than {NAME_MAX} characters")
    if path.resolve().is_relative_to("/proc") or path.resolve().is_relative_to("/sys"):
        raise InvalidParameter(field, f"{path} is in a system folder (/proc, /sys)")
    if path.exists() or path.is_symlink():
        if folder and not path.is_dir():
            raise InvalidParameter(field, f"{path} exists and is not a folder")
        if not folder and not path.is_file():
            kind = "a folder" if path.is_dir() else "not a regular file"
            raise InvalidParameter(field, f"{path} is {kind}")
        if not os.access(path, os.W_OK):
            raise InvalidParameter(field, f"{path} cannot be written")
        return
    _check_creatable(field, path, folder)


def _identity(target: str | Path) -> tuple[object, ...]:
    """What names one file: its device and inode when it exists, else its resolved path.

    The path is resolved first: ``sub/../input`` names ``input`` once a writer has made
    ``sub``, although ``sub`` does not exist yet (the review found a run writing its JSON over its
    own experiment file so).
    """
    try:
        resolved = os.path.realpath(target)
    except (OSError, ValueError):  # a name no system takes: refused elsewhere
        return ("path", os.path.abspath(target))
    try:
        status = os.stat(resolved)
    except (OSError, ValueError):  # missing
        return ("path", resolved)
    return ("inode", status.st_dev, status.st_ino)


def check_distinct(outputs: Mapping[str, str | None], inputs: Mapping[str, object]) -> None:
    """Refuse, before a run, an output that is one of its input files or another output.

    Args:
        outputs: Output paths by flag (``None`` or ``-``: not a file).
        inputs: Input files by field (the experiment file, a URDF, a scene, a log...); other
            values are ignored.

    Raises:
        InvalidParameter: Naming the output flag and the file it would overwrite.
    """
    taken: dict[tuple[object, ...], str] = {}
    for field, value in inputs.items():
        # (a file the run writes besides, such as a figure, is given as an input to protect)
        if isinstance(value, str | Path) and os.path.isfile(value):
            taken.setdefault(_identity(value), f"the {field} file: it would be overwritten")
    for flag, target in outputs.items():
        if target is None or target in STDOUT_NAMES:
            continue
        key = _identity(target)
        if key in taken:
            raise InvalidParameter(flag, f"{target} is {taken[key]}")
        taken[key] = f"written by {flag} too: one would overwrite the other"


def _check_creatable(field: str, path: Path, folder: bool) -> None:
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
        raise InvalidParameter(field, f"cannot create {path}: {ancestor} is no writable folder")
    if ancestor == path.parent and not folder:  # try it: /proc refuses new files
        try:
            with path.open("x"):
                pass
        except OSError as exc:
            raise InvalidParameter(field, f"cannot create {path}: {exc.strerror}") from None
        path.unlink()


def write_failed(field: str, exc: OSError) -> InvalidParameter:
    """The named error of an output that failed while it was written (a full disk)."""
    where = f" {exc.filename}" if exc.filename else ""
    return InvalidParameter(field, f"cannot write{where}: {exc.strerror or type(exc).__name__}")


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
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text + "\n")
    except OSError as exc:
        raise write_failed("--json", exc) from None


def report_stream(json_target: str | None):
    """Where human-readable lines go: standard error when the JSON goes to standard output."""
    return sys.stderr if json_target in STDOUT_NAMES else sys.stdout


class ProgressBar:
    """A progress bar on standard error, shown once a run has taken more than ``delay`` seconds.

    It draws only on a terminal, or when the environment sets ``WMM_PROGRESS=1``, which also
    draws it from the start (a run shorter than ``delay`` on a fast machine drew nothing).
    """

    def __init__(self, label: str, delay: float = 1.0, width: int = 30) -> None:
        """Start the clock."""
        forced = os.environ.get("WMM_PROGRESS") == "1"
        self.label, self.delay, self.width = label, 0.0 if forced else delay, width
        self.start = time.perf_counter()
        self.enabled = sys.stderr.isatty() or forced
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
