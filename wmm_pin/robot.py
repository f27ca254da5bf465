"""The wheeled mobile manipulator: a URDF loaded into Pinocchio on a planar root joint."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from wmm_pin.detection import RobotOptions, default_lock_value, detect, set_joint
from wmm_pin.end_effector import frame_id, frame_names
from wmm_pin.errors import InvalidParameter, InvalidState
from wmm_pin.models import based_model, mount_in_base, planar_model, reduced_model
from wmm_pin.resources import urdf_path
from wmm_pin.state import State
from wmm_pin.urdf_io import URDFInfo, parse_urdf_string, read_urdf

logger = logging.getLogger(__name__)

#: The paper robot's ready posture (theta_1, theta_2) [rad]: the arm bent, its end effector
#: ahead of the base, away from the reach boundary and from the singular stretched posture.
PAPER_READY = (math.pi / 4, -1.2)


class WMM:
    """One wheeled mobile manipulator.

    The Pinocchio model has a planar root joint, q = (x, y, cos phi, sin phi, q_arm), whose
    velocity is expressed in the base frame (v_x, v_y, w); the unicycle is (v, 0, w). The base
    frame lies on the ground under the centre of the wheel axle, x forward; the URDF's root link
    hangs from it at a fixed offset (``root_to_base``), so world poses are those of the URDF as
    published. Only the base and the arm joints (those between the base and the end-effector
    frame) are kept; wheels and any other joints are locked in a reduced model. The full model
    (wheels included) is kept for drawing.

    Build one with :meth:`from_urdf` or :meth:`paper`. A ``WMM`` owns a ``pin.Data`` that the
    kinematics functions use as scratch space, so one robot must not be used from two threads.

    Attributes:
        name: Robot name from the URDF.
        source: Where the URDF came from.
        base: Wheel geometry and wheel speed limit (an effective half track for skid steer).
        detection: What was read off the URDF and where each value came from.
        ee_frame: Name of the end-effector frame.
        arm_joints: Names of the arm joints, base side first.
        locked: Value of every locked joint, by name [rad or m].
        wheels: Every driven wheel, the left side first (one per side for a differential drive).
        root_to_base: The URDF root link's pose in the base frame, shape (4, 4).
        q_lower, q_upper: Arm joint position limits, shape (n_arm,) (``+-inf`` where none).
        q_mid: Middle of each limited joint's range (0 where unlimited), shape (n_arm,).
        qdot_max: Arm joint velocity limits, shape (n_arm,) (``inf`` where none).
        arm_idx_q, arm_nq: Where each arm joint's coordinates start in the Pinocchio
            configuration, and how many it has (2, cos and sin, for a continuous joint).
    """

    def __init__(self, info: URDFInfo, ee_frame: str | None = None, **options: Any) -> None:
        """Build from a validated URDF (``options``: those of :meth:`from_urdf`)."""
        self.info = info
        self.name = info.name
        self.source = info.source
        published = planar_model(info.xml, info.source)
        found = detect(info, published, RobotOptions(ee_frame=ee_frame, **options))
        found.check()
        assert found.ee_frame is not None and found.layout and found.base_origin
        self.detection = found
        self.base = found.base()
        self.wheels = found.layout.wheels
        self.ee_frame = found.ee_frame.value
        self.arm_joints = found.arm_joints
        self.locked = found.locked
        origin = np.asarray(found.base_origin.value)
        self.root_to_base = np.eye(4)
        self.root_to_base[:3, 3] = 0.0 - origin
        self.root_to_base.flags.writeable = False
        full = based_model(info, published, origin)
        self.full_model = full
        self.full_data = full.createData()
        #: Arm names renamed when the arm was mounted (original -> combined); empty otherwise.
        self.renamed: dict[str, str] = {}
        self._ready_q: np.ndarray | None = None
        self.model, self._full_reference = reduced_model(full, self.locked, info.source)
        self.data = self.model.createData()
        self.ee_frame_id = frame_id(self.model, self.ee_frame)
        #: Pinocchio id of the first arm joint (the mount point M), the root joint without arm.
        self.mount_joint_id = self.model.getJointId(self.arm_joints[0]) if self.arm_joints else 1
        #: The last (state, FrameState) of :func:`wmm_pin.kinematics.ee_frame_state`.
        self._frame_cache: tuple[State, Any] | None = None
        #: Columns of Pinocchio's base-and-arm Jacobian kept by the nonholonomic one (v, w, q').
        self.nonholonomic_columns = np.array([0, *range(2, self.model.nv)], dtype=np.intp)
        self._scratch = pin.neutral(self.model)
        #: The first arm joint (the mount point M) in the base frame, shape (3,) [m].
        self.mount_in_base = mount_in_base(self.model, self.mount_joint_id)
        self._arm_limits(info)
        logger.debug(
            "loaded %s: arm joints %s, end effector %s, locked %s",
            self.name, self.arm_joints, self.ee_frame, sorted(self.locked),
        )  # fmt: skip

    def _arm_limits(self, info: URDFInfo) -> None:
        """The arm joints' coordinates and limits (read-only arrays)."""
        self.arm_idx_q = [self.model.idx_qs[self.model.getJointId(n)] for n in self.arm_joints]
        self.arm_nq = [self.model.nqs[self.model.getJointId(n)] for n in self.arm_joints]
        self._simple_arm = all(n == 1 for n in self.arm_nq)
        self.q_lower = np.array([info.joints[n].lower for n in self.arm_joints], dtype=float)
        self.q_upper = np.array([info.joints[n].upper for n in self.arm_joints], dtype=float)
        self.qdot_max = np.array([info.joints[n].velocity for n in self.arm_joints], dtype=float)
        limited = np.isfinite(self.q_lower) & np.isfinite(self.q_upper)
        #: Middle of each limited joint's range (0 for unlimited joints), shape (n_arm,).
        self.q_mid = np.where(
            limited,
            0.5 * (np.where(limited, self.q_lower, 0.0) + np.where(limited, self.q_upper, 0.0)),
            0.0,
        )
        for array in (self.q_lower, self.q_upper, self.qdot_max, self.q_mid):
            array.flags.writeable = False

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        ee_frame: str | None = None,
        *,
        wheel_joints: Sequence[str] | None = None,
        left_wheels: Sequence[str] | None = None,
        right_wheels: Sequence[str] | None = None,
        wheel_radius: float | None = None,
        half_track: float | None = None,
        max_wheel_speed: float | None = None,
        track_multiplier: float = 1.0,
        locked: Mapping[str, float] | None = None,
    ) -> WMM:
        """Load a wheeled mobile manipulator from a URDF file, used as published.

        :mod:`wmm_pin.detection` says how each value is read off the file and
        ``wmm inspect FILE`` prints them with their sources; every option has a flag and an
        experiment file key of the same name (``--wheel-radius``, ``[robot] wheel_radius``).

        Args:
            path: The ``.urdf`` file.
            ee_frame: End-effector frame (a link or joint name). When ``None``: the leaf link
                below the most movable joints, or the makers' end-effector link between tied
                leaves (two fingers).
            wheel_joints: (left, right) wheel joint names, in either order. When ``None``, the
                continuous joints whose name contains "wheel" (and not "caster"): two, or two
                or more per side (skid steer).
            left_wheels: Every driven wheel joint of the left side (skid steer), with
                ``right_wheels``; not with ``wheel_joints``.
            right_wheels: Every driven wheel joint of the right side.
            wheel_radius: Overrides the radius read from the wheels' geometry [m].
            half_track: Overrides half the wheel separation read from the wheel joints [m].
            max_wheel_speed: Overrides the wheel joints' velocity limit [rad/s].
            track_multiplier: Effective over geometric track, for skid steer (it multiplies
                ``half_track`` too) [-].
            locked: Joints to hold fixed, with their positions; every joint that is neither a
                wheel nor on the path to ``ee_frame`` is locked too (at 0, or its range's middle
                when 0 is outside it).

        Raises:
            URDFNotFound: ``path`` does not exist.
            InvalidURDF: The file is malformed or is not a usable wheeled robot
                (:class:`~wmm_pin.errors.NoWheelsFound`, :class:`~wmm_pin.errors.WheelsOffAxle`,
                :class:`~wmm_pin.errors.WheelRadiusUnknown` name the option to pass).
            FrameNotFound: ``ee_frame``, a wheel joint or a locked joint does not exist.
            InvalidParameter: A non-positive wheel radius, half track or speed limit, or
                several candidate end effectors (field ``ee_frame``).
        """
        return cls(
            read_urdf(path),
            ee_frame,
            wheel_joints=wheel_joints,
            left_wheels=left_wheels,
            right_wheels=right_wheels,
            wheel_radius=wheel_radius,
            half_track=half_track,
            max_wheel_speed=max_wheel_speed,
            track_multiplier=track_multiplier,
            locked=locked,
        )

    @classmethod
    def from_urdf_string(cls, xml: str, ee_frame: str | None = None, **kwargs: object) -> WMM:
        """Like :meth:`from_urdf`, from the URDF's text."""
        return cls(parse_urdf_string(xml), ee_frame, **kwargs)

    @classmethod
    def paper(cls, **kwargs: object) -> WMM:
        """The paper's robot, ``urdf/paper_wmm.urdf`` (D 0.25, L1 0.2, L2 0.4, b = r = 0.04 m).

        Args:
            **kwargs: Passed to :meth:`from_urdf` (for example ``half_track=0.165`` for a real
                Pioneer 3-DX track).
        """
        robot = cls.from_urdf(urdf_path("paper_wmm.urdf"), "ee_link", **kwargs)  # type: ignore[arg-type]
        robot.set_ready(PAPER_READY)
        return robot

    @classmethod
    def mount(
        cls,
        arm: str | Path,
        base: str | Path | None = None,
        mount: object = None,
        ee_frame: str | None = None,
        locked: Mapping[str, float] | None = None,
        *,
        mount_frame: str = "arm_mount",
        prefix: str | None = None,
        on_clash: str = "prefix",
        ready: Sequence[float] | None = None,
        **kwargs: object,
    ) -> WMM:
        """Mount an arm on a differential-drive base: one robot from two URDFs.

        The arm's root link is fixed to the base frame ``mount_frame`` at the placement
        ``mount``; the combined description (meshes resolved to absolute paths) is
        ``robot.info.xml`` and :meth:`write_urdf` saves it. See :mod:`wmm_pin.mount`.

        Args:
            arm: A URDF file, or an example-robot-data name (``"panda"``, ``"ur5"``,
                ``"kinova"``, ...).
            base: The base URDF (default the shipped ``urdf/mobile_base.urdf``, a mobile
                manipulator's base; ``urdf/diff_drive_base.urdf`` is the paper's small one).
            mount: ``arm_root_to_mount_frame``: ``None`` (identity), a ``pin.SE3``, a 4 x 4
                matrix, (x, y, z) [m] or (x, y, z, roll, pitch, yaw) [m, rad].
            ee_frame: End-effector frame, an arm name as in the arm's URDF. When ``None``: the
                known default of an example-robot-data arm, else detected (see
                :meth:`from_urdf`).
            locked: Joint positions to hold (arm names as in the arm's URDF); joints off the path
                to the end effector (fingers) are locked anyway, at 0 or mid-range.
            mount_frame: Base link or joint the arm hangs from.
            prefix: Put this in front of every arm link, joint and material name.
            on_clash: ``"prefix"`` renames arm names the base also uses (``robot.renamed``),
                ``"raise"`` raises :class:`InvalidURDF`.
            ready: Default arm posture for :meth:`ready_state`, shape (n_arm,) [rad or m].
            **kwargs: Passed to :meth:`from_urdf` (``wheel_radius=``, ``max_wheel_speed=``...).

        Raises:
            WmmError: As :func:`wmm_pin.mount.mount_arm` says (unknown names listing the valid
                ones, missing or malformed files, clashing names, a malformed ``mount``).
        """
        from wmm_pin.mount import mount_arm

        return mount_arm(
            cls,
            arm,
            base=base,
            mount=mount,
            ee_frame=ee_frame,
            locked=locked,
            mount_frame=mount_frame,
            prefix=prefix,
            on_clash=on_clash,
            ready=ready,
            **kwargs,
        )

    def write_urdf(self, path: str | Path) -> Path:
        """Save the robot's URDF (mesh file names made absolute) and return the path."""
        from wmm_pin.meshes import resolved_xml

        source = Path(self.source)
        xml = resolved_xml(self.info.xml, source if source.is_file() else None)
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text('<?xml version="1.0"?>\n' + xml + "\n", encoding="utf-8")
        return out

    def set_ready(self, q: Sequence[float]) -> None:
        """Set the posture :meth:`ready_state` returns, shape (n_arm,).

        Raises:
            InvalidParameter: Wrong size or outside the joint limits (field ``ready``).
        """
        values = np.array(q, dtype=float).reshape(-1)
        if values.shape != (self.n_arm,) or not np.all(np.isfinite(values)):
            raise InvalidParameter("ready", f"expected {self.n_arm} finite numbers, got {q!r}")
        if np.any(values < self.q_lower - 1e-9) or np.any(values > self.q_upper + 1e-9):
            raise InvalidParameter("ready", f"{values} is outside the joint limits")
        values.flags.writeable = False
        self._ready_q = values

    @property
    def has_ready_posture(self) -> bool:
        """Whether a ready posture is known (shipped, given to :meth:`mount`, :meth:`set_ready`)."""
        return self._ready_q is not None

    def ready_state(self) -> State:
        """Base at the origin, arm in its ready posture (the neutral one when none is known)."""
        if self._ready_q is None:
            return self.neutral_state()
        return State(0.0, 0.0, 0.0, self._ready_q)

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return len(self.arm_joints)

    @property
    def n_inputs(self) -> int:
        """Number of inputs: v, w and one rate per arm joint."""
        return 2 + len(self.arm_joints)

    @property
    def frame_names(self) -> list[str]:
        """Every frame the end effector can be chosen from."""
        return frame_names(self.full_model)

    def configuration(self, state: State) -> np.ndarray:
        """Pinocchio configuration (x, y, cos phi, sin phi, q_arm...) of ``state``, a new array.

        Raises:
            InvalidState: ``state.q`` does not have one entry per arm joint.
        """
        return self._write_configuration(state, np.empty(self.model.nq))

    def scratch_configuration(self, state: State) -> np.ndarray:
        """:meth:`configuration` in the robot's scratch array (valid until the next call).

        For hot paths that hand the configuration straight to Pinocchio and keep nothing.
        """
        return self._write_configuration(state, self._scratch)

    def _write_configuration(self, state: State, config: np.ndarray) -> np.ndarray:
        q = state.q
        if q.shape[0] != len(self.arm_joints):
            raise InvalidState(
                "q", f"has {q.shape[0]} entries, the robot has {len(self.arm_joints)} arm joints"
            )
        phi = state.phi  # entry by entry: cheaper than converting a tuple
        config[0], config[1], config[2], config[3] = state.x, state.y, math.cos(phi), math.sin(phi)
        if self._simple_arm:
            config[4:] = q
            return config
        for value, idx, nq in zip(q.tolist(), self.arm_idx_q, self.arm_nq, strict=True):
            config[idx : idx + nq] = value if nq == 1 else (math.cos(value), math.sin(value))
        return config

    def state(self, configuration: npt.ArrayLike) -> State:
        """The :class:`State` of a Pinocchio configuration (phi in (-pi, pi])."""
        config = np.asarray(configuration, dtype=float)
        if config.shape != (self.model.nq,):
            raise InvalidState(
                "configuration", f"has shape {config.shape}, expected ({self.model.nq},)"
            )
        phi = math.atan2(config[3], config[2])
        if self._simple_arm:
            q = config[4:]
        else:
            q = np.array(
                [
                    config[idx] if nq == 1 else math.atan2(config[idx + 1], config[idx])
                    for idx, nq in zip(self.arm_idx_q, self.arm_nq, strict=True)
                ]
            )
        return State(config[0], config[1], phi, q)

    def neutral_state(self) -> State:
        """Base at the origin heading along x, arm joints at 0 (or mid-range when 0 is outside)."""
        q = [default_lock_value(lo, hi) for lo, hi in zip(self.q_lower, self.q_upper, strict=True)]
        return State(0.0, 0.0, 0.0, np.array(q, dtype=float))

    def check_state(self, state: State) -> None:
        """Raise :class:`InvalidState` if ``state`` does not fit this robot."""
        self.configuration(state)

    def full_configuration(
        self, state: State, wheel_angles: tuple[float, float] = (0.0, 0.0)
    ) -> np.ndarray:
        """Configuration of the full model (wheels and locked joints included), for drawing.

        Args:
            state: Base pose and arm joints.
            wheel_angles: (left, right) wheel rotation [rad], positive driving forward; every
                wheel of a side turns alike.
        """
        config = self._full_reference.copy()
        config[:4] = (state.x, state.y, math.cos(state.phi), math.sin(state.phi))
        for name, value in zip(self.arm_joints, state.q, strict=True):
            set_joint(self.full_model, config, name, float(value))
        for wheel in self.wheels:
            angle = wheel_angles[0 if wheel.side == "left" else 1]
            set_joint(self.full_model, config, wheel.joint, wheel.sign * angle)
        return config

    def summary(self) -> str:
        """A human-readable description (see :func:`wmm_pin.inspection.describe`)."""
        from wmm_pin.inspection import describe

        return describe(self)

    def __repr__(self) -> str:
        """Short form: name, arm joints and end effector."""
        return f"WMM({self.name!r}, arm_joints={list(self.arm_joints)}, ee_frame={self.ee_frame!r})"
