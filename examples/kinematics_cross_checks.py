"""The kinematics checked against independent computations, with the largest errors printed.

For the paper robot and the spatial test arm (``urdf/spatial_wmm.urdf``): Pinocchio's forward
kinematics against the paper's closed form (eqs. 3-4) and against yourdfpy, the nonholonomic
Jacobian against the corrected eq. (5) and against central differences stepped on the manifold
with ``pin.integrate``, the inverse posture map against the base poses of Tables 1 and 2, and
odometry from encoder ticks against an exact arc.

Usage: ``python examples/kinematics_cross_checks.py [--samples N]``
(``--no-viz`` and ``--duration`` are accepted and ignored, for the examples' smoke test).
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pinocchio as pin
import yourdfpy

from wmm_pin import WMM, Command, DiffDriveBase, Odometry, State, WheelEncoder, urdf_path
from wmm_pin.kinematics import base_pose_for, body_velocity, ee_jacobian, ee_pose, ee_position

D, L1, L2 = 0.25, 0.20, 0.40  # the paper's section 4


def random_state(robot: WMM, rng: np.random.Generator) -> State:
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    return State(*rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi), rng.uniform(lo, hi))


def paper_closed_form(s: State) -> tuple[np.ndarray, np.ndarray]:
    t1, t2 = s.q
    a1, a12 = s.phi + t1, s.phi + t1 + t2
    ee = np.array(
        [
            s.x + D * math.cos(s.phi) + L1 * math.cos(a1) + L2 * math.cos(a12),
            s.y + D * math.sin(s.phi) + L1 * math.sin(a1) + L2 * math.sin(a12),
        ]
    )
    arm1 = (-L1 * math.sin(a1) - L2 * math.sin(a12), L1 * math.cos(a1) + L2 * math.cos(a12))
    jac = np.array(
        [
            [math.cos(s.phi), -D * math.sin(s.phi) + arm1[0], arm1[0], -L2 * math.sin(a12)],
            [math.sin(s.phi), D * math.cos(s.phi) + arm1[1], arm1[1], L2 * math.cos(a12)],
        ]
    )
    return ee, jac


def fd_jacobian(robot: WMM, s: State, eps: float = 1e-6) -> np.ndarray:
    config = robot.configuration(s)
    columns = []
    for i in range(robot.n_inputs):
        u = np.eye(robot.n_inputs)[i]
        vel = body_velocity(robot, Command(u[0], u[1], u[2:]))
        plus = ee_pose(robot, robot.state(pin.integrate(robot.model, config, eps * vel)))
        minus = ee_pose(robot, robot.state(pin.integrate(robot.model, config, -eps * vel)))
        linear = (plus[:3, 3] - minus[:3, 3]) / (2 * eps)
        angular = pin.log3(plus[:3, :3] @ minus[:3, :3].T) / (2 * eps)
        columns.append(np.concatenate([linear, angular]))
    return np.array(columns).T


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000, help="random states per check")
    parser.add_argument("--no-viz", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--duration", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    rng = np.random.default_rng(1)

    # 1. The paper robot against eqs. (3)-(5).
    paper = WMM.paper()
    fk = jac = 0.0
    for _ in range(args.samples):
        s = random_state(paper, rng)
        ee, j = paper_closed_form(s)
        fk = max(fk, float(np.abs(ee_position(paper, s)[:2] - ee).max()))
        jac = max(jac, float(np.abs(ee_jacobian(paper, s)[:2] - j).max()))
    print(f"paper robot, FK vs eqs. (3)-(4), {args.samples} states: max error {fk:.2e} m")
    print(f"paper robot, Jacobian vs corrected eq. (5):       max error {jac:.2e}")

    # 2. Both robots against finite differences on the manifold and against yourdfpy.
    spatial = WMM.from_urdf(urdf_path("spatial_wmm"), "tool")
    for name, robot in (("paper robot", paper), ("spatial arm", spatial)):
        fd = yd = 0.0
        urdf = yourdfpy.URDF.load(robot.source, load_meshes=False)
        for _ in range(max(1, args.samples // 10)):
            s = random_state(robot, rng)
            fd = max(fd, float(np.abs(ee_jacobian(robot, s) - fd_jacobian(robot, s)).max()))
            urdf.update_cfg(dict(zip(robot.arm_joints, s.q, strict=True)))
            c, si = math.cos(s.phi), math.sin(s.phi)
            base = np.array([[c, -si, 0, s.x], [si, c, 0, s.y], [0, 0, 1, 0], [0, 0, 0, 1]])
            ee_urdf = base @ urdf.get_transform(robot.ee_frame, urdf.base_link)
            yd = max(yd, float(np.abs(ee_urdf - ee_pose(robot, s)).max()))
        print(f"{name}, Jacobian vs finite differences (pin.integrate): max error {fd:.2e}")
        print(f"{name}, FK vs yourdfpy:                               max error {yd:.2e}")

    # 3. The inverse posture map against the base poses of Tables 1 and 2 (EQUATIONS.md).
    tables = [
        ((0.0, 0.0), 0.0, (math.pi / 4, math.pi / 4), (-0.391421, -0.541421)),
        ((4.0, 2.0), -math.pi / 4, (-math.pi / 4, -math.pi / 8), (3.976297, 2.746329)),
        ((0.0, 0.0), 0.0, (math.pi / 8, -math.pi / 4), (-0.804328, 0.076537)),
        ((3.0, 3.0), 0.0, (math.pi / 4, -math.pi / 8), (2.239027, 2.705505)),
    ]
    worst = max(
        max(abs(b.x - base[0]), abs(b.y - base[1]))
        for ee, phi, q, base in tables
        for b in [base_pose_for(paper, ee, phi, q)]
    )
    print(f"inverse posture vs Tables 1-2 (6 decimals given): max error {worst:.2e} m")

    # 4. Odometry from 4096-tick encoders against the exact arc (v = 0.3 m/s, w = 0.4 rad/s).
    base = DiffDriveBase(0.04, 0.04)
    encoder = WheelEncoder(4096)
    odo = Odometry(base, encoder)
    right, left = base.wheel_speeds(0.3, 0.4)
    err = 0.0
    for k in range(1, 1001):
        t = 0.01 * k
        x, y, _ = odo.update(encoder.count(right * t), encoder.count(left * t))
        ex, ey = 0.75 * math.sin(0.4 * t), 0.75 * (1 - math.cos(0.4 * t))
        err = max(err, math.hypot(x - ex, y - ey))
    bound = 2 * odo.distance_bound() + 3.0 * odo.heading_bound()
    print(f"odometry (4096 ticks) vs exact 3 m arc: max error {err:.2e} m (bound {bound:.2e} m)")


if __name__ == "__main__":
    main()
