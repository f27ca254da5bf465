r"""The position of one frame for many configurations at once: forward kinematics as array maths.

A log of N samples needs the end effector's world position at every sample. Calling Pinocchio
N times costs about a microsecond per call in the call and in reading the result back, far more
than the kinematics itself. :class:`FramePositions` walks the chain from the frame to the root
once, at construction, and then maps a point through it for all N configurations together:

.. math::

    p = M_1 X_1(q_1) \, M_2 X_2(q_2) \cdots M_k X_k(q_k) \, t_f

with :math:`M_j` the joint placements in their parents, :math:`X_j` the joint motions and
:math:`t_f` the frame's offset in its joint. Evaluated from the right, each factor only moves an
(N, 3) array of points: a revolute joint rotates them about its axis (Rodrigues' formula, two
columns for an axis-aligned joint), a prismatic joint adds ``q a``, the planar root rotates and
translates them. Joint kinds other than these (spherical, free-flyer, mimic, helical, ...) make
the whole computation fall back to one Pinocchio call per sample, with the same result.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}

Step = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _rotation_step(axis: np.ndarray, cos_sin: Callable[[np.ndarray], tuple]) -> Step:
    """Rotate points (N, 3) about a unit ``axis`` by the angle whose (cos, sin) the joint gives."""
    index = [i for i in range(3) if abs(axis[i]) == 1.0]
    if len(index) == 1 and np.count_nonzero(axis) == 1:
        k = index[0]
        i, j = (k + 1) % 3, (k + 2) % 3
        sign = float(axis[k])

        def aligned(points: np.ndarray, configs: np.ndarray) -> np.ndarray:
            c, s = cos_sin(configs)
            s = sign * s
            out = points.copy()
            out[:, i] = c * points[:, i] - s * points[:, j]
            out[:, j] = s * points[:, i] + c * points[:, j]
            return out

        return aligned

    def unaligned(points: np.ndarray, configs: np.ndarray) -> np.ndarray:
        c, s = cos_sin(configs)
        along = points @ axis
        return (
            points * c[:, None]
            + np.cross(axis, points) * s[:, None]
            + np.outer(along * (1.0 - c), axis)
        )

    return unaligned


def _motion_axis(joint: pin.JointModel, nq: int) -> np.ndarray:
    """The unit axis of a one-degree-of-freedom joint, from its motion subspace at q = 0."""
    data = joint.createData()
    joint.calc(data, np.array([1.0, 0.0] if nq == 2 else [0.0]))
    subspace = np.asarray(data.S, dtype=float).reshape(6)
    return subspace[3:] if joint.shortname().startswith("JointModelR") else subspace[:3]


def _joint_step(joint: pin.JointModel) -> Step | None:
    """The map of points through the joint's motion, or None for a kind handled per sample."""
    kind = joint.shortname().removeprefix("JointModel")
    iq = joint.idx_q
    if kind in ("RX", "RY", "RZ", "RevoluteUnaligned"):
        axis = np.array(_AXES[kind[1]]) if len(kind) == 2 else _motion_axis(joint, 1)
        return _rotation_step(axis, lambda c: (np.cos(c[:, iq]), np.sin(c[:, iq])))
    if kind in ("RUBX", "RUBY", "RUBZ", "RevoluteUnboundedUnaligned"):
        axis = np.array(_AXES[kind[3]]) if len(kind) == 4 else _motion_axis(joint, 2)
        return _rotation_step(axis, lambda c: (c[:, iq], c[:, iq + 1]))
    if kind in ("PX", "PY", "PZ", "PrismaticUnaligned"):
        axis = np.array(_AXES[kind[1]]) if len(kind) == 2 else _motion_axis(joint, 1)
        return lambda points, c: points + np.outer(c[:, iq], axis)
    if kind == "Planar":
        rotate = _rotation_step(np.array(_AXES["Z"]), lambda c: (c[:, iq + 2], c[:, iq + 3]))

        def planar(points: np.ndarray, c: np.ndarray) -> np.ndarray:
            out = rotate(points, c)
            out[:, 0] += c[:, iq]
            out[:, 1] += c[:, iq + 1]
            return out

        return planar
    return None


class FramePositions:
    """World positions of frame ``frame_id`` of ``model`` for many configurations.

    Args:
        model: The Pinocchio model.
        frame_id: The frame.

    Calling the object with configurations of shape (N, nq) returns positions (N, 3) [m], the
    same as ``pin.forwardKinematics`` + ``pin.updateFramePlacement`` per row.
    """

    def __init__(self, model: pin.Model, frame_id: int) -> None:
        """Walk the chain from the frame's joint to the root."""
        self.model = model
        self.frame_id = frame_id
        frame = model.frames[frame_id]
        self._offset = np.array(frame.placement.translation, dtype=float)
        chain: list[tuple[Step, np.ndarray, np.ndarray]] = []
        joint = frame.parentJoint
        vectorised = True
        while joint > 0:
            step = _joint_step(model.joints[joint])
            if step is None:
                vectorised = False
                break
            placement = model.jointPlacements[joint]
            chain.append(
                (step, np.array(placement.rotation.T, dtype=float), placement.translation.copy())
            )
            joint = model.parents[joint]
        #: Whether the positions come from array maths (else one Pinocchio call per sample).
        self.vectorised = vectorised
        self._chain = chain
        self._data = model.createData() if not vectorised else None

    def __call__(self, configs: np.ndarray) -> np.ndarray:
        """Positions (N, 3) of the frame for configurations (N, nq)."""
        configs = np.asarray(configs, dtype=float).reshape(-1, self.model.nq)
        if not self.vectorised:
            return self._per_sample(configs)
        points = np.broadcast_to(self._offset, (configs.shape[0], 3))
        for step, rotation_t, translation in self._chain:
            points = step(points, configs) @ rotation_t + translation
        return np.ascontiguousarray(points)

    def _per_sample(self, configs: np.ndarray) -> np.ndarray:
        model, data, frame = self.model, self._data, self.frame_id
        out = np.empty((configs.shape[0], 3))
        for k, config in enumerate(configs):
            pin.forwardKinematics(model, data, config)
            out[k] = pin.updateFramePlacement(model, data, frame).translation
        return out
