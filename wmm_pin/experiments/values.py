"""The kinds of value an experiment file holds, each with its check and its description.

A value type checks what a TOML file (or a flag, or a Python caller) gave for one key and
returns it in its canonical form (floats, tuples), or raises
:class:`~wmm_pin.errors.InvalidParameter` naming the dotted key. Messages describe what was
wrong without quoting the file's text: a number out of range is given, a string or a table
is only named as such.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from wmm_pin.errors import InvalidParameter

#: Largest magnitude of a finite number in an experiment: beyond it every quantity (lengths in
#: m, gains, stiffnesses in N/m, periods in s) is a mistake, and sums of squares overflow.
MAX_MAGNITUDE = 1e9


class ValueType(Protocol):
    """What one key accepts."""

    def check(self, value: object, field: str) -> object:
        """``value`` in canonical form, or :class:`InvalidParameter` naming ``field``."""
        ...

    def describe(self) -> str:
        """The accepted values in words (for the error messages and the documentation)."""
        ...


def kind_of(value: object) -> str:
    """What ``value`` is, in words that never quote a string, list or table it holds."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float | np.integer | np.floating):
        return f"{float(value):.6g}"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list | tuple):
        return f"a list of {len(value)}"
    return f"a {type(value).__name__}"


def plain_name(name: str) -> bool:
    """Whether a section, key or joint name from a file may be named in a message.

    Short printable ASCII without spaces: a longer name, or one with a line break, could make
    the one-line message a page or fake a second line.
    """
    return 0 < len(name) <= 64 and name.isascii() and name.isprintable() and " " not in name


def _wrong(value: object, field: str, expected: str) -> InvalidParameter:
    return InvalidParameter(field, f"expected {expected}, got {kind_of(value)}")


def _is_number(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)


@dataclass(frozen=True)
class Number:
    """A real number within a range.

    Attributes:
        low: Smallest value (``None``: no bound).
        high: Largest value (``None``: no bound).
        low_open: ``low`` itself is excluded.
        high_open: ``high`` itself is excluded.
        allow_inf: Infinite values are accepted (the dataclass that takes it checks further).
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    allow_inf: bool = False

    def check(self, value: object, field: str) -> float:
        """The value as a float."""
        if not _is_number(value):
            raise _wrong(value, field, "a number")
        number = float(value)  # type: ignore[arg-type]
        if math.isnan(number) or (math.isinf(number) and not self.allow_inf):
            raise InvalidParameter(field, f"must be finite, got {number}")
        if math.isfinite(number) and abs(number) > MAX_MAGNITUDE:
            raise InvalidParameter(
                field, f"must be within {MAX_MAGNITUDE:g} in magnitude, got {number:.6g}"
            )
        if self.low is not None and (number < self.low or (self.low_open and number == self.low)):
            raise InvalidParameter(field, f"must be {self._bounds()}, got {number:.6g}")
        if self.high is not None and (
            number > self.high or (self.high_open and number == self.high)
        ):
            raise InvalidParameter(field, f"must be {self._bounds()}, got {number:.6g}")
        return number + 0.0  # no negative zero

    def _bounds(self) -> str:
        if self.low == 0 and self.low_open and self.high is None:
            return "positive"
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        return " and ".join(parts) if parts else "finite"

    def describe(self) -> str:
        """``number``, with its range."""
        if self.low is None and self.high is None:
            return "number" + (" (inf allowed)" if self.allow_inf else "")
        bounds = self._bounds()
        return "number > 0" if bounds == "positive" else f"number {bounds}"


@dataclass(frozen=True)
class Integer:
    """A whole number within a range (a float such as ``2.0`` is refused).

    Attributes:
        low: Smallest value (``None``: no bound).
        high: Largest value (``None``: no bound).
    """

    low: int | None = None
    high: int | None = None

    def check(self, value: object, field: str) -> int:
        """The value as an int."""
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise _wrong(value, field, "an integer")
        number = int(value)
        if (self.low is not None and number < self.low) or (
            self.high is not None and number > self.high
        ):
            raise InvalidParameter(field, f"must be {self._bounds()}, got {_short(number)}")
        return number

    def _bounds(self) -> str:
        if self.low is not None and self.high is not None:
            return f"from {self.low} to {self.high}"
        if self.low is not None:
            return f">= {self.low}"
        return f"<= {self.high}" if self.high is not None else "an integer"

    def describe(self) -> str:
        """``integer``, with its range."""
        return f"integer {self._bounds()}" if self.low is not None or self.high else "integer"


def _short(number: int) -> str:
    text = str(number)
    return text if len(text) <= 12 else f"{float(number):.3g}"


@dataclass(frozen=True)
class Text:
    """A non-empty string (a name, or a file when ``file`` is set).

    Attributes:
        file: The value may be a file: a relative path is resolved against the folder of the
            experiment file when the file is there.
    """

    file: bool = False

    def check(self, value: object, field: str) -> str:
        """The string."""
        if not isinstance(value, str) or not value.strip():
            raise _wrong(value, field, "a non-empty string")
        return value

    def describe(self) -> str:
        """``name`` or ``name or file``."""
        return "name or file" if self.file else "name"


@dataclass(frozen=True)
class Choice:
    """One of a few names.

    Attributes:
        options: The names accepted.
        integers: Whole numbers are accepted as their decimal name (``name = 2``).
    """

    options: tuple[str, ...]
    integers: bool = False

    def check(self, value: object, field: str) -> str:
        """The name."""
        if self.integers and isinstance(value, int) and not isinstance(value, bool):
            value = str(value)
        if not isinstance(value, str):
            raise _wrong(value, field, f"one of {', '.join(self.options)}")
        if value not in self.options:
            raise InvalidParameter(field, f"not one of {', '.join(self.options)}")
        return value

    def describe(self) -> str:
        """``one of: a, b``."""
        return "one of " + ", ".join(f'"{o}"' for o in self.options)


@dataclass(frozen=True)
class Flag:
    """``true`` or ``false``."""

    def check(self, value: object, field: str) -> bool:
        """The boolean."""
        if not isinstance(value, bool):
            raise _wrong(value, field, "true or false")
        return value

    def describe(self) -> str:
        """``true or false``."""
        return "true or false"


@dataclass(frozen=True)
class Numbers:
    """A list of numbers, of a given length or any length.

    Attributes:
        size: Required length (``None``: any length, at least one).
        item: The type of each entry (any finite number by default).
    """

    size: int | None = None
    item: Number = Number()

    def check(self, value: object, field: str) -> tuple[float, ...]:
        """The numbers as a tuple of floats; an entry's error names ``field[i]``."""
        if not isinstance(value, list | tuple) or (
            len(value) != self.size if self.size is not None else not value
        ):
            raise _wrong(value, field, self._list())
        return tuple(self.item.check(v, f"{field}[{i}]") for i, v in enumerate(value))

    def _list(self) -> str:
        return f"a list of {self.size} numbers" if self.size else "a non-empty list of numbers"

    def describe(self) -> str:
        """``list of N numbers``, with the entries' range."""
        inner = self.item.describe()
        text = f"list of {self.size}" if self.size else "list of"
        return text + " numbers" + inner.removeprefix("number")


