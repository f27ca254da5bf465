"""Static obstacles in the robots' world: :class:`Obstacle`, :class:`Scene`, scene files.

A scene file (TOML) lists its obstacles as an array of tables::

    [[obstacles]]
    shape = "box"            # box | cylinder
    size = [0.4, 0.4, 1.0]   # box: x, y, z [m]; cylinder: [radius, height] [m]
    position = [2.0, 0.0, 0.5]
    yaw = 0.0                # [rad], optional
    name = "pillar"          # optional

Every value is checked (unknown keys, missing keys, wrong counts, non-finite or non-positive
sizes, sizes or coordinates beyond :data:`MAX_EXTENT` are
:class:`~wmm_pin.errors.InvalidParameter` naming ``obstacles[i].key``); a file's text is never
quoted in an error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from wmm_pin.config import read_toml
from wmm_pin.errors import InvalidParameter

#: Obstacle shapes, with the number of size values each takes.
SHAPES = {"box": 3, "cylinder": 2}
#: Keys of an obstacle table.
OBSTACLE_KEYS = ("shape", "size", "position", "yaw", "name")
#: Largest number of obstacles a scene file may hold (a guard against a runaway file).
MAX_OBSTACLES = 1000
#: Largest size or coordinate of an obstacle [m].
MAX_EXTENT = 1e6


@dataclass(frozen=True)
class Obstacle:
    """One static obstacle: a box or an upright cylinder, turned about z.

    Attributes:
        shape: ``"box"`` or ``"cylinder"``.
        size: Box: edge lengths (x, y, z); cylinder: (radius, height) [m].
        position: Its centre in the world frame (x, y, z) [m].
        yaw: Its rotation about z [rad].
        name: What to call it in messages and figures.
    """

    shape: str
    size: tuple[float, ...]
    position: tuple[float, float, float]
    yaw: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        """Validate: a known shape, positive finite sizes, a finite position and yaw."""
        if self.shape not in SHAPES:
            raise InvalidParameter("shape", f"not one of {', '.join(SHAPES)}")
        size = _numbers(self.size, "size", SHAPES[self.shape])
        if not all(v > 0.0 for v in size):
            raise InvalidParameter("size", "every size must be positive")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "position", _numbers(self.position, "position", 3))
        for name in ("size", "position"):  # beyond it, squared distances overflow
            if max(abs(v) for v in getattr(self, name)) > MAX_EXTENT:
                raise InvalidParameter(name, f"must be within {MAX_EXTENT:g} m")
        yaw = _numbers((self.yaw,), "yaw", 1)[0]
        object.__setattr__(self, "yaw", yaw)
        if not isinstance(self.name, str):
            raise InvalidParameter("name", "must be a string")

    @property
    def placement(self) -> np.ndarray:
        """``obstacle_to_world``, shape (4, 4)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        pose = np.eye(4)
        pose[:2, :2] = ((c, -s), (s, c))
        pose[:3, 3] = self.position
        return pose

    @property
    def label(self) -> str:
        """Its name, or its shape and position."""
        if self.name:
            return self.name
        x, y, _ = self.position
        return f"{self.shape} at ({x:g}, {y:g})"


@dataclass(frozen=True)
class Scene:
    """The static obstacles the robots share.

    Attributes:
        obstacles: Every obstacle.
    """

    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        """Keep the obstacles as a tuple."""
        obstacles = tuple(self.obstacles)
        for i, obstacle in enumerate(obstacles):
            if not isinstance(obstacle, Obstacle):
                raise InvalidParameter(f"obstacles[{i}]", "must be an Obstacle")
        object.__setattr__(self, "obstacles", obstacles)

    def __len__(self) -> int:
        """How many obstacles."""
        return len(self.obstacles)

    @classmethod
    def from_tables(cls, tables: object, field_name: str = "obstacles") -> Scene:
        """A scene from a list of obstacle tables (as a scene file's ``[[obstacles]]``).

        Raises:
            InvalidParameter: A table that is not valid, named ``obstacles[i].key``.
        """
        if not isinstance(tables, Sequence) or isinstance(tables, str | bytes):
            raise InvalidParameter(field_name, "must be a list of obstacle tables")
        if len(tables) > MAX_OBSTACLES:
            raise InvalidParameter(field_name, f"more than {MAX_OBSTACLES} obstacles")
        return cls(tuple(_obstacle(t, f"{field_name}[{i}]") for i, t in enumerate(tables)))

    @classmethod
    def from_file(cls, path: str | Path) -> Scene:
        """A scene from a scene file (see the module docstring).

        Raises:
            InvalidParameter: The file is missing or not TOML (field ``scene``), holds other
                tables than ``obstacles`` or an invalid obstacle.
        """
        tables = read_toml(path, "scene")
        unknown = sorted(set(tables) - {"obstacles"})
        if unknown:
            raise InvalidParameter("scene", "unknown table; the only table is obstacles")
        return cls.from_tables(tables.get("obstacles", []))


def _obstacle(table: object, field_name: str) -> Obstacle:
    if not isinstance(table, Mapping):
        raise InvalidParameter(field_name, "must be a table")
    unknown = [key for key in table if key not in OBSTACLE_KEYS]
    if unknown:
        raise InvalidParameter(
            f"{field_name}.{unknown[0]}" if _plain(unknown[0]) else field_name,
            f"unknown key; valid keys: {', '.join(OBSTACLE_KEYS)}",
        )
    for key in ("shape", "size", "position"):
        if key not in table:
            raise InvalidParameter(f"{field_name}.{key}", "missing")
    shape = table["shape"]
    if not isinstance(shape, str) or shape not in SHAPES:
        raise InvalidParameter(f"{field_name}.shape", f"not one of {', '.join(SHAPES)}")
    name = table.get("name", "")
    if not isinstance(name, str) or len(name) > 64:
        raise InvalidParameter(f"{field_name}.name", "must be a string of at most 64 characters")
    try:
        return Obstacle(shape, table["size"], table["position"], table.get("yaw", 0.0), name)
    except InvalidParameter as exc:
        raise exc.renamed(f"{field_name}.{exc.field}") from None


def _plain(key: str) -> bool:
    """Whether ``key`` may be named in a message (short, plain characters only)."""
    return len(key) <= 32 and key.replace("_", "").isalnum() and key.isascii()


def _numbers(values: npt.ArrayLike, field_name: str, count: int) -> tuple[float, ...]:
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise InvalidParameter(field_name, f"expected {count} numbers")
    items = list(values)
    if len(items) != count or not all(
        isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)
        for v in items
    ):
        raise InvalidParameter(field_name, f"expected {count} numbers")
    numbers = tuple(float(v) for v in items)
    if not all(math.isfinite(v) for v in numbers):
        raise InvalidParameter(field_name, "must be finite")
    return numbers
