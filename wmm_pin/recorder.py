"""What the simulation loops record of each robot, step by step, and the :class:`Log` it becomes.

One robot's run and every robot of a team are recorded the same way: the loop calls
:meth:`Recorder.add` once per sample with what the plant did (the fused loop of
:mod:`wmm_pin.sim_fused` extends flat lists of floats instead, :meth:`Recorder.flat`), and
:meth:`Recorder.finish` turns the lists into arrays (appending to lists is cheaper in the loop
than writing numpy rows) and
computes the end-effector positions by forward kinematics, outside the loop, for all samples at
once (:mod:`wmm_pin.batch_kinematics`).
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Callable, Sequence

import numpy as np

from wmm_pin.batch_kinematics import FramePositions
from wmm_pin.log import Log
from wmm_pin.plant import Applied
from wmm_pin.robot import WMM
from wmm_pin.state import State


class FlatSeries(list[float]):
    """One series of a run's samples as a flat list of floats, sample after sample."""


class Recorder:
    """The samples of one robot's run.

    Args:
        robot: The robot.
        diagnostic_names: Names of the controller's diagnostics logged each sample.
    """

    def __init__(self, robot: WMM, diagnostic_names: Sequence[str]) -> None:
        """Start with no sample."""
        self.robot = robot
        self.diagnostic_names = tuple(diagnostic_names)
        self.poses: list[tuple[float, ...]] = []  # (x, y, phi, measured x, y, phi)
        self.applied: list[Applied] = []
        self.wheel_angles: list[tuple[float, float]] = []
        self.q: list[np.ndarray] = []
        self.qdot: list[np.ndarray] = []
        self.diagnostics: list[Sequence[float]] = []

    @property
    def is_flat(self) -> bool:
        """Whether the series are flat buffers of floats (:meth:`flat`)."""
        return isinstance(self.poses, FlatSeries)

    def __len__(self) -> int:
        """Number of samples recorded."""
        return len(self.poses) // 6 if self.is_flat else len(self.poses)

    def flat(self) -> tuple[Callable[[Sequence[float]], None], ...]:
        """Keep the series as flat buffers of floats; the ``extend`` of each, for a fused loop.

        Each buffer is one list of floats (:class:`FlatSeries`): a sample adds no container
        that outlives its step, so the collector has nothing to scan, and the log reads each
        buffer in one pass (a list's ``extend`` by a tuple costs a sixth of an
        ``array('d')``'s). A sample extends, in this order, the poses by (x, y, phi,
        measured x, y, phi), the applied command by (v, w, left, right, saturated), the wheel
        angles by (left, right), the joints and their commanded rates by the arm's size each,
        and the diagnostics by as many floats as they have names.

        Raises:
            ValueError: Samples were recorded already.
        """
        if len(self):
            raise ValueError("the recorder holds samples already")
        series = [FlatSeries() for _ in range(6)]
        # the flat buffers replace the lists of rows (of floats, not rows: hence the ignore)
        (self.poses, self.applied, self.wheel_angles, self.q, self.qdot,
         self.diagnostics) = series  # type: ignore[assignment]  # fmt: skip
        return tuple(buffer.extend for buffer in series)

    def add(
        self,
        state: State,
        measured: State,
        applied: Applied,
        qdot: np.ndarray,
        wheel_angles: tuple[float, float],
        diagnostics: Sequence[float],
    ) -> None:
        """Record one sample.

        Args:
            state: The true state at the sample.
            measured: What the controller was last given.
            applied: What the plant applied over the step from this sample.
            qdot: The joint rates commanded over it.
            wheel_angles: (left, right) wheel angles at the sample [rad].
            diagnostics: The controller's diagnostics.
        """
        # the plant's own tuples are kept as they are: cheaper than one wider row a sample
        self.poses.append((state.x, state.y, state.phi, measured.x, measured.y, measured.phi))
        self.applied.append(applied)
        self.wheel_angles.append(wheel_angles)
        self.q.append(state.q)
        self.qdot.append(qdot)
        self.diagnostics.append(diagnostics)

    def finish(
        self,
        dt: float,
        meta: dict,
        *,
        posture: dict[str, np.ndarray] | None = None,
        ee_d: np.ndarray | None = None,
    ) -> Log:
        """The log of the samples recorded.

        Args:
            dt: Step length [s].
            meta: Run parameters.
            posture: Posture reference arrays ``x_d, y_d, phi_d, v_d, w_d`` (N+1,) and ``q_d``
                (N+1, n_arm), when the run tracked one (``ee_d`` then defaults to their forward
                kinematics).
            ee_d: Desired end-effector positions, shape (N+1, 3) or more rows (cut to N+1).
        """
        robot, n, arm = self.robot, len(self), self.robot.n_arm
        poses = _floats(self.poses, n, 6)
        applied = _floats(self.applied, n, 5)
        x, y, phi = poses[:, 0].copy(), poses[:, 1].copy(), poses[:, 2].copy()
        q = _vectors(self.q, n, arm)
        reference: dict[str, np.ndarray] = {}
        if posture is not None:
            reference = {name: np.asarray(values)[:n].copy() for name, values in posture.items()}
            if ee_d is None:
                ee_d = ee_positions(robot, reference["x_d"], reference["y_d"],
                                    reference["phi_d"], reference["q_d"])  # fmt: skip
        return Log(
            t=np.arange(n) * dt,
            x=x,
            y=y,
            phi=phi,
            q=q,
            est=poses[:, 3:6].copy(),
            v=applied[:, 0].copy(),
            w=applied[:, 1].copy(),
            qdot=_vectors(self.qdot, n, arm),
            wheel_speeds=applied[:, 2:4].copy(),
            wheel_angles=_floats(self.wheel_angles, n, 2),
            ee=ee_positions(robot, x, y, phi, q),
            saturated=applied[:, 4].astype(bool),
            diagnostics=_floats(self.diagnostics, n, len(self.diagnostic_names)),
            diagnostic_names=self.diagnostic_names,
            meta=meta,
            ee_d=None if ee_d is None else np.asarray(ee_d, dtype=float)[:n].copy(),
            **reference,
        )


