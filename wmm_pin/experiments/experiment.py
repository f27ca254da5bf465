"""An experiment: one kind of run and the values its file gives, checked against the schema.

:func:`load_experiment` reads a TOML file, :func:`experiment_from_dict` takes the same tables as
a dict (what a sweep sends to its workers). Either checks every section and key against
:mod:`wmm_pin.experiments.schema` (errors name the dotted key, unknown names list the valid
ones), resolves relative file names against the file's folder, then checks the experiment as a
whole (:mod:`wmm_pin.experiments.checks`) without loading any robot.

The kind is the file's top-level ``kind = "scenario" | "track" | "team"`` when given; otherwise
the kind whose sections the file uses most (ties go to scenario, then track, then team): a
file with ``[team]``, ``[payload]`` or ``[coordinator]`` is a team, one with ``[path]`` and
neither of those a track, anything else a scenario.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wmm_pin.config import read_toml
from wmm_pin.errors import InvalidParameter, InvalidTeam
from wmm_pin.experiments.keys import REQUIRED, Key, Schema
from wmm_pin.experiments.schema import KINDS, SCHEMAS
from wmm_pin.experiments.values import Choice, Names, Numbers, Text

#: Sections only one kind has, by kind (what decides the kind of a file that does not say).
MARKERS = {
    "scenario": {"scenario", "start", "goal", "limits"},
    "track": set(),
    "team": {"team", "payload", "coordinator"},
}


class PerRobot(tuple):
    """A team value given as a list of one value per robot (the key's own values inside)."""

    __slots__ = ()


@dataclass(frozen=True)
class Experiment:
    """One run's description: its kind and the values given, each checked by the schema.

    Attributes:
        kind: ``"scenario"``, ``"track"`` or ``"team"``.
        values: The values given, by dotted key (``"sim.dt"``), in canonical form (floats,
            tuples, :class:`PerRobot` lists); every other key takes the schema's default.
    """

    kind: str
    values: Mapping[str, object]

    @property
    def schema(self) -> Schema:
        """The schema of this kind."""
        return SCHEMAS[self.kind]

    def get(self, key: str) -> Any:
        """The value of ``key`` (``"section.key"``): given, else the schema's default.

        Raises:
            InvalidParameter: Not a key of this kind.
        """
        if key in self.values:
            return self.values[key]
        default = self.schema.key(key).default
        return None if default is REQUIRED else default

    def given(self, key: str) -> bool:
        """Whether ``key`` was given."""
        return key in self.values

    def has_section(self, name: str) -> bool:
        """Whether any key of the section ``name`` was given."""
        return any(key.partition(".")[0] == name for key in self.values)

    def per_robot(self, key: str, count: int) -> list[Any]:
        """The value of ``key`` for each of ``count`` robots.

        Raises:
            InvalidTeam: A list whose length is not ``count``.
        """
        value = self.get(key)
        if isinstance(value, PerRobot):
            if len(value) != count:
                raise InvalidTeam(key, f"{len(value)} values listed for {count} robots")
            return list(value)
        return [value] * count

    def tables(self) -> dict[str, Any]:
        """The values given as nested tables (JSON data), with the ``kind``."""
        tables: dict[str, Any] = {"kind": self.kind}
        for key, value in self.values.items():
            section, _, name = key.partition(".")
            tables.setdefault(section, {})[name] = _plain(value)
        return tables

    def updated(
        self, values: Mapping[str, object], labels: Mapping[str, str] | None = None
    ) -> Experiment:
        """A new experiment with ``values`` set (``None`` unsets a key), checked again.

        A ``sim.plant`` set to another plant than MuJoCo leaves the ``[physics]`` table out
        (:func:`with_plant`).

        Args:
            values: New values by dotted key.
            labels: What to call a key in an error about it (a command-line flag).

        Raises:
            InvalidParameter: A value or the whole is invalid; the field is the key's label
                when it has one.
        """
        tables = self.tables()
        if values.get("sim.plant") is not None:
            tables = with_plant(tables, values["sim.plant"])
        for key, value in values.items():
            self.schema.key(key)
            section, _, name = key.partition(".")
            table = tables.setdefault(section, {})
            if value is None:
                table.pop(name, None)
            else:
                table[name] = value
        try:
            return experiment_from_dict(tables)
        except InvalidParameter as exc:
            label = (labels or {}).get(exc.field.split("[")[0])
            if label is None:
                raise
            raise exc.renamed(label + exc.field[len(exc.field.split("[")[0]) :]) from None


def with_plant(tables: Mapping[str, Any], plant: object) -> dict[str, Any]:
    """The tables with ``sim.plant`` set to ``plant`` (a flag's or a sweep's choice).

    A ``[physics]`` table sets up the MuJoCo plant only: it is left out for another plant
    (an experiment of another plant refuses it), kept for MuJoCo.
    """
    tables = {name: dict(t) if isinstance(t, Mapping) else t for name, t in tables.items()}
    sim = tables.setdefault("sim", {})
    if isinstance(sim, dict):  # (a [sim] that is no table is left for the check to name)
        sim["plant"] = plant
    if plant != "mujoco":
        tables.pop("physics", None)
    return tables


def _plain(value: object) -> object:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


# ----------------------------------------------------------------------------- reading
def load_experiment(
    path: str | Path, kind: str | None = None, plant: str | None = None
) -> Experiment:
    """Read an experiment file (see the module docstring and ``docs/experiments.md``).

    Args:
        path: The TOML file; relative file names in it are found in its folder.
        kind: The kind the caller expects (``None``: any); a file of another kind is refused.
        plant: A ``sim.plant`` that replaces the file's (:func:`with_plant`), ``None``: the
            file's.

    Raises:
        InvalidParameter: The file is missing, empty or not TOML, or a section, key or value is
            wrong (the message names it); :class:`~wmm_pin.errors.InvalidTeam` for a team file.
    """
    path = Path(path)
    error = InvalidTeam if kind == "team" else InvalidParameter
    data = read_toml(path, "experiment", error)
    if not data:  # more likely a mistake (the wrong file, a failed write) than the defaults
        raise error("experiment", "the file is empty: give its kind or a section")
    if plant is not None:
        data = with_plant(data, plant)
    return experiment_from_dict(data, kind, folder=path.parent)


def experiment_from_dict(
    data: Mapping[str, object], kind: str | None = None, *, folder: Path | None = None
) -> Experiment:
    """Check the tables of an experiment file and return the experiment.

    Args:
        data: The tables (and optionally ``kind``), as TOML gives them.
        kind: The kind the caller expects (``None``: the file's, or detected).
        folder: Where relative file names are looked up first (the file's folder).

    Raises:
        InvalidParameter: A wrong section, key or value, named by its dotted key.
    """
    from wmm_pin.experiments.checks import check_experiment

    if not isinstance(data, Mapping):
        raise InvalidParameter("experiment", "expected tables")
    tables = {k: v for k, v in data.items() if k != "kind"}
    chosen = _kind(tables, data.get("kind"), kind)
    try:
        values = _check_tables(SCHEMAS[chosen], tables, folder)
        experiment = Experiment(chosen, values)
        check_experiment(experiment)
    except InvalidParameter as exc:
        if chosen == "team" and not isinstance(exc, InvalidTeam):
            raise InvalidTeam(exc.field, exc.reason) from None
        raise
    return experiment


def experiment_kind(data: Mapping[str, object]) -> str:
    """The kind of an experiment's tables (given, or detected from its sections), unchecked.

    Raises:
        InvalidParameter: A ``kind`` that is not one of the kinds, or sections of two kinds.
    """
    return _kind({k: v for k, v in data.items() if k != "kind"}, data.get("kind"), None)


def _kind(tables: Mapping[str, object], declared: object, expected: str | None) -> str:
    if declared is not None:
        declared = Choice(KINDS).check(declared, "kind")
        if expected is not None and declared != expected:
            raise InvalidParameter(
                "kind", f"a {declared} experiment where a {expected} one is expected"
            )
        return declared
    if expected is not None:
        return Choice(KINDS).check(expected, "kind")
    sections = set(tables)
    team, scenario = sections & MARKERS["team"], sections & MARKERS["scenario"]
    if team and scenario:
        raise InvalidParameter(
            "kind", "the sections are of a team and of a scenario experiment; give the kind"
        )
    if team:
        return "team"
    return "track" if "path" in sections and not scenario else "scenario"


def _check_tables(
    schema: Schema, tables: Mapping[str, object], folder: Path | None
) -> dict[str, object]:
    values: dict[str, object] = {}
    for name, table in tables.items():
        section = schema.section(str(name))
        if not isinstance(table, Mapping):
            raise InvalidParameter(section.name, "expected a table")
        for key_name, raw in table.items():
            key = section.key(str(key_name))
            field = f"{section.name}.{key.name}"
            values[field] = check_value(key, raw, field, schema.kind, folder)
        for key in section.keys:
            if key.default is REQUIRED and key.name not in table:
                raise InvalidParameter(f"{section.name}.{key.name}", "missing")
    return values


def check_value(key: Key, raw: object, field: str, kind: str, folder: Path | None = None) -> object:
    """``raw`` checked by ``key``'s type (a team's per-robot list entry by entry).

    Raises:
        InvalidParameter: Naming ``field`` (``field[i]`` for an entry of a list).
    """
    if key.per_robot and kind == "team" and _is_per_robot(key, raw):
        assert isinstance(raw, list | tuple)
        return PerRobot(
            resolve_file(key, key.type.check(v, f"{field}[{i}]"), folder) for i, v in enumerate(raw)
        )
    return resolve_file(key, key.type.check(raw, field), folder)


def _is_per_robot(key: Key, raw: object) -> bool:
    if not isinstance(raw, list | tuple):
        return False
    if isinstance(key.type, Numbers | Names):  # a list itself: per robot when nested
        return bool(raw) and all(isinstance(v, list | tuple) for v in raw)
    return True


def resolve_file(key: Key, value: object, folder: Path | None) -> object:
    """A relative file name found in ``folder`` (and not in the working folder) made absolute."""
    if folder is None or not isinstance(key.type, Text) or not key.type.file:
        return value
    assert isinstance(value, str)
    name = Path(value)
    candidate = folder / name
    # os.path.isfile: False, not OSError, for a name too long
    if not name.is_absolute() and os.path.isfile(candidate) and not os.path.isfile(name):
        return str(candidate)
    return value
