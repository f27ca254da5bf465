"""The record of a team run: one :class:`~wmm_pin.log.Log` per robot, the object, the coordinator.

Saved and loaded as one ``.npz`` (:meth:`TeamLog.save_npz`): each robot's arrays under
``robot<i>/``, the object's under ``object/``, the coordinator's under ``coordinator/``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import wrap_angles
from wmm_pin.log import Log, read_npz


@dataclass
class ObjectLog:
    """The carried object, one row per sample k = 0..N.

    Attributes:
        pose: Its pose (x, y, z, psi), shape (N+1, 4) [m, rad] (psi unwrapped).
        pose_d: Its desired pose at the virtual time, shape (N+1, 4).
        forces: Internal force of each grasp on the object, shape (N+1, n, 3) [N].
        stretch: Their outward components (positive: stretch, negative: squeeze), (N+1, n) [N].
        grasp_distance_deviation: Largest change of a distance between two grasps, (N+1,) [m].
        spring_forces: The grasp springs' prediction for the same end-effector positions,
            shape (N+1, n, 3) [N] (the kinematic plant's ``forces``).
        grasp_forces: Each grasp's whole force on the object, weight and inertia included,
            shape (N+1, n, 3) [N] (the kinematic plant's ``forces``).
    """

    pose: np.ndarray
    pose_d: np.ndarray
    forces: np.ndarray
    stretch: np.ndarray
    grasp_distance_deviation: np.ndarray
    spring_forces: np.ndarray
    grasp_forces: np.ndarray

    @property
    def position_error(self) -> np.ndarray:
        """|o - o_d|, shape (N+1,) [m]."""
        return np.linalg.norm(self.pose[:, :3] - self.pose_d[:, :3], axis=1)

    @property
    def heading_error(self) -> np.ndarray:
        """Heading error psi - psi_d wrapped to [-pi, pi), shape (N+1,) [rad]."""
        return wrap_angles(self.pose[:, 3] - self.pose_d[:, 3])

    @property
    def internal_force(self) -> np.ndarray:
        """Largest |f_i| of the internal forces at each sample, shape (N+1,) [N]."""
        return np.linalg.norm(self.forces, axis=2).max(axis=1)

    @property
    def spring_force(self) -> np.ndarray:
        """Largest |f_i| the grasp springs predict at each sample, shape (N+1,) [N]."""
        return np.linalg.norm(self.spring_forces, axis=2).max(axis=1)


@dataclass
class CoordinatorLog:
    """The coordinator's signals, one row per sample.

    Attributes:
        tau: Virtual time of the timing law, shape (N+1,) [s].
        time_scale: lambda, shape (N+1,).
        rate_use: Each robot's rate use (wheel speed, joint rates over limits), (N+1, n).
        position_use: Each robot's position use (joint positions, reach), (N+1, n).
    """

    tau: np.ndarray
    time_scale: np.ndarray
    rate_use: np.ndarray
    position_use: np.ndarray


@dataclass
class TeamLog:
    """A team run: each robot's log (``ee_d`` its desired grasp point), the object, the coordinator.

    Attributes:
        t: Times, shape (N+1,) [s].
        robots: Each robot's log.
        object: The object's log.
        coordinator: The coordinator's log.
        meta: Run parameters and wall time.
    """

    t: np.ndarray
    robots: list[Log]
    object: ObjectLog
    coordinator: CoordinatorLog
    meta: dict = field(default_factory=dict)

    @property
    def steps(self) -> int:
        """Number of steps N."""
        return int(self.t.shape[0] - 1)

    def save_npz(self, path: str | Path) -> Path:
        """Write the whole team log to one compressed ``.npz`` at ``path``."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {"t": self.t, "meta": np.array(json.dumps(self.meta))}
        for i, log in enumerate(self.robots):
            arrays.update(log.arrays(f"robot{i}/"))
        for part, name in ((self.object, "object"), (self.coordinator, "coordinator")):
            for f in fields(part):
                arrays[f"{name}/{f.name}"] = getattr(part, f.name)
        np.savez_compressed(path, **arrays)  # type: ignore[arg-type]
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> TeamLog:
        """Read a team log written by :meth:`save_npz`.

        Raises:
            InvalidParameter: Not a readable team log (field ``log``).
        """
        arrays = read_npz(path)
        count = sum(1 for key in arrays if key.endswith("/t") and key.startswith("robot"))
        if "t" not in arrays or count == 0:
            raise InvalidParameter("log", f"{path} is not a team log")
        robots = [Log.from_arrays(arrays, f"robot{i}/") for i in range(count)]
        for name in ("spring_forces", "grasp_forces"):  # logs saved before physics had them
            if "object/forces" in arrays:
                arrays.setdefault(f"object/{name}", arrays["object/forces"])
        parts = []
        for part_type, name in ((ObjectLog, "object"), (CoordinatorLog, "coordinator")):
            keys = [f"{name}/{f.name}" for f in fields(part_type)]
            if not all(key in arrays for key in keys):
                raise InvalidParameter("log", f"{path} has no complete {name} log")
            parts.append(part_type(*(arrays[key] for key in keys)))
        try:
            meta = json.loads(str(arrays.get("meta", "{}")))
        except ValueError:
            raise InvalidParameter("log", "its meta is not JSON") from None
        if not isinstance(meta, dict):
            raise InvalidParameter("log", "its meta is not a table")
        _check_parts(arrays, robots[0].t, count)
        return cls(arrays["t"], robots, parts[0], parts[1], meta)  # type: ignore[arg-type]


#: Shape of each object and coordinator array after its row (``n``: one per robot).
_PART_SHAPES = {
    "object/pose": (4,), "object/pose_d": (4,), "object/forces": ("n", 3),
    "object/stretch": ("n",), "object/grasp_distance_deviation": (),
    "object/spring_forces": ("n", 3), "object/grasp_forces": ("n", 3), "coordinator/tau": (),
    "coordinator/time_scale": (), "coordinator/rate_use": ("n",),
    "coordinator/position_use": ("n",),
}  # fmt: skip


def _check_parts(arrays: dict[str, np.ndarray], t: np.ndarray, count: int) -> None:
    """Refuse a team log whose times or object and coordinator arrays do not fit its robots'."""
    if arrays["t"].shape != t.shape or not np.array_equal(arrays["t"], t):
        raise InvalidParameter("log", "its times are not its robots' times")
    for key, shape in _PART_SHAPES.items():
        value = arrays[key]
        expected = (t.shape[0], *(count if d == "n" else d for d in shape))
        if value.shape != expected or value.dtype.kind not in "fiu":
            raise InvalidParameter("log", f"array {key!r} has the wrong shape or type")


#: Keys of :func:`team_metrics`, in the order ``wmm team`` writes them.
METRIC_KEYS = (
    "object_max_pos_error_m",
    "object_final_pos_error_m",
    "object_max_heading_error_rad",
    "max_grasp_distance_deviation_m",
    "max_internal_force_n",
    "max_spring_force_n",
    "max_grasp_force_n",
    "per_robot_max_ee_error_m",
    "lateral_velocity_residual_max",
    "min_time_scale",
    "saturation_steps",
    "steps",
    "wall_s",
)


def team_metrics(log: TeamLog) -> dict:
    """The figures of a team run, keyed as :data:`METRIC_KEYS`.

    ``object_*`` compare the object's pose with the desired one at the virtual time (the
    slowed timing law); ``max_grasp_distance_deviation_m`` is the largest change of a distance
    between two end effectors, ``max_internal_force_n`` the largest internal grasp force,
    ``max_spring_force_n`` the largest the grasp springs predict for the same end-effector
    positions (the same figure on the kinematic plant), ``max_grasp_force_n`` the largest whole
    grasp force (weight and inertia included; on the kinematic plant the internal one),
    ``per_robot_max_ee_error_m`` each robot's largest |ee - desired grasp point|,
    ``lateral_velocity_residual_max`` the largest over every base, ``min_time_scale`` the
    smallest lambda (1: never slowed), ``saturation_steps`` how many steps the plant saturated
    each robot's wheels.
    """
    obj = log.object
    pos = obj.position_error
    return {
        "object_max_pos_error_m": float(pos.max()),
        "object_final_pos_error_m": float(pos[-1]),
        "object_max_heading_error_rad": float(np.abs(obj.heading_error).max()),
        "max_grasp_distance_deviation_m": float(obj.grasp_distance_deviation.max()),
        "max_internal_force_n": float(obj.internal_force.max()),
        "max_spring_force_n": float(obj.spring_force.max()),
        "max_grasp_force_n": float(np.linalg.norm(obj.grasp_forces, axis=2).max()),
        "per_robot_max_ee_error_m": [float(r.ee_error.max()) for r in log.robots],
        "lateral_velocity_residual_max": float(
            max(np.abs(r.lateral_residual).max(initial=0.0) for r in log.robots)
        ),
        "min_time_scale": float(log.coordinator.time_scale.min()),
        "saturation_steps": [int(r.saturated.sum()) for r in log.robots],
        "steps": log.steps,
        "wall_s": float(log.meta.get("wall_s", math.nan)),
    }
