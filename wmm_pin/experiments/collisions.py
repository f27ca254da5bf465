"""The ``[collisions]`` table of track and team experiments: the scene, avoidance, clearance.

``collisions.scene`` names a scene file (:mod:`wmm_pin.scene`), ``collisions.avoidance`` turns
the distance dampers on or off (off: the distances are still measured and reported), and the
other keys are those of :class:`~controllers.distance_limit.AvoidanceGains`.

The clearance of a run is measured afterwards on the true states of its log
(:func:`clearance`): every robot's collision geometry placed at each sample, the smallest
robot-obstacle and robot-robot distances (and a team's object's distance to the obstacles), and
the samples where one is negative.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from controllers.distance_limit import AvoidanceGains, CollisionAvoidance
from wmm_pin.collision_model import CollisionModel
from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.log import Log
from wmm_pin.proximity import Obstacles, box_distances, closest_distances
from wmm_pin.robot import WMM
from wmm_pin.scene import Scene
from wmm_pin.state import State

#: Keys of ``[collisions]`` that are not :class:`AvoidanceGains` fields.
OWN_KEYS = ("scene", "avoidance")


def scene_of(exp: Experiment) -> Scene | None:
    """The scene file of ``collisions.scene``, read (``None`` when unset).

    Raises:
        InvalidParameter: The file is missing or invalid, named ``collisions.scene`` (an
            obstacle's key as ``collisions.scene: obstacles[i].key: ...``).
    """
    path = exp.get("collisions.scene")
    if path is None:
        return None
    try:
        return Scene.from_file(path)
    except InvalidParameter as exc:
        field = "collisions.scene" if exc.field == "scene" else f"collisions.scene: {exc.field}"
        raise exc.renamed(field) from None


def avoidance_gains(exp: Experiment) -> AvoidanceGains:
    """The dampers' parameters of ``[collisions]``.

    Raises:
        InvalidParameter: Out of range, named ``collisions.field``.
    """
    names = set(OWN_KEYS)
    values: dict[str, Any] = {
        k.partition(".")[2]: v
        for k, v in exp.values.items()
        if k.startswith("collisions.") and k.partition(".")[2] not in names
    }
    try:
        return AvoidanceGains(**values)
    except InvalidParameter as exc:
        raise exc.renamed(f"collisions.{exc.field}") from None


def avoidances(exp: Experiment, robots: Sequence[WMM]) -> list[CollisionAvoidance] | None:
    """One :class:`CollisionAvoidance` per robot, each seeing the others as peers.

    ``None`` when ``exp`` has no ``[collisions]`` table (nothing asked for) or a single robot
    has no scene (nothing to avoid). With ``collisions.avoidance = false`` they are built
    disabled (the QP gets no rows).
    """
    scene = scene_of(exp)
    if not exp.has_section("collisions") or (scene is None and len(robots) < 2):
        return None
    gains = avoidance_gains(exp)
    enabled = bool(exp.get("collisions.avoidance"))
    limits = [CollisionAvoidance(r, scene, gains, enabled=enabled) for r in robots]
    for i, limit in enumerate(limits):
        limit.peers = [other.model for j, other in enumerate(limits) if j != i]
    return limits


def clearance(
    robots: Sequence[WMM],
    logs: Sequence[Log],
    scene: Scene | None,
    every: int = 10,
    carried: tuple[Sequence[float], np.ndarray] | None = None,
) -> dict[str, object]:
    """Smallest distances over a run, measured on the logs' true states.

    Every sample is checked for the run's minimum and for overlaps (a sample needs exact
    distances only for pairs that could be closer than the minimum so far, or overlap); every
    ``every``-th sample is measured in full for the distance-over-time figure.

    Args:
        robots: The robots.
        logs: Their logs (same times).
        scene: The obstacles (``None``: none).
        every: Stride of the full measurements.
        carried: A team's object: its box's extents [m] and its pose (x, y, z, psi) at each
            sample, shape (n, 4) (``None``: no object).

    Returns:
        ``distance_t`` (times [s]), ``obstacle_distance``, ``robot_distance`` and
        ``object_distance`` at those times [m] (``None`` when there is no obstacle, a single
        robot, no object), and the figures ``min_obstacle_distance_m``,
        ``min_robot_distance_m``, ``min_object_distance_m`` (the object to the obstacles) when
        there are, and ``collisions`` (samples with a negative distance).
    """
    models = [CollisionModel(r) for r in robots]
    obstacles = Obstacles(scene) if scene is not None and len(scene) else None
    count = logs[0].t.shape[0]
    full = list(range(0, count, max(1, every)))
    series = np.full((len(full), 2), math.inf)
    best = [math.inf, math.inf]
    overlaps = np.zeros(count, dtype=bool)  # the samples with a negative distance
    for k in range(count):
        for model, log in zip(models, logs, strict=True):
            model.update(State(log.x[k], log.y[k], log.phi[k], log.q[k]))
        measured = k % max(1, every) == 0
        bound = (math.inf, math.inf) if measured else (max(best[0], 0.0), max(best[1], 0.0))
        found = closest_distances(models, obstacles, bound)
        if measured:
            series[k // max(1, every)] = found
        best = [min(best[0], found[0]), min(best[1], found[1])]
        overlaps[k] = min(found) < 0.0
    result: dict[str, object] = {"distance_t": logs[0].t[full]}
    for column, (name, present) in enumerate(
        (("obstacle", obstacles is not None), ("robot", len(models) > 1))
    ):
        result[f"{name}_distance"] = series[:, column] if present else None
        if present:
            result[f"min_{name}_distance_m"] = float(best[column])
    result["object_distance"] = None
    if carried is not None and obstacles is not None:
        size, poses = carried
        distances, _ = box_distances(size, poses, obstacles)
        result["object_distance"] = distances[full]
        result["min_object_distance_m"] = float(distances.min())
        overlaps |= distances < 0.0
    result["collisions"] = int(overlaps.sum())
    return result


def clearance_figures(measured: dict[str, object]) -> dict[str, object]:
    """The figures of :func:`clearance` (its scalars), for the JSON."""
    return {k: v for k, v in measured.items() if not isinstance(v, np.ndarray | type(None))}


def clearance_series(measured: dict[str, object]) -> dict[str, list[float] | None]:
    """The distances over time of :func:`clearance` as lists (JSON data, for a log's meta)."""
    return {
        k: (None if v is None else [float(x) for x in np.asarray(v, dtype=float)])
        for k, v in measured.items()
        if k in ("distance_t", "obstacle_distance", "robot_distance", "object_distance")
    }
