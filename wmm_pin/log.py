"""The record of a simulated run: arrays of every signal, written to ``.npz`` and ``.csv``."""

from __future__ import annotations

import csv
import json
import math
import os
import struct
import zipfile
import zlib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import lateral_velocities, wrap_angles

#: Fields every log has, one row per sample.
REQUIRED_FIELDS = (
    "t", "x", "y", "phi", "q", "est", "v", "w", "qdot", "wheel_speeds", "wheel_angles", "ee",
    "saturated", "diagnostics",
)  # fmt: skip
#: Fields of a run that tracked a posture reference (``None`` otherwise).
POSTURE_FIELDS = ("x_d", "y_d", "phi_d", "v_d", "w_d", "q_d")
#: Column labels of the fields with several columns (CSV), when not numbered.
_LABELS = {
    "est": ("est_x", "est_y", "est_phi"),
    "wheel_speeds": ("wheel_speed_left", "wheel_speed_right"),
    "wheel_angles": ("wheel_angle_left", "wheel_angle_right"),
    "ee": ("ee_x", "ee_y", "ee_z"),
    "ee_d": ("ee_d_x", "ee_d_y", "ee_d_z"),
}


#: Columns of the two-dimensional fields (-1: any number); the others are one-dimensional.
_COLUMNS: dict[str, Any] = {
    "q": -1, "qdot": -1, "q_d": -1, "diagnostics": -1, "est": 3, "wheel_speeds": 2,
    "wheel_angles": 2, "ee": 3, "ee_d": 3,
}  # fmt: skip


