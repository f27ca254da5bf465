"""Describing a robot to a person: what ``wmm inspect`` and :meth:`WMM.summary` print.

:func:`inspect_urdf` answers for any well-formed URDF, usable as a WMM or not: its tree, the
wheel and end-effector candidates, what :func:`~wmm_pin.detection.detect` read off it with
where each value came from, and what is missing with the option (flag, ``[robot]`` key) that
supplies it. Only a malformed file raises.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from wmm_pin.detection import Detection, Finding, Missing, RobotOptions, detect
from wmm_pin.errors import WmmError
from wmm_pin.models import planar_model
from wmm_pin.physics import support
from wmm_pin.robot import WMM
from wmm_pin.urdf_io import JointInfo, URDFInfo, read_urdf
from wmm_pin.wheels import refuse_wheel_locks

#: End-effector candidates listed by :func:`inspect_urdf`.
MAX_EE_CANDIDATES = 8


def describe(robot: WMM) -> str:
    """A human-readable description: base parameters, wheels, end effector, arm joints."""
    b = robot.base
    left = [w.joint for w in robot.wheels if w.side == "left"]
    right = [w.joint for w in robot.wheels if w.side == "right"]
    lines = [
        f"robot       {robot.name}  ({robot.source})",
        f"model       nq={robot.model.nq} nv={robot.model.nv} (planar root + {robot.n_arm} arm "
        f"joints), {len(robot.frame_names)} frames",
        f"base        wheel radius {b.wheel_radius:g} m, half track {b.half_track:g} m, "
        f"max wheel speed {b.max_wheel_speed:g} rad/s "
        f"({b.max_wheel_speed * b.wheel_radius:g} m/s)",
        f"wheels      left {', '.join(left)}; right {', '.join(right)}",
        f"end effector {robot.ee_frame}",
        "arm joints",
    ]
    width = max([20, *(len(n) for n in robot.arm_joints)])
    for name, lo, hi, vmax in zip(
        robot.arm_joints, robot.q_lower, robot.q_upper, robot.qdot_max, strict=True
    ):
        kind = robot.info.joints[name].type
        lines.append(f"  {name:<{width}} {kind:<10} [{lo:g}, {hi:g}]  |qdot| <= {vmax:g}")
    if robot.locked:
        lines.append("locked      " + ", ".join(f"{k}={v:g}" for k, v in robot.locked.items()))
    lines.append(f"physics     {support.support_of(robot).describe()}")
    return "\n".join(lines)


def inspect_urdf(path: str | Path, **options: Any) -> str:
    """Everything ``wmm inspect`` prints about a URDF file (see the module docstring).

    Args:
        path: The ``.urdf`` file.
        **options: Those of :meth:`WMM.from_urdf` (``ee_frame``, ``wheel_radius``, ...).

    Raises:
        URDFNotFound: ``path`` does not exist.
        InvalidURDF: The file is malformed (not XML, not a tree, refused by Pinocchio).
        FrameNotFound: A frame or joint named in ``options`` that the URDF does not have.
        InvalidParameter: An option out of its domain.
    """
    info = read_urdf(path)
    found = detect(info, planar_model(info.xml, info.source), RobotOptions(**options))
    lines = [f"robot       {info.name}  ({info.source})", *tree_lines(info), ""]
    lines += candidate_lines(found)
    lines += ["", "read off the URDF (value: where it came from)", *finding_lines(found)]
    for warning in found.warnings:
        lines.append(f"warning     {warning}")
    lines.append("")
    missing = list(found.missing)
    if not missing:
        try:
            robot = WMM(info, **options)
            refuse_wheel_locks(robot.wheels, options.get("locked"), "locked")
        except WmmError as exc:  # what detection could not foresee (Pinocchio's reduction)
            missing.append(Missing(None, exc))
        else:
            lines += [describe(robot), "", "status      usable: WMM.from_urdf, wmm track --robot"]
            return "\n".join(lines)
    lines.append("missing     (the first is what loading it raises)")
    for item in missing:
        lines.append(f"  {item.option or '(no option)'}: {item.error}")
    lines.append("status      not yet a usable WMM: give the options above")
    return "\n".join(lines)


def tree_lines(info: URDFInfo) -> list[str]:
    """The kinematic tree, one joint a line below its parent link, with type, axis, limits."""
    counts: dict[str, int] = {}
    for joint in info.joints.values():
        counts[joint.type] = counts.get(joint.type, 0) + 1
    kinds = ", ".join(f"{n} {t}" for t, n in sorted(counts.items()))
    lines = [f"tree        {len(info.links)} links, {len(info.joints)} joints ({kinds})"]
    lines.append(f"  {info.root}")
    stack: list[tuple[JointInfo, int]] = [(j, 2) for j in reversed(info.children(info.root))]
    while stack:
        joint, depth = stack.pop()
        lines.append("  " * depth + joint_line(joint))
        stack.extend((j, depth + 1) for j in reversed(info.children(joint.child)))
    return lines


def joint_line(joint: JointInfo) -> str:
    """``name (type) -> child``, then axis, range, velocity limit and mimic when they apply."""
    text = f"{joint.name} ({joint.type}) -> {joint.child}"
    if not joint.movable:
        return text
    text += "  axis (" + " ".join(f"{a:.3g}" for a in joint.axis) + ")"
    if math.isfinite(joint.lower) or math.isfinite(joint.upper):
        text += f"  [{joint.lower:.4g}, {joint.upper:.4g}]"
    text += f"  |v| <= {joint.velocity:.4g}" if math.isfinite(joint.velocity) else "  no |v| limit"
    if joint.mimic:
        text += f"  mimics {joint.mimic}"
    return text


def candidate_lines(found: Detection) -> list[str]:
    """The wheel joints the rule finds and the leaf links ranked as end effectors.

    Leaves fixed to the base (no movable joint above) are listed only when there are no others.
    """
    wheels = ", ".join(found.wheel_candidates) or "none"
    lines = [f"wheel joint candidates (continuous, named 'wheel', not 'caster'): {wheels}"]
    below_joints = [(leaf, n) for leaf, n in found.ee_candidates if n > 0]
    candidates = below_joints or list(found.ee_candidates)
    ranked = candidates[:MAX_EE_CANDIDATES]
    listed = ", ".join(f"{leaf} ({n})" for leaf, n in ranked) or "none"
    more = len(candidates) - len(ranked)
    lines.append(
        "end-effector candidates (leaf links, movable joints above): "
        + listed
        + (f", and {more} more" if more > 0 else "")
    )
    return lines


def finding_lines(found: Detection) -> list[str]:
    """One line per value read off the URDF, with its source."""
    lines = []
    if found.layout is not None:
        layout = found.layout
        sides = "; ".join(
            f"{side} {', '.join(w.joint for w in layout.side(side))}" for side in ("left", "right")
        )
        kind = "skid steer" if layout.skid_steer else "differential drive"
        lines.append(f"  wheels          {sides} ({kind}, axes along y, shared axle lines)")
    entries: list[tuple[str, Finding | None, str]] = [
        ("end effector", found.ee_frame, "{}"),
        ("wheel radius", found.wheel_radius, "{:.6g} m"),
        ("half track", found.half_track, "{:.6g} m"),
        ("wheel speed", found.max_wheel_speed, "{:.6g} rad/s"),
    ]
    for label, finding, form in entries:
        if finding is not None:
            lines.append(f"  {label:<15} {form.format(finding.value)}: {finding.source}")
    if found.max_wheel_speed is not None and found.wheel_radius is not None:
        rim = found.max_wheel_speed.value * found.wheel_radius.value
        lines.append(f"  {'rim speed':<15} {rim:.4g} m/s at that limit")
    if found.base_origin is not None:
        offset = 0.0 - np.asarray(found.base_origin.value)
        where = "(" + ", ".join(f"{v:.6g}" for v in offset) + ") m"
        lines.append(
            f"  {'base frame':<15} the root link's origin lies at {where} in the base frame: "
            f"{found.base_origin.source}"
        )
    if found.ee_frame is not None:
        arm = ", ".join(found.arm_joints) or "none"
        lines.append(f"  {'arm joints':<15} {arm}")
    return lines
