"""One sweep per results folder, and pool workers that do not outlive the sweep.

:func:`hold_lock` takes an exclusive ``flock`` on ``.sweep.lock`` in the results folder for the
whole sweep: a second sweep started on the same folder is a named error instead of a second
copy of every run. The system releases the lock when the process ends, however it ends.

:func:`die_with_parent` runs in every worker of the local process pool: the worker asks Linux
to kill it when its parent dies (``PR_SET_PDEATHSIG``) and, on every system, a thread ends it
once it has been re-parented, so that a ``SIGTERM`` or ``SIGKILL`` of the sweep stops its
workers too.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from wmm_pin.errors import InvalidParameter

#: The lock file in a results folder.
LOCK_FILE = ".sweep.lock"
#: How often a worker checks that its parent is alive [s].
PARENT_POLL = 0.5
_PR_SET_PDEATHSIG = 1


@contextmanager
def hold_lock(folder: Path) -> Iterator[None]:
    """Hold the results folder's lock while the block runs.

    Raises:
        InvalidParameter: Another sweep holds it (field ``out``), or the folder cannot be made.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle = open(folder / LOCK_FILE, "a+")  # noqa: SIM115 - held for the whole block
    except OSError as exc:
        raise InvalidParameter("out", f"cannot use {folder}: {exc.strerror or exc}") from None
    try:
        try:
            import fcntl
        except ImportError:  # no flock (Windows): no lock
            yield
            return
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise InvalidParameter(
                "out", f"{folder} is in use by another sweep; wait for it or give another folder"
            ) from None
        yield
    finally:
        handle.close()


def die_with_parent(parent: int) -> None:
    """Make this process (a pool worker) end when ``parent`` does."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):  # no prctl: the thread below does it
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="wmm-parent-watch", daemon=True).start()