@dataclass
class Log:
    """Every signal of a run, one row per sample k = 0..N (time t_k = k dt).

    The command in row k is the one held over [t_k, t_k+1]; the last row's command was computed
    but not applied. Angles are unwrapped (continuous). Wheel pairs are (left, right).

    Attributes:
        t: Times, shape (N+1,) [s].
        x, y, phi: True base pose, shape (N+1,).
        q: True arm joints, shape (N+1, n_arm).
        est: Pose the controller was last given (odometry, noise, delay), shape (N+1, 3).
        v, w: Base velocity the plant applied, shape (N+1,).
        qdot: Commanded joint rates, shape (N+1, n_arm).
        wheel_speeds: Wheel speeds the plant applied (eq. 15), shape (N+1, 2) [rad/s].
        wheel_angles: Wheel angles at each sample, shape (N+1, 2) [rad].
        ee: True end-effector position, shape (N+1, 3) [m].
        saturated: Whether the plant had to saturate a wheel, shape (N+1,).
        diagnostics: The controller's diagnostics (sliding variables), shape (N+1, k).
        diagnostic_names: Their names, length k.
        meta: Run parameters (robot, dt, plant, options, seed, wall time...), JSON-serialisable.
        x_d, y_d, phi_d, v_d, w_d: Base reference, shape (N+1,) (posture references only).
        q_d: Joint reference, shape (N+1, n_arm) (posture references only).
        ee_d: Desired end-effector position, shape (N+1, 3): the reference's, or the forward
            kinematics of the desired posture.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    phi: np.ndarray
    q: np.ndarray
    est: np.ndarray
    v: np.ndarray
    w: np.ndarray
    qdot: np.ndarray
    wheel_speeds: np.ndarray
    wheel_angles: np.ndarray
    ee: np.ndarray
    saturated: np.ndarray
    diagnostics: np.ndarray
    diagnostic_names: tuple[str, ...] = ()
    meta: dict = field(default_factory=dict)
    x_d: np.ndarray | None = None
    y_d: np.ndarray | None = None
    phi_d: np.ndarray | None = None
    v_d: np.ndarray | None = None
    w_d: np.ndarray | None = None
    q_d: np.ndarray | None = None
    ee_d: np.ndarray | None = None

    @property
    def steps(self) -> int:
        """Number of steps N."""
        return int(self.t.shape[0] - 1)

    @property
    def dt(self) -> float:
        """Step length [s] (``meta["dt"]``, else the first interval)."""
        if "dt" in self.meta:
            return float(self.meta["dt"])
        return float(self.t[1] - self.t[0]) if self.t.shape[0] > 1 else 1.0

    @property
    def has_posture_reference(self) -> bool:
        """Whether the run tracked a posture reference (base errors are defined)."""
        return all(getattr(self, name) is not None for name in POSTURE_FIELDS)

    def _posture(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if not self.has_posture_reference:
            raise InvalidParameter(
                "log", "the run tracked no posture reference: it has no base or joint errors"
            )
        return self.x_d, self.y_d, self.phi_d, self.q_d  # type: ignore[return-value]

    @property
    def x_e(self) -> np.ndarray:
        """Along-track base error in the desired frame, shape (N+1,) [m]."""
        x_d, y_d, phi_d, _ = self._posture()
        return np.cos(phi_d) * (self.x - x_d) + np.sin(phi_d) * (self.y - y_d)

    @property
    def y_e(self) -> np.ndarray:
        """Cross-track base error in the desired frame, shape (N+1,) [m]."""
        x_d, y_d, phi_d, _ = self._posture()
        return -np.sin(phi_d) * (self.x - x_d) + np.cos(phi_d) * (self.y - y_d)

    @property
    def phi_e(self) -> np.ndarray:
        """Heading error wrapped to [-pi, pi), shape (N+1,) [rad]."""
        _, _, phi_d, _ = self._posture()
        return wrap_angles(self.phi - phi_d)

    @property
    def theta_e(self) -> np.ndarray:
        """Joint errors, shape (N+1, n_arm)."""
        return self.q - self._posture()[3]

    @property
    def position_error(self) -> np.ndarray:
        """Base position error |(x, y) - (x_d, y_d)|, shape (N+1,) [m]."""
        x_d, y_d, _, _ = self._posture()
        return np.hypot(self.x - x_d, self.y - y_d)

    @property
    def ee_error(self) -> np.ndarray:
        """|ee - ee_d|, shape (N+1,) [m]."""
        if self.ee_d is None:
            raise InvalidParameter("log", "the run has no desired end-effector position")
        return np.linalg.norm(self.ee - self.ee_d, axis=1)

    @property
    def lateral_residual(self) -> np.ndarray:
        """Body-frame lateral velocity of each step (eq. 7's residual), shape (N,) [m/s]."""
        return lateral_velocities(self.x, self.y, self.phi, self.dt)

    # ------------------------------------------------------------------ files
    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        """Every array of the log (``meta`` as JSON text), keyed ``prefix + name``."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            if f.name == "diagnostic_names":
                value = np.array(value, dtype=str)
            elif f.name == "meta":
                value = np.array(json.dumps(value))
            out[prefix + f.name] = np.asarray(value)
        return out

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, np.ndarray], prefix: str = "", source: str = "log"
    ) -> Log:
        """The log whose :meth:`arrays` these are.

        Raises:
            InvalidParameter: A missing or malformed array (the field names ``source``).
        """
        values: dict[str, Any] = {}
        for f in fields(cls):
            key = prefix + f.name
            if key not in arrays:
                if f.name in REQUIRED_FIELDS:
                    raise InvalidParameter(source, f"has no array {key!r}")
                continue
            values[f.name] = arrays[key]
        try:
            values["diagnostic_names"] = tuple(str(n) for n in values.get("diagnostic_names", ()))
            values["meta"] = json.loads(str(values.get("meta", "{}")))
        except (TypeError, ValueError):
            raise InvalidParameter(source, "its meta is not JSON") from None
        log = cls(**values)
        log.check(source)
        return log

    def check(self, source: str = "log") -> None:
        """Raise :class:`InvalidParameter` unless every array has one row per sample."""
        if self.t.ndim != 1 or self.t.shape[0] < 1 or not isinstance(self.meta, dict):
            raise InvalidParameter(source, "malformed: no time samples")
        n = self.t.shape[0]
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and f.name != "diagnostic_names":
                columns = _COLUMNS.get(f.name, ())
                if (
                    value.shape[:1] != (n,)
                    or value.dtype.kind not in "fbiu"
                    or value.ndim != 1 + (columns != ())
                    or (columns not in ((), -1) and value.shape[1] != columns)
                ):
                    raise InvalidParameter(source, f"array {f.name!r} has the wrong shape or type")
        if not np.all(np.diff(self.t) > 0):  # also false for a NaN time
            raise InvalidParameter(source, "its times do not increase")

    def save_npz(self, path: str | Path) -> Path:
        """Write every array (and ``meta`` as JSON) to a compressed ``.npz`` at ``path``."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, **self.arrays())  # type: ignore[arg-type]
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> Log:
        """Read a log written by :meth:`save_npz`.

        Raises:
            InvalidParameter: The file is missing, not an ``.npz`` or not a log (field ``log``).
        """
        return cls.from_arrays(read_npz(path), source="log")

    def save_csv(self, path: str | Path) -> Path:
        """Write one row per sample; vector fields become columns ``q_1, q_2, ...``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        columns: list[tuple[str, np.ndarray]] = []
        derived = {}
        if self.has_posture_reference:
            derived = {"x_e": self.x_e, "y_e": self.y_e, "phi_e": self.phi_e}
            derived["theta_e"] = self.theta_e
        for name, value in [*self.arrays().items(), *derived.items()]:
            if name in ("meta", "diagnostic_names"):
                continue
            array = np.asarray(value, dtype=float)
            if array.ndim == 1:
                columns.append((name, array))
                continue
            if name == "diagnostics":
                labels: tuple[str, ...] = self.diagnostic_names
            else:
                labels = _LABELS.get(name, tuple(f"{name}_{i + 1}" for i in range(array.shape[1])))
            columns.extend((label, array[:, i]) for i, label in enumerate(labels))
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([name for name, _ in columns])
            data = np.column_stack([values for _, values in columns])
            for row in data:
                writer.writerow([f"{value:.12g}" for value in row])
        return path


#: Largest uncompressed content of an ``.npz`` read (a small file can unpack to gigabytes).
MAX_NPZ_BYTES = 1 << 30


def read_npz(path: str | Path, field: str = "log") -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` file, without pickles.

    Raises:
        InvalidParameter: Missing, unreadable, truncated or not an ``.npz`` (naming ``field``).
    """
    path = Path(path)
    if not os.path.isfile(path):  # False, not OSError, for a name too long
        raise InvalidParameter(field, f"file not found: {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            size = sum(info.file_size for info in archive.infolist())
            if size > MAX_NPZ_BYTES:
                raise InvalidParameter(field, f"{path} holds {size} bytes, over {MAX_NPZ_BYTES}")
            for info in archive.infolist():  # numpy allocates what a header states, then reads
                if info.filename.endswith(".npy") and _stated_bytes(archive, info) > info.file_size:
                    raise InvalidParameter(field, f"{path}: an array states more than it holds")
        with np.load(path, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error,
            NotImplementedError, struct.error):  # fmt: skip
        raise InvalidParameter(field, f"{path} is not a readable .npz log") from None


def _stated_bytes(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> int:
    """The bytes of data the ``.npy`` header of ``info`` states (its shape times item size)."""
    with archive.open(info) as member:
        version = np.lib.format.read_magic(member)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(member)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(member)
        else:  # 3.0 only for structured types with non-Latin-1 names, which no log has
            raise ValueError(f"npy format {version}")
    return math.prod(shape) * dtype.itemsize
