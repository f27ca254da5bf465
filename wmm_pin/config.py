"""Reading experiment files: TOML with errors that name the file and the field."""

from __future__ import annotations

import tomllib
from pathlib import Path

from wmm_pin.errors import InvalidParameter


def read_toml(
    path: str | Path, field: str, error: type[InvalidParameter] = InvalidParameter
) -> dict:
    """The tables of a TOML file.

    Args:
        path: The file.
        field: What the file is, for the error (``"experiment"``, ``"config"``, ``"sweep"``).
        error: The :class:`~wmm_pin.errors.InvalidParameter` subclass to raise.

    Raises:
        InvalidParameter: (or ``error``) The file is missing, unreadable, or not valid TOML.
    """
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(field, f"file not found: {path}") from None
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise error(field, f"{path}: not valid TOML ({exc})") from None