@dataclass(frozen=True)
class NumberRows:
    """A non-empty list of rows of ``width`` numbers each (``[[x, y, r], ...]``).

    Attributes:
        width: Numbers in each row.
    """

    width: int

    def check(self, value: object, field: str) -> tuple[tuple[float, ...], ...]:
        """The rows as tuples of floats; a row's error names ``field[i]``."""
        if not isinstance(value, list | tuple) or not value:
            raise _wrong(value, field, f"a non-empty list of lists of {self.width} numbers")
        row = Numbers(self.width)
        return tuple(row.check(v, f"{field}[{i}]") for i, v in enumerate(value))

    def describe(self) -> str:
        """``list of lists of N numbers``."""
        return f"list of lists of {self.width} numbers"


@dataclass(frozen=True)
class Names:
    """A list of non-empty strings, of a given length or any length.

    Attributes:
        size: Required length (``None``: any length, at least one).
    """

    size: int | None = None

    def check(self, value: object, field: str) -> tuple[str, ...]:
        """The names as a tuple."""
        if not isinstance(value, list | tuple) or (
            len(value) != self.size if self.size is not None else not value
        ):
            expected = f"a list of {self.size} names" if self.size else "a non-empty list of names"
            raise _wrong(value, field, expected)
        return tuple(Text().check(v, f"{field}[{i}]") for i, v in enumerate(value))

    def describe(self) -> str:
        """``list of N names``."""
        return f"list of {self.size} names" if self.size else "list of names"


@dataclass(frozen=True)
class NumberTable:
    """A table of names to numbers (``{ joint = value }``)."""

    def check(self, value: object, field: str) -> dict[str, float]:
        """The table as a dict of floats; an entry's error names ``field.name``."""
        if not isinstance(value, Mapping):
            raise _wrong(value, field, "a table of name = number")
        return {
            str(k): Number().check(v, f"{field}.{k}" if plain_name(str(k)) else field)
            for k, v in value.items()
        }

    def describe(self) -> str:
        """``table of name = number``."""
        return "table of name = number"
