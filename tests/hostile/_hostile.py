"""Helpers of the hostile-input suite: case counts, example budgets, the hang guard."""

from __future__ import annotations

import os
import signal
from collections import Counter
from contextlib import contextmanager

#: Cases tried and their outcome, by suite: {"urdf": Counter({"model": n, "WmmError": m})}.
CASES: dict[str, Counter] = {}

#: Scales every suite's number of examples (``WMM_HOSTILE_SCALE=10`` for a longer campaign).
SCALE = float(os.environ.get("WMM_HOSTILE_SCALE", "1"))

#: A case that takes longer than this is a hang [s].
HANG_SECONDS = 20


def examples(count: int) -> int:
    return max(1, round(count * SCALE))


class Hang(BaseException):
    """A case ran past its time (a ``BaseException``: no ``except`` of the code takes it)."""


@contextmanager
def no_hang(seconds: float = HANG_SECONDS):
    """Fail a case that runs longer than ``seconds`` (SIGALRM; the main thread only)."""

    def expire(signum, frame):  # not an OSError: the command line's last resort must not eat it
        raise Hang(f"a hostile case ran for more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
