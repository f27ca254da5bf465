"""Building sweeps: many experiments (a grid, random samples, or both), each with its own seed.

A sweep is a list of runs, each one a complete experiment description (the tables of an
experiment file, as a dict) with the varied parameters set and its own seed. Runs are keyed by a
stable id, a hash of their experiment, so the same sweep built twice has the same ids in any
process.

Parameters are named by dotted paths into the experiment tables, ``"sim.disturbance"``,
``"scenario.initial_error"``, ``"gains.gamma_y"``, ``"robot.half_track"``. A grid gives each path
a list of values (every combination is run); random ranges give each path ``[low, high]`` (a
number drawn uniformly) or a list of such pairs (a vector drawn component-wise).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.experiment import with_plant
from wmm_pin.experiments.values import kind_of

#: Largest number of runs of one sweep.
MAX_RUNS = 1_000_000


def canonical_json(value: object) -> str:
    """JSON with sorted keys and no spaces: the same text for equal data."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_id(experiment: Mapping) -> str:
    """The stable id of an experiment: the first 16 hex digits of its canonical JSON's SHA-256."""
    return hashlib.sha256(canonical_json(experiment).encode()).hexdigest()[:16]


def _shown(path: str) -> str:
    """A dotted path (a key of the file) as an error may name it: one short line, else not."""
    if not path:
        return "(empty)"
    return path if len(path) <= 100 and path.isprintable() else f"(a key of {len(path)} characters)"


