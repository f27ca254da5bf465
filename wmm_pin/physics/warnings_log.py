"""MuJoCo's warnings sent to the log instead of the terminal and ``./MUJOCO_LOG.TXT``.

MuJoCo prints a warning (a singular inertia, an unstable simulation) on standard output and
appends it to ``MUJOCO_LOG.TXT`` in the working folder, unless a handler is set; its model
compiler turns them into Python warnings. A command's output is one line on failure, so every
call into MuJoCo that may warn runs in :func:`logged_warnings` (or :func:`quietly`, its cheap
form for the step), which sends them to this module's logger at debug level.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import mujoco

logger = logging.getLogger("wmm_pin.physics")


def log_warning(message: str) -> None:
    """MuJoCo's warning handler: the message to the log, at debug level."""
    logger.debug("MuJoCo: %s", message.strip())


@contextmanager
def logged_warnings() -> Iterator[None]:
    """MuJoCo's warnings, and the compiler's Python warnings, go to the log in the block."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(log_warning)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield
        for warning in caught:
            log_warning(str(warning.message))
    finally:
        mujoco.set_mju_user_warning(previous)


def quietly(function: Callable[..., None], *args: object) -> None:
    """``function(*args)`` (a MuJoCo step) with MuJoCo's warnings sent to the log."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(log_warning)
    try:
        function(*args)
    finally:
        mujoco.set_mju_user_warning(previous)