def _floats(rows: Sequence[Sequence[float]], n: int, width: int) -> np.ndarray:
    """``n`` rows of ``width`` floats (the tuples a loop recorded) as one (n, width) array.

    Each row is packed to bytes in C and the bytes joined: about a third of the cost of reading
    the rows as one stream of floats, a fifth of ``np.array`` over the tuples. A flat buffer
    (:meth:`Recorder.flat`) is read as one stream of floats.
    """
    if isinstance(rows, FlatSeries):
        if len(rows) != n * width:
            raise ValueError(f"a flat series holds {len(rows)} floats, not {n} x {width}")
        return np.fromiter(rows, float, n * width).reshape(n, width)
    pack = struct.Struct(f"={width}d").pack
    try:
        data = b"".join(itertools.starmap(pack, rows))
    except struct.error:  # a row of another width: numpy says which
        return np.array(rows, dtype=float).reshape(n, width)
    return np.frombuffer(bytearray(data)).reshape(n, width)


def _vectors(rows: list[np.ndarray], n: int, width: int) -> np.ndarray:
    """``n`` vectors of ``width`` entries as one new (n, width) float array.

    The loops record the float64 vectors of :class:`~wmm_pin.state.State` and
    :class:`~wmm_pin.state.Command`: when they are contiguous, their bytes are joined in one
    call (a quarter of the cost of ``np.array`` over the list); otherwise numpy copies them.
    """
    if isinstance(rows, FlatSeries):
        return _floats(rows, n, width)
    first = rows[0] if n else None
    if width and isinstance(first, np.ndarray) and first.dtype == np.float64:
        try:
            data = b"".join(rows)  # type: ignore[arg-type]  # numpy arrays are buffers
        except TypeError:  # a strided view has no contiguous buffer
            data = b""
        if len(data) == 8 * n * width:
            return np.frombuffer(bytearray(data)).reshape(n, width)
    return np.array(rows, dtype=float).reshape(n, width)


def configurations(
    robot: WMM, x: np.ndarray, y: np.ndarray, phi: np.ndarray, q: np.ndarray
) -> np.ndarray:
    """Pinocchio configurations of many states at once, shape (N, nq).

    Args:
        robot: The robot.
        x: Base x, shape (N,).
        y: Base y, shape (N,).
        phi: Base headings, shape (N,).
        q: Arm joints, shape (N, n_arm).
    """
    x = np.asarray(x, dtype=float)
    q = np.asarray(q, dtype=float).reshape(x.shape[0], robot.n_arm)
    configs = np.empty((x.shape[0], robot.model.nq))
    configs[:, 0] = x
    configs[:, 1] = y
    configs[:, 2] = np.cos(phi)
    configs[:, 3] = np.sin(phi)
    for column, idx, nq in zip(q.T, robot.arm_idx_q, robot.arm_nq, strict=True):
        if nq == 1:
            configs[:, idx] = column
        else:
            configs[:, idx] = np.cos(column)
            configs[:, idx + 1] = np.sin(column)
    return configs


def ee_positions(
    robot: WMM, x: np.ndarray, y: np.ndarray, phi: np.ndarray, q: np.ndarray
) -> np.ndarray:
    """World end-effector positions of many states, shape (N, 3) [m] (array maths, no loop)."""
    return FramePositions(robot.model, robot.ee_frame_id)(configurations(robot, x, y, phi, q))
