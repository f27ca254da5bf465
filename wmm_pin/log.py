"""The record of a simulated run: arrays of every signal, written to ``.npz`` and ``.csv``."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Fields with one row per sample and one column each.
SCALAR_FIELDS = (
    "t", "x", "y", "phi", "x_d", "y_d", "phi_d", "v_d", "w_d", "v", "w",
    "wheel_right", "wheel_left", "x_e", "y_e", "phi_e",
)  # fmt: skip
#: Fields with one row per sample and several columns.
VECTOR_FIELDS = (
    "q", "q_d", "qdot", "theta_e", "ee", "ee_d", "est", "wheel_angles", "diagnostics",
)  # fmt: skip


@dataclass
class Log:
    """Every signal of a run, one row per sample k = 0..N (time t_k = k dt).

    The command in row k is the one held over [t_k, t_k+1]; the last row's command was computed
    but not applied. Angles are unwrapped (continuous).

    Attributes:
        t: Times, shape (N+1,) [s].
        x, y, phi: True base pose, shape (N+1,).
        q: True arm joints, shape (N+1, n_arm).
        est: Pose the controller was given (odometry, noise), shape (N+1, 3).
        x_d, y_d, phi_d, v_d, w_d: Base reference, shape (N+1,).
        q_d: Joint reference, shape (N+1, n_arm).
        v, w: Commanded base velocity, shape (N+1,).
        qdot: Commanded joint rates, shape (N+1, n_arm).
        wheel_right, wheel_left: Commanded wheel speeds (eq. 15), shape (N+1,) [rad/s].
        wheel_angles: Integrated (left, right) wheel angles, shape (N+1, 2) [rad].
        x_e, y_e, phi_e: Base tracking errors in the desired frame, shape (N+1,).
        theta_e: Joint errors, shape (N+1, n_arm).
        ee, ee_d: True and desired end-effector positions, shape (N+1, 3) (NaN where the
            reference gives none).
        diagnostics: The controller's diagnostics (sliding variables), shape (N+1, k).
        diagnostic_names: Their names, length k.
        lateral_residual: Body-frame lateral velocity of each step, shape (N,) [m/s].
        saturated: Whether the plant had to saturate a wheel, shape (N+1,).
        meta: Run parameters (robot, dt, options, seed, wall time...), JSON-serialisable.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    phi: np.ndarray
    q: np.ndarray
    est: np.ndarray
    x_d: np.ndarray
    y_d: np.ndarray
    phi_d: np.ndarray
    v_d: np.ndarray
    w_d: np.ndarray
    q_d: np.ndarray
    v: np.ndarray
    w: np.ndarray
    qdot: np.ndarray
    wheel_right: np.ndarray
    wheel_left: np.ndarray
    wheel_angles: np.ndarray
    x_e: np.ndarray
    y_e: np.ndarray
    phi_e: np.ndarray
    theta_e: np.ndarray
    ee: np.ndarray
    ee_d: np.ndarray
    diagnostics: np.ndarray
    diagnostic_names: tuple[str, ...]
    lateral_residual: np.ndarray
    saturated: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def steps(self) -> int:
        """Number of steps N."""
        return int(self.t.shape[0] - 1)

    @property
    def position_error(self) -> np.ndarray:
        """Base position error |(x, y) - (x_d, y_d)|, shape (N+1,) [m]."""
        return np.hypot(self.x_e, self.y_e)

    def save_npz(self, path: str | Path) -> Path:
        """Write every array (and ``meta`` as JSON) to a compressed ``.npz``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {name: getattr(self, name) for name in (*SCALAR_FIELDS, *VECTOR_FIELDS)}
        arrays["lateral_residual"] = self.lateral_residual
        arrays["saturated"] = self.saturated
        arrays["diagnostic_names"] = np.array(self.diagnostic_names, dtype=str)
        arrays["meta"] = np.array(json.dumps(self.meta))
        np.savez_compressed(path, **arrays)
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> Log:
        """Read a log written by :meth:`save_npz`."""
        with np.load(path, allow_pickle=False) as data:
            values = {name: data[name] for name in data.files}
        values["diagnostic_names"] = tuple(str(n) for n in values["diagnostic_names"])
        values["meta"] = json.loads(str(values["meta"]))
        return cls(**values)

    def save_csv(self, path: str | Path) -> Path:
        """Write one row per sample; vector fields become columns ``q_1, q_2, ...``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        columns: list[tuple[str, np.ndarray]] = [(n, getattr(self, n)) for n in SCALAR_FIELDS]
        for name in VECTOR_FIELDS:
            array = getattr(self, name)
            if name == "diagnostics":
                labels = list(self.diagnostic_names)
            elif name in ("ee", "ee_d"):
                labels = [f"{name}_{axis}" for axis in "xyz"]
            elif name == "est":
                labels = ["est_x", "est_y", "est_phi"]
            elif name == "wheel_angles":
                labels = ["wheel_angle_left", "wheel_angle_right"]
            else:
                labels = [f"{name}_{i + 1}" for i in range(array.shape[1])]
            columns.extend((label, array[:, i]) for i, label in enumerate(labels))
        columns.append(("saturated", self.saturated.astype(int)))
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([name for name, _ in columns])
            data = np.column_stack([values for _, values in columns])
            for row in data:
                writer.writerow([f"{value:.12g}" for value in row])
        return path
