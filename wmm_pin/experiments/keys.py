"""The pieces of a schema: :class:`Key`, :class:`Section` (of keys), :class:`Schema` (of sections).

:func:`dataclass_section` reads a section off a parameter dataclass (its fields, defaults and
docstring), so that a tracker's gains are declared once, in the tracker.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.values import (
    Flag,
    Integer,
    Number,
    NumberRows,
    Text,
    ValueType,
    plain_name,
)


class _Required:
    """The default of a key that must be given when its section is."""

    def __repr__(self) -> str:
        return "required"


#: Default of a key its section cannot do without.
REQUIRED = _Required()


@dataclass(frozen=True)
class Key:
    """One key of a section.

    Attributes:
        name: The key.
        type: What it accepts (its range included).
        default: Its value when not given (``None``: unset, the doc says what that means;
            :data:`REQUIRED`: must be given when the section is).
        doc: What it means.
        unit: Its unit, as ``[m/s]`` would say it (empty when it has none).
        per_robot: In a team file, one value for every robot or a list of one per robot.
    """

    name: str
    type: ValueType
    default: object
    doc: str
    unit: str = ""
    per_robot: bool = False

    def with_default(self, default: object) -> Key:
        """The same key with another default (a kind that defaults it differently)."""
        return dataclasses.replace(self, default=default)


@dataclass(frozen=True)
class Section:
    """One table of an experiment file.

    Attributes:
        name: The table's name.
        keys: Its keys.
        doc: What it describes.
    """

    name: str
    keys: tuple[Key, ...]
    doc: str

    def key(self, name: str) -> Key:
        """The key called ``name``.

        Raises:
            InvalidParameter: No such key (the valid ones are listed).
        """
        for key in self.keys:
            if key.name == name:
                return key
        field = f"{self.name}.{name}" if plain_name(name) else self.name
        raise InvalidParameter(field, f"unknown key; valid keys: {', '.join(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        """The key names, in order."""
        return tuple(k.name for k in self.keys)


@dataclass(frozen=True)
class Schema:
    """One kind of experiment file.

    Attributes:
        kind: ``"scenario"``, ``"track"`` or ``"team"``.
        sections: Its tables.
        doc: What such an experiment runs.
    """

    kind: str
    sections: tuple[Section, ...]
    doc: str

    def section(self, name: str) -> Section:
        """The section called ``name``.

        Raises:
            InvalidParameter: No such section (the valid ones are listed).
        """
        for section in self.sections:
            if section.name == name:
                return section
        field = name if plain_name(name) else "experiment"
        raise InvalidParameter(field, f"unknown section; valid sections: {', '.join(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        """The section names, in order."""
        return tuple(s.name for s in self.sections)

    def key(self, dotted: str) -> Key:
        """The key at ``"section.key"``.

        Raises:
            InvalidParameter: Not a section and key of this kind.
        """
        section, _, name = dotted.partition(".")
        if not name:
            field = dotted if plain_name(dotted) else "key"
            raise InvalidParameter(field, "expected a dotted key like 'sim.dt'")
        return self.section(section).key(name)


# ----------------------------------------------------------------------------- dataclasses
_ATTRIBUTE = re.compile(r"^ {8}(\w+): (.*)$")
_UNIT = re.compile(r"\s*\[([^\]]+)\]\.?$")


def attribute_docs(cls: type) -> dict[str, str]:
    """The ``Attributes:`` entries of a dataclass's Google docstring, by field name."""
    docs: dict[str, str] = {}
    current = None
    for line in (cls.__doc__ or "").splitlines():
        match = _ATTRIBUTE.match(line)
        if match:
            current = match.group(1)
            docs[current] = match.group(2).strip()
        elif current and line.startswith(" " * 12):
            docs[current] += " " + line.strip()
        elif not line.strip() or not line.startswith(" " * 8):
            current = None
    return docs


def dataclass_section(name: str, cls: type, doc: str) -> Section:
    """A section whose keys are the fields of the parameter dataclass ``cls``.

    Each key's type is its field's (numbers may be ``inf``: the dataclass checks the ranges
    when it is built), its default the field's default, its doc and unit the docstring's.
    """
    texts = attribute_docs(cls)
    keys = []
    for f in dataclasses.fields(cls):
        kinds: dict[str, ValueType] = {
            "str": Text(), "bool": Flag(), "int": Integer(),
            "tuple[tuple[float, float, float], ...] | None": NumberRows(3),
        }  # fmt: skip
        kind = kinds.get(str(f.type), Number(allow_inf=True))
        text = texts.get(f.name, "")
        unit = _UNIT.search(text)
        keys.append(
            Key(
                f.name,
                kind,
                f.default,
                _UNIT.sub("", text).rstrip(".") + ".",
                unit.group(1) if unit else "",
            )
        )
    return Section(
        name, tuple(keys), f"{doc}: the fields of `{cls.__name__}`, which checks their ranges."
    )
