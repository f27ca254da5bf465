"""The team's closed loop: coordinator, N plants integrated on the manifold, one log per robot.

Each step (in the style of :func:`wmm_pin.sim.simulate`, whose plant it repeats per robot):

1. measure every end effector (forward kinematics) and its arm mount;
2. the object's pose is the spring equilibrium of the end effectors, the internal forces follow
   (:class:`multi.springs.GraspSprings`);
3. the coordinator turns the object's motion into every robot's command (and slows the timing
   law when a robot nears a limit);
4. each plant holds its command over dt: the base moves along the exact arc of constant (v, w)
   (zero lateral velocity), the arm by ``pin.integrate``; wheels saturate at the plant if asked.

The run lasts until the (possibly slowed) timing law has ended plus ``settle`` seconds, or
``duration`` seconds when given.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from multi.errors import InvalidTeam
from multi.springs import grasp_distance_deviation
from multi.team import Team
from wmm_pin.errors import InvalidState, WmmError
from wmm_pin.kinematics import arc_step, lateral_velocities
from wmm_pin.log import Log
from wmm_pin.state import State

logger = logging.getLogger(__name__)

#: Keys of :func:`team_metrics`, in the order ``wmm team`` writes them.
METRIC_KEYS = (
    "object_max_pos_error_m",
    "object_final_pos_error_m",
    "object_max_heading_error_rad",
    "max_grasp_distance_deviation_m",
    "max_internal_force_n",
    "per_robot_max_ee_error_m",
    "lateral_velocity_residual_max",
    "min_time_scale",
    "steps",
    "wall_s",
)


class TeamSimulationError(WmmError):
    """The team run could not go on; ``log`` holds it up to there."""

    def __init__(self, message: str, log: TeamLog) -> None:
        """Keep the partial log."""
        super().__init__(message)
        self.log = log


@dataclass
class ObjectLog:
    """The object's signals, one row per sample k = 0..N.

    Attributes:
        t: Times, shape (N+1,) [s].
        pose: Equilibrium pose (x, y, z, psi), shape (N+1, 4) [m, rad] (psi unwrapped).
        pose_d: Desired pose at the virtual time, shape (N+1, 4).
        tau: Virtual time of the timing law, shape (N+1,) [s].
        time_scale: lambda, shape (N+1,).
        forces: Spring force of each grasp on the object, shape (N+1, n, 3) [N].
        stretch: Its outward component (positive: stretch, negative: squeeze), (N+1, n) [N].
        grasp_distance_deviation: Largest change of a distance between two grasps, (N+1,) [m].
        rate_use, position_use: Each robot's limit uses, shape (N+1, n).
        meta: Run parameters.
    """

    t: np.ndarray
    pose: np.ndarray
    pose_d: np.ndarray
    tau: np.ndarray
    time_scale: np.ndarray
    forces: np.ndarray
    stretch: np.ndarray
    grasp_distance_deviation: np.ndarray
    rate_use: np.ndarray
    position_use: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def position_error(self) -> np.ndarray:
        """|o - o_d|, shape (N+1,) [m]."""
        return np.linalg.norm(self.pose[:, :3] - self.pose_d[:, :3], axis=1)

    @property
    def heading_error(self) -> np.ndarray:
        """Heading error psi - psi_d wrapped to [-pi, pi), shape (N+1,) [rad]."""
        return (self.pose[:, 3] - self.pose_d[:, 3] + np.pi) % (2.0 * np.pi) - np.pi

    @property
    def internal_force(self) -> np.ndarray:
        """Largest |f_i| at each sample, shape (N+1,) [N]."""
        return np.linalg.norm(self.forces, axis=2).max(axis=1)

    def save_npz(self, path: str | Path) -> Path:
        """Write every array (``meta`` as JSON) to a compressed ``.npz``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        np.savez_compressed(path, meta=np.array(json.dumps(self.meta)), **arrays)
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> ObjectLog:
        """Read a log written by :meth:`save_npz`."""
        with np.load(path, allow_pickle=False) as data:
            values = {name: data[name] for name in data.files}
        values["meta"] = json.loads(str(values["meta"]))
        return cls(**values)


