"""Reading experiment files: TOML with errors that name the file and the field."""

from __future__ import annotations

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
        InvalidParameter: (or ``error``) The file is missing, unreadable, too large, not UTF-8,
            nested too deeply, or not valid TOML. A UTF-8 byte order mark is skipped.
    """
    path = Path(path)
    try:
        if path.stat().st_size > MAX_TOML_BYTES:
            raise error(field, f"{path}: larger than {MAX_TOML_BYTES} bytes")
        text = path.read_bytes().decode("utf-8").removeprefix("\ufeff")  # a BOM is no error
        return tomllib.loads(text)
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
