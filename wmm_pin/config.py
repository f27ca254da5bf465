"""Reading experiment files: TOML with errors that name the file and the field."""

from __future__ import annotations

import stat
import tomllib
from pathlib import Path

from wmm_pin.errors import InvalidParameter

#: Largest experiment, sweep or config file [bytes].
MAX_TOML_BYTES = 1024 * 1024


def read_toml(
    path: str | Path, field: str, error: type[InvalidParameter] = InvalidParameter
) -> dict:
    """The tables of a TOML file.

    Args:
        path: The file.
        field: What the file is, for the error (``"experiment"``, ``"config"``, ``"sweep"``).
        error: The :class:`~wmm_pin.errors.InvalidParameter` subclass to raise.

    Raises:
        InvalidParameter: (or ``error``) The file is missing, a folder, a device or fifo,
            unreadable, too large, not UTF-8, nested too deeply, or not valid TOML. A UTF-8
            byte order mark is skipped.
    """
    path = Path(path)
    if "\0" in str(path):  # stat raises ValueError
        raise error(field, "the file name holds a NUL character")
    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise error(field, f"{path}: is a folder")
        if not stat.S_ISREG(info.st_mode):  # /dev/zero never ends, a fifo may never answer
            raise error(field, f"{path}: is not a regular file")
        if info.st_size > MAX_TOML_BYTES:
            raise error(field, f"{path}: larger than {MAX_TOML_BYTES} bytes")
        with path.open("rb") as stream:  # at most the limit, should the file grow meanwhile
            data = stream.read(MAX_TOML_BYTES + 1)
        if len(data) > MAX_TOML_BYTES:
            raise error(field, f"{path}: larger than {MAX_TOML_BYTES} bytes")
        text = data.decode("utf-8").removeprefix("\ufeff")  # a BOM is no error
        return _loads(text)
    except FileNotFoundError:
        raise error(field, f"file not found: {path}") from None
    except UnicodeDecodeError:
        raise error(field, f"{path}: not UTF-8 text") from None
    except RecursionError:
        raise error(field, f"{path}: arrays or tables nested too deeply") from None
    except OSError as exc:
        raise error(field, f"{path}: cannot read ({exc.strerror or type(exc).__name__})") from None
    except tomllib.TOMLDecodeError as exc:  # its message gives a line and column, no text
        raise error(field, f"{path}: not valid TOML ({exc})") from None
    except _TooManyDigits:
        raise error(field, f"{path}: an integer of too many digits to read") from None


class _TooManyDigits(Exception):
    """An integer of the file has more digits than ``int()`` converts (a ``ValueError``)."""


def _loads(text: str) -> dict:
    """``tomllib.loads``, its ``ValueError`` for an integer too long as :class:`_TooManyDigits`."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        raise
    except ValueError:
        raise _TooManyDigits from None