def set_path(tables: dict, path: str, value: object) -> None:
    """Set ``tables[a][b]... = value`` for the dotted ``path`` ``"a.b..."``, creating tables."""
    parts = path.split(".")
    if not path or any(not p for p in parts):
        raise InvalidParameter(_shown(path), "expected a dotted path like 'sim.disturbance'")
    node = tables
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise InvalidParameter(_shown(path), f"{_shown(part)} is not a table")
        node = child
    node[parts[-1]] = value


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep.

    Attributes:
        index: Position in the sweep.
        params: The varied parameters, by dotted path.
        seed: The run's seed (also set as ``sim.seed`` in ``experiment``).
        experiment: The complete experiment tables.
        run_id: Stable id (see :func:`run_id`).
    """

    index: int
    params: dict
    seed: int
    experiment: dict
    run_id: str


def _draw(spec: object, path: str, rng: np.random.Generator) -> float | list[float]:
    """A uniform draw from ``[low, high]`` or a list of such pairs."""
    if isinstance(spec, list | tuple) and _is_pair(spec):
        low, high = _bounds(spec, path)
        return float(rng.uniform(low, high))
    if isinstance(spec, list | tuple) and spec and all(_is_pair(s) for s in spec):
        bounds = [_bounds(s, f"{path}[{i}]") for i, s in enumerate(spec)]
        return [float(rng.uniform(lo, hi)) for lo, hi in bounds]
    raise InvalidParameter(
        _shown(path), f"expected [low, high] or a list of them, got {kind_of(spec)}"
    )


def _is_pair(spec: object) -> bool:
    return (
        isinstance(spec, list | tuple)
        and len(spec) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in spec)
    )


def _bounds(spec: Sequence, path: str) -> tuple[float, float]:
    low, high = float(spec[0]) + 0.0, float(spec[1]) + 0.0  # + 0.0: no negative zero
    if not (math.isfinite(low) and math.isfinite(high)) or low > high:
        raise InvalidParameter(_shown(path), f"expected finite low <= high, got {[low, high]}")
    return low, high


class Sweep:
    """A list of runs sharing a base experiment.

    Args:
        base: The experiment tables every run starts from.
        runs: The runs.
    """

    def __init__(self, base: Mapping, runs: Sequence[SweepRun]) -> None:
        """Hold ``runs``; most users call :meth:`build`."""
        self.base = copy.deepcopy(dict(base))
        self.runs = tuple(runs)
        ids = [r.run_id for r in self.runs]
        if len(set(ids)) != len(ids):
            raise InvalidParameter("runs", "two runs are the same experiment with the same seed")

    @classmethod
    def build(
        cls,
        base: Mapping,
        *,
        grid: Mapping[str, Sequence] | None = None,
        ranges: Mapping[str, object] | None = None,
        samples: int = 1,
        seed: int = 0,
    ) -> Sweep:
        """Every grid point, ``samples`` times, each time with fresh draws and a fresh seed.

        Args:
            base: The experiment tables every run starts from.
            grid: Values of each parameter; every combination is a grid point.
            ranges: ``[low, high]`` (or a list of pairs) of each randomly drawn parameter.
            samples: Runs per grid point.
            seed: Seed of the draws and of the runs' seeds.

        Raises:
            InvalidParameter: A malformed path, range or value list, ``samples`` < 1, a
                varied path inside another, or a ``sim.seed`` (each run's is the sweep's).
        """
        grid = dict(grid or {})
        ranges = dict(ranges or {})
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise InvalidParameter("samples", f"expected an integer >= 1, got {samples!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InvalidParameter("seed", f"expected an integer >= 0, got {seed!r}")
        for path, values in grid.items():
            if not isinstance(values, list | tuple) or not values:
                raise InvalidParameter(
                    _shown(path), f"expected a non-empty list of values, got {kind_of(values)}"
                )
        count = samples * math.prod(len(v) for v in grid.values())
        if count > MAX_RUNS:
            raise InvalidParameter(
                "samples", f"the sweep would have {count} runs, more than {MAX_RUNS}"
            )
        both = set(grid) & set(ranges)
        if both:
            raise InvalidParameter(sorted(both)[0], "is both on the grid and drawn at random")
        _check_nesting([*grid, *ranges])
        rng = np.random.default_rng(seed)
        runs: list[SweepRun] = []
        points = itertools.product(*grid.values()) if grid else [()]
        for point in points:
            for _ in range(samples):
                params = dict(zip(grid, point, strict=True))
                run_seed = int(rng.integers(0, 2**31 - 1))
                for path, spec in ranges.items():
                    params[path] = _draw(spec, path, rng)
                runs.append(_make_run(base, params, run_seed, len(runs)))
        return cls(base, runs)

    def __len__(self) -> int:
        """Number of runs."""
        return len(self.runs)

    def digest(self) -> str:
        """A hash of every run id, in order: equal for the same sweep."""
        return hashlib.sha256(",".join(r.run_id for r in self.runs).encode()).hexdigest()[:16]

    def describe(self) -> dict:
        """The sweep as JSON-serialisable data (what ``sweep.json`` holds)."""
        return {
            "digest": self.digest(),
            "base": self.base,
            "runs": [
                {"index": r.index, "id": r.run_id, "seed": r.seed, "params": r.params}
                for r in self.runs
            ],
        }


def _check_nesting(paths: Sequence[str]) -> None:
    """Refuse a varied path inside another (``"sim"`` and ``"sim.dt"``): one undoes the other."""
    for outer in paths:
        for inner in paths:
            if inner.startswith(outer + "."):
                raise InvalidParameter(
                    _shown(inner), f"lies inside {_shown(outer)}, which is varied too"
                )


def _make_run(base: Mapping, params: Mapping, seed: int, index: int) -> SweepRun:
    experiment = copy.deepcopy(dict(base))
    for path, value in params.items():
        # a copy: a table on the grid is shared by its grid point's runs, and each run's
        # sim.seed is set below
        set_path(experiment, path, copy.deepcopy(value))
    if "sim.plant" in params:  # a sweep across plants: [physics] for its MuJoCo runs only
        experiment = with_plant(experiment, params["sim.plant"])
        if params["sim.plant"] != "mujoco":  # nor a physics value among the run's parameters
            params = {k: v for k, v in params.items() if not k.startswith("physics.")}
    sim = experiment.get("sim")
    if isinstance(sim, dict) and "seed" in sim:
        raise InvalidParameter(
            "sim.seed", "is set for each run by the sweep (sweep.seed seeds them); leave it out"
        )
    set_path(experiment, "sim.seed", seed)
    check_json(experiment)
    return SweepRun(index, copy.deepcopy(dict(params)), seed, experiment, run_id(experiment))


def check_json(value: object, path: str = "") -> None:
    """Raise :class:`InvalidParameter` naming the first entry of ``value`` that JSON cannot hold.

    Accepted: tables with string keys, lists, strings, booleans, integers and finite floats.
    """
    name = path or "experiment"
    if isinstance(value, dict):
        for key, item in value.items():
            if not isinstance(key, str):
                raise InvalidParameter(name, f"has a key that is not a string: {key!r}")
            check_json(item, f"{path}.{key}" if path else key)
    elif isinstance(value, list | tuple):
        for i, item in enumerate(value):
            check_json(item, f"{name}[{i}]")
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidParameter(name, f"must be finite, got {value}")
    elif value is not None and not isinstance(value, str | int | bool):
        raise InvalidParameter(name, f"is not JSON data: {value!r}")
