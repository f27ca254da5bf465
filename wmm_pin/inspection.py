"""Describing a robot to a person: what ``wmm inspect`` and :meth:`WMM.summary` print."""

from __future__ import annotations

from wmm_pin.robot import WMM


def describe(robot: WMM) -> str:
    """A human-readable description: base parameters, wheels, end effector, arm joints."""
    b = robot.base
    lines = [
        f"robot       {robot.name}  ({robot.source})",
        f"model       nq={robot.model.nq} nv={robot.model.nv} (planar root + {robot.n_arm} arm "
        f"joints), {len(robot.frame_names)} frames",
        f"base        wheel radius {b.wheel_radius:g} m, half track {b.half_track:g} m, "
        f"max wheel speed {b.max_wheel_speed:g} rad/s "
        f"({b.max_wheel_speed * b.wheel_radius:g} m/s)",
        f"wheels      left {robot.wheels[0].joint}, right {robot.wheels[1].joint}",
        f"end effector {robot.ee_frame}",
        "arm joints",
    ]
    for name, lo, hi, vmax in zip(
        robot.arm_joints, robot.q_lower, robot.q_upper, robot.qdot_max, strict=True
    ):
        kind = robot.info.joints[name].type
        lines.append(f"  {name:<20} {kind:<10} [{lo:g}, {hi:g}]  |qdot| <= {vmax:g}")
    if robot.locked:
        lines.append("locked      " + ", ".join(f"{k}={v:g}" for k, v in robot.locked.items()))
    return "\n".join(lines)