@dataclass
class TeamLog:
    """A team run: one :class:`~wmm_pin.log.Log` per robot and the object's log.

    Attributes:
        robots: Each robot's log (``ee_d`` is its desired grasp point; base fields of the
            reference are NaN: the robots track their end effectors).
        object: The object's log.
        meta: Run parameters and wall time.
    """

    robots: list[Log]
    object: ObjectLog
    meta: dict = field(default_factory=dict)

    @property
    def steps(self) -> int:
        """Number of steps N."""
        return int(self.object.t.shape[0] - 1)


def simulate_team(
    team: Team,
    coordinator,
    *,
    dt: float = 0.01,
    duration: float | None = None,
    settle: float = 2.0,
    initial_states: list[State] | None = None,
    saturate_wheels: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> TeamLog:
    """Run ``coordinator`` on ``team``.

    Args:
        team: The team.
        coordinator: A :class:`~multi.coordinator.Coordinator` or
            :class:`~multi.coordinator.CentralisedCoordinator` built for ``team`` with period
            ``dt``.
        dt: Step length [s].
        duration: Simulated time [s]; by default until the timing law ends plus ``settle``
            (at most three times its nominal duration plus ``settle``).
        settle: Time simulated after the timing law has ended [s].
        initial_states: Where the robots start; ``team.start`` by default.
        saturate_wheels: Scale (v, w) down at the plant when a wheel would exceed its limit.
        progress: Called as ``progress(k, N)`` now and then (N the largest step count).

    Raises:
        InvalidTeam: A non-positive ``dt`` or ``duration``, a coordinator of another period.
        TeamSimulationError: A non-finite state or a solver failure; its ``log`` holds the run.
    """
    if not (math.isfinite(dt) and dt > 0):
        raise InvalidTeam("dt", f"must be a positive number of seconds, got {dt}")
    if abs(coordinator.period - dt) > 1e-12:
        raise InvalidTeam("dt", f"is {dt} s but the coordinator's period is {coordinator.period}")
    nominal = team.trajectory.duration
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InvalidTeam("duration", f"must be a positive number of seconds, got {duration}")
    limit_s = duration if duration is not None else 3.0 * nominal + settle
    max_steps = max(1, round(limit_s / dt))
    wall_start = time.perf_counter()
    states = list(initial_states) if initial_states is not None else list(team.start)
    if len(states) != team.size:
        raise InvalidTeam("initial_states", f"expected {team.size} states, got {len(states)}")
    robots = team.robots
    for robot, state in zip(robots, states, strict=True):
        robot.check_state(state)
    springs = team.springs
    integrate = pin.integrate
    forward, frame_of = pin.forwardKinematics, pin.updateFramePlacement
    plants = []
    for robot, state in zip(robots, states, strict=True):
        config = robot.configuration(state)
        q = np.array(state.q)
        q.flags.writeable = False
        base = robot.base
        plants.append(
            {
                "robot": robot,
                "model": robot.model,
                "data": robot.data,
                "frame": robot.ee_frame_id,
                "mount": robot.model.getJointId(robot.arm_joints[0]),
                "simple": robot.model.nq == 4 + robot.n_arm,  # one coordinate per joint
                "config": config,
                "pose": [state.x, state.y, state.phi],
                "q": q,
                "velocity": np.zeros(robot.model.nv),
                "r": base.wheel_radius,
                "b": base.half_track,
                "max": base.max_wheel_speed,
                "angles": [0.0, 0.0],
                "rows": [],
                "qs": [],
                "rates": [],
                "ee": [],
                "ee_d": [],
                "diag": [],
            }
        )
    obj_rows: list[tuple] = []
    force_rows: list[list] = []
    stretch_rows: list[list] = []
    use_rows: list[list] = []
    deviation: list[float] = []
    offsets = team.offsets
    coordinator.reset(states)
    k = 0
    t = 0.0
    end_step: int | None = None if duration is None else max_steps
    psi_prev = None
    stride = max(1, max_steps // 100)
    try:
        while True:
            t = k * dt
            # 1. measure
            points, mounts, qs, current = [], [], [], []
            for plant in plants:
                forward(plant["model"], plant["data"], plant["config"])
                points.append(
                    frame_of(plant["model"], plant["data"], plant["frame"]).translation.tolist()
                )
                mounts.append(plant["data"].oMi[plant["mount"]].translation.tolist())
                x, y, phi = plant["pose"]
                q = plant["q"]
                qs.append(q.tolist())
                current.append(State.trusted(x, y, phi, q))
            # 2. the object where the springs balance, and the forces
            pose_hat = springs.equilibrium(points)
            forces = springs.forces(points, pose_hat)
            if psi_prev is not None:  # unwrap the heading
                psi = psi_prev + math.remainder(pose_hat[3] - psi_prev, 2.0 * math.pi)
                pose_hat = (pose_hat[0], pose_hat[1], pose_hat[2], psi)
            psi_prev = pose_hat[3]
            # 3. the coordinator's commands
            scale = coordinator.time_scale
            tau = coordinator.tau
            commands = coordinator.step(t, current, qs, points, mounts, pose_hat)
            ref = coordinator.object_reference
            desired = coordinator.desired_points()
            obj_rows.append((t, *pose_hat, ref.x, ref.y, ref.z, ref.psi, tau, scale))
            force_rows.append(forces)
            stretch_rows.append(springs.stretch(forces, pose_hat))
            use_rows.append(coordinator.uses)
            deviation.append(grasp_distance_deviation(np.array(points), offsets))
            # 4. the plants
            last = end_step is not None and k >= end_step
            for plant, command, p, d, diag in zip(
                plants, commands, points, desired, coordinator.diagnostics, strict=True
            ):
                v, w, qdot = command.v, command.w, command.qdot
                r, b = plant["r"], plant["b"]
                right, left = (v + b * w) / r, (v - b * w) / r
                saturated = False
                if saturate_wheels:
                    ratio = max(abs(right), abs(left)) / plant["max"]
                    if ratio > 1.0 + 1e-9:  # the coordinators saturate to 1 already
                        v, w, right, left = v / ratio, w / ratio, right / ratio, left / ratio
                        saturated = True
                x, y, phi = plant["pose"]
                angles = plant["angles"]
                plant["rows"].append(
                    (x, y, phi, v, w, right, left, angles[0], angles[1], saturated)
                )
                plant["qs"].append(plant["q"])
                plant["rates"].append(qdot)
                plant["ee"].append(p)
                plant["ee_d"].append(d)
                plant["diag"].append(diag)
                if last:
                    continue
                velocity = plant["velocity"]
                ds, dphi = v * dt, w * dt
                velocity[0] = ds
                velocity[2] = dphi
                velocity[3:] = qdot
                velocity[3:] *= dt
                config = integrate(plant["model"], plant["config"], velocity)
                x, y = arc_step(x, y, phi, ds, dphi)
                config[0] = x
                config[1] = y
                plant["config"] = config
                plant["pose"] = [x, y, phi + dphi]
                q = config[4:] if plant["simple"] else plant["robot"].state(config).q.copy()
                q.flags.writeable = False
                plant["q"] = q
                angles[0] += left * dt
                angles[1] += right * dt
                if not math.isfinite(x + y + phi + float(velocity @ velocity)):
                    raise InvalidState("state", f"became non-finite: pose ({x}, {y}, {phi})")
            if progress is not None and k % stride == 0:
                progress(k, max_steps)
            if last:
                break
            if end_step is None and coordinator.finished:
                end_step = min(max_steps, k + max(1, round(settle / dt)))
            elif end_step is None and k + 1 >= max_steps:
                end_step = k + 1
            k += 1
    except WmmError as exc:
        log = _finish(team, plants, obj_rows, force_rows, stretch_rows, use_rows, deviation, dt,
                      coordinator, wall_start)  # fmt: skip
        raise TeamSimulationError(f"team run stopped at t = {t:.6g} s: {exc}", log) from exc
    log = _finish(team, plants, obj_rows, force_rows, stretch_rows, use_rows, deviation, dt,
                  coordinator, wall_start)  # fmt: skip
    return log


def _finish(team, plants, obj_rows, force_rows, stretch_rows, use_rows, deviation, dt,
            coordinator, wall_start) -> TeamLog:  # fmt: skip
    """The logs of the samples recorded."""
    m = len(obj_rows)
    n = team.size
    meta = {
        "robots": [r.name for r in team.robots],
        "grasps": team.grasp_names,
        "payload": team.payload.shape,
        "coordinator": type(coordinator).__name__,
        "stiffness_n_per_m": team.springs.stiffness.tolist(),
        "trajectory_duration_s": float(team.trajectory.duration),
        "dt": dt,
    }
    robot_logs = []
    nan = float("nan")
    names = tuple(coordinator.diagnostic_names)
    for plant in plants[:n]:
        robot = plant["robot"]
        count = min(m, len(plant["rows"]))
        rows = np.array(plant["rows"][:count], dtype=float).reshape(count, 10)
        arm = robot.n_arm
        x, y, phi = rows[:, 0].copy(), rows[:, 1].copy(), rows[:, 2].copy()
        blank = np.full(count, nan)
        q = np.array(plant["qs"][:count], dtype=float).reshape(count, arm)
        robot_logs.append(
            Log(
                t=np.arange(count) * dt,
                x=x,
                y=y,
                phi=phi,
                q=q,
                est=rows[:, 0:3].copy(),
                x_d=blank.copy(),
                y_d=blank.copy(),
                phi_d=blank.copy(),
                v_d=blank.copy(),
                w_d=blank.copy(),
                q_d=np.full((count, arm), nan),
                v=rows[:, 3].copy(),
                w=rows[:, 4].copy(),
                qdot=np.array(plant["rates"][:count], dtype=float).reshape(count, arm),
                wheel_right=rows[:, 5].copy(),
                wheel_left=rows[:, 6].copy(),
                wheel_angles=rows[:, 7:9].copy(),
                x_e=blank.copy(),
                y_e=blank.copy(),
                phi_e=blank.copy(),
                theta_e=np.full((count, arm), nan),
                ee=np.array(plant["ee"][:count], dtype=float).reshape(count, 3),
                ee_d=np.array(plant["ee_d"][:count], dtype=float).reshape(count, 3),
                diagnostics=np.array(plant["diag"][:count], dtype=float).reshape(count, len(names)),
                diagnostic_names=names,
                lateral_residual=lateral_velocities(x, y, phi, dt),
                saturated=rows[:, 9].astype(bool),
                meta={**meta, "robot": robot.name, "urdf": robot.source},
            )
        )
    rows = np.array(obj_rows, dtype=float).reshape(m, 11)
    uses = np.array(use_rows, dtype=float).reshape(m, n, 2)
    obj = ObjectLog(
        t=rows[:, 0].copy(),
        pose=rows[:, 1:5].copy(),
        pose_d=rows[:, 5:9].copy(),
        tau=rows[:, 9].copy(),
        time_scale=rows[:, 10].copy(),
        forces=np.array(force_rows, dtype=float).reshape(m, n, 3),
        stretch=np.array(stretch_rows, dtype=float).reshape(m, n),
        grasp_distance_deviation=np.array(deviation, dtype=float),
        rate_use=uses[:, :, 0].copy(),
        position_use=uses[:, :, 1].copy(),
        meta=meta,
    )
    meta["wall_s"] = time.perf_counter() - wall_start
    return TeamLog(robot_logs, obj, meta)


def team_metrics(log: TeamLog) -> dict:
    """The figures of a team run, keyed as :data:`METRIC_KEYS`.

    ``object_*`` compare the equilibrium pose with the desired one at the virtual time (the
    slowed timing law); ``max_grasp_distance_deviation_m`` is the largest change of a distance
    between two end effectors, ``max_internal_force_n`` the largest grasp spring force,
    ``per_robot_max_ee_error_m`` each robot's largest |ee - desired grasp point|,
    ``lateral_velocity_residual_max`` the largest over every base, ``min_time_scale`` the
    smallest lambda (1: never slowed).
    """
    obj = log.object
    pos = obj.position_error
    return {
        "object_max_pos_error_m": float(pos.max()),
        "object_final_pos_error_m": float(pos[-1]),
        "object_max_heading_error_rad": float(np.abs(obj.heading_error).max()),
        "max_grasp_distance_deviation_m": float(obj.grasp_distance_deviation.max()),
        "max_internal_force_n": float(obj.internal_force.max()),
        "per_robot_max_ee_error_m": [
            float(np.linalg.norm(r.ee - r.ee_d, axis=1).max()) for r in log.robots
        ],
        "lateral_velocity_residual_max": float(
            max(np.abs(r.lateral_residual).max(initial=0.0) for r in log.robots)
        ),
        "min_time_scale": float(obj.time_scale.min()),
        "steps": log.steps,
        "wall_s": float(log.meta.get("wall_s", math.nan)),
    }


def saturation_steps(log: TeamLog) -> list[int]:
    """How many steps the plant saturated each robot's wheels."""
    return [int(r.saturated.sum()) for r in log.robots]
