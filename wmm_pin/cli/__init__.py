"""The ``wmm`` command line: flags mapped to experiments, and printing.

Each subcommand lives in a module of this package that defines ``register(subparsers)``; the
module adds its parser and sets ``func`` to a function of the parsed arguments that returns the
exit status.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import select
import sys
from collections.abc import Sequence

from wmm_pin import __version__
from wmm_pin.errors import WmmError

#: Subcommand modules, in the order ``wmm --help`` lists them.
SUBCOMMANDS = ("inspect", "scenario", "track", "team", "run", "demo", "view", "sweep")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wmm``."""
    parser = argparse.ArgumentParser(prog="wmm", description="Wheeled mobile manipulators.")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(f"wmm_pin.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``wmm``; library errors become a one-line message and exit status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING)
    try:
        status = args.func(args)
        if sys.stdout is not None:  # (None: started with standard output closed)
            sys.stdout.flush()  # a reader gone shows here, not as a traceback at exit
        return status
    except BrokenPipeError as exc:
        if not _reader_gone():  # another pipe or socket (a server's): an error like any
            return _os_error(exc)
        return 141  # ``wmm inspect ... | head``, as a command killed by SIGPIPE (see finally)
    except WmmError as exc:
        print(f"wmm: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except OSError as exc:  # a last resort: the commands check their paths before they run
        return _os_error(exc)
    except RecursionError:
        print("wmm: error: an input is nested too deeply", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wmm: interrupted", file=sys.stderr)
        return 130
    finally:
        if _reader_gone():  # the reader has what it wanted: nothing more to write to that pipe
            _discard_stdout()


def _os_error(exc: OSError) -> int:
    where = f"{exc.filename}: " if exc.filename else ""
    print(f"wmm: error: {_one_line(where)}{exc.strerror or type(exc).__name__}", file=sys.stderr)
    return 2


def _one_line(text: str) -> str:
    """``text`` with its line breaks and other unprintable characters escaped, as repr does."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _reader_gone() -> bool:
    """Whether standard output is a pipe whose reading end is closed (poll's POLLERR)."""
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (AttributeError, OSError, ValueError):  # no file descriptor (None, a test's capture)
        return False


def _discard_stdout() -> None:
    """Point standard output at the null device, so that nothing is written to the closed pipe."""
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, sys.stdout.fileno())
    os.close(null)
