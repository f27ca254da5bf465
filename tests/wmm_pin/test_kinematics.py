"""Kinematics against the paper's closed form, finite differences on the manifold, and yourdfpy."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from tests.conftest import PAPER_D, PAPER_L1, PAPER_L2, random_state
from wmm_pin import Command, State
from wmm_pin.kinematics import (
    arm_reach,
    base_pose_for,
    body_velocity,
    ee_jacobian,
    ee_pose,
    ee_position,
    integrate,
    lateral_velocity,
    mount_position,
    reachable,
)


def paper_ee_xy(x, y, phi, t1, t2):
    """Eqs. (3)-(4) of the paper."""
    xm, ym = x + PAPER_D * math.cos(phi), y + PAPER_D * math.sin(phi)
    return (
        xm + PAPER_L1 * math.cos(phi + t1) + PAPER_L2 * math.cos(phi + t1 + t2),
        ym + PAPER_L1 * math.sin(phi + t1) + PAPER_L2 * math.sin(phi + t1 + t2),
    )


def paper_jacobian(phi, t1, t2):
    """The corrected eq. (5): columns (v, w, theta_1', theta_2'), rows (x_E', y_E')."""
    a1, a12 = phi + t1, phi + t1 + t2
    s1, c1, s12, c12 = math.sin(a1), math.cos(a1), math.sin(a12), math.cos(a12)
    arm1 = (-PAPER_L1 * s1 - PAPER_L2 * s12, PAPER_L1 * c1 + PAPER_L2 * c12)
    return np.array(
        [
            [math.cos(phi), -PAPER_D * math.sin(phi) + arm1[0], arm1[0], -PAPER_L2 * s12],
            [math.sin(phi), PAPER_D * math.cos(phi) + arm1[1], arm1[1], PAPER_L2 * c12],
        ]
    )


def test_ee_position_matches_paper_closed_form(paper_robot, rng):
    worst = 0.0
    for _ in range(1000):
        s = random_state(paper_robot, rng)
        expected = paper_ee_xy(s.x, s.y, s.phi, *s.q)
        worst = max(worst, float(np.abs(ee_position(paper_robot, s)[:2] - expected).max()))
    assert worst < 1e-12


def test_jacobian_matches_corrected_eq5(paper_robot, rng):
    worst = 0.0
    for _ in range(200):
        s = random_state(paper_robot, rng)
        jac = ee_jacobian(paper_robot, s)
        worst = max(worst, float(np.abs(jac[:2] - paper_jacobian(s.phi, *s.q)).max()))
        # planar robot: no vertical motion, yaw rate w + theta_1' + theta_2'
        np.testing.assert_allclose(jac[2:5], 0.0, atol=1e-14)
        np.testing.assert_allclose(jac[5], [0.0, 1.0, 1.0, 1.0], atol=1e-14)
    assert worst < 1e-12


def test_paper_print_of_eq5_is_wrong(paper_robot):
    """The printed -L2 in y_E' disagrees with the model: the corrected +L2 is the right one."""
    s = State(0.1, -0.2, 0.3, [0.4, 0.5])
    jac = ee_jacobian(paper_robot, s)
    a12 = s.phi + s.q[0] + s.q[1]
    assert jac[1, 3] == pytest.approx(PAPER_L2 * math.cos(a12), abs=1e-12)
    assert jac[1, 3] != pytest.approx(-PAPER_L2 * math.cos(a12), abs=1e-3)


def _fd_jacobian(robot, state, eps=1e-6):
    """Central differences, stepping each input along the manifold with pin.integrate."""
    config = robot.configuration(state)
    columns = []
    for i in range(robot.n_inputs):
        u = np.zeros(robot.n_inputs)
        u[i] = 1.0
        vel = body_velocity(robot, Command(u[0], u[1], u[2:]))
        poses = []
        for sign in (+1.0, -1.0):
            moved = robot.state(pin.integrate(robot.model, config, sign * eps * vel))
            poses.append(ee_pose(robot, moved))
        (plus, minus) = poses
        linear = (plus[:3, 3] - minus[:3, 3]) / (2 * eps)
        angular = pin.log3(plus[:3, :3] @ minus[:3, :3].T) / (2 * eps)
        columns.append(np.concatenate([linear, angular]))
    return np.array(columns).T


def test_jacobian_matches_finite_differences_on_the_manifold(any_robot, rng):
    worst = 0.0
    for _ in range(50):
        s = random_state(any_robot, rng)
        worst = max(
            worst, float(np.abs(ee_jacobian(any_robot, s) - _fd_jacobian(any_robot, s)).max())
        )
    assert worst < 1e-7
    s = random_state(any_robot, rng)
    np.testing.assert_array_equal(
        ee_jacobian(any_robot, s, position_only=True), ee_jacobian(any_robot, s)[:3]
    )


def test_spatial_arm_is_not_planar(spatial_robot, rng):
    jac = ee_jacobian(spatial_robot, random_state(spatial_robot, rng))
    assert np.abs(jac[2]).max() > 0.05  # the end effector moves vertically
    assert jac.shape == (6, 2 + 4)


def test_nonholonomic_residuals_vanish_along_integrated_trajectories(any_robot, rng):
    """Eqs. (7) at the axle and (8) at the mount point, by central differences of the samples."""
    dt, n = 1e-4, 400
    state = random_state(any_robot, rng)
    states = [state]
    step_residual = 0.0
    for k in range(n):
        if k % 50 == 0:
            cmd = Command(
                rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-1, 1, any_robot.n_arm)
            )
        new = integrate(any_robot, states[-1], cmd, dt)
        step_residual = max(step_residual, abs(lateral_velocity(states[-1], new, dt)))
        states.append(new)
    assert step_residual < 1e-10
    xs = np.array([s.x for s in states])
    ys = np.array([s.y for s in states])
    phis = np.array([s.phi for s in states])
    mounts = np.array([mount_position(any_robot, s) for s in states])
    d = float(np.hypot(*(mounts[0, :2] - [xs[0], ys[0]])))
    worst7 = worst8 = 0.0
    for k in range(1, n):
        if k % 50 == 0:  # the command changes at a sample: derivatives jump there
            continue
        xd, yd = (xs[k + 1] - xs[k - 1]) / (2 * dt), (ys[k + 1] - ys[k - 1]) / (2 * dt)
        phid = (phis[k + 1] - phis[k - 1]) / (2 * dt)
        xmd, ymd = (mounts[k + 1, :2] - mounts[k - 1, :2]) / (2 * dt)
        s, c = math.sin(phis[k]), math.cos(phis[k])
        worst7 = max(worst7, abs(xd * s - yd * c))
        worst8 = max(worst8, abs(xmd * s - ymd * c + d * phid))
    assert worst7 < 1e-6
    assert worst8 < 1e-6


def test_integrate_holds_the_arc_of_constant_twist(paper_robot):
    s = State(1.0, 2.0, 0.5, [0.1, 0.2])
    v, w, dt = 0.4, 0.8, 0.5
    new = integrate(paper_robot, s, Command(v, w, [0.3, -0.2]), dt)
    radius = v / w
    assert new.x == pytest.approx(
        1.0 + radius * (math.sin(0.5 + w * dt) - math.sin(0.5)), abs=1e-14
    )
    assert new.y == pytest.approx(
        2.0 - radius * (math.cos(0.5 + w * dt) - math.cos(0.5)), abs=1e-14
    )
    assert new.phi == pytest.approx(0.5 + w * dt, abs=1e-15)
    np.testing.assert_allclose(new.q, [0.1 + 0.15, 0.2 - 0.1], atol=1e-15)


@pytest.mark.parametrize("fixture", ["paper_robot", "spatial_robot"])
def test_yourdfpy_forward_kinematics_agrees(fixture, request, rng):
    robot = request.getfixturevalue(fixture)
    urdf = yourdfpy.URDF.load(robot.source, load_meshes=False, build_scene_graph=True)
    worst = 0.0
    for _ in range(100):
        s = random_state(robot, rng)
        urdf.update_cfg(dict(zip(robot.arm_joints, s.q, strict=True)))
        ee_in_base = urdf.get_transform(robot.ee_frame, urdf.base_link)
        c, si = math.cos(s.phi), math.sin(s.phi)
        base_to_world = np.array([[c, -si, 0, s.x], [si, c, 0, s.y], [0, 0, 1, 0], [0, 0, 0, 1]])
        worst = max(worst, float(np.abs(base_to_world @ ee_in_base - ee_pose(robot, s)).max()))
    assert worst < 1e-12


# Base poses of Tables 1 and 2, as given in EQUATIONS.md (inverse posture map).
TABLE_BASES = [
    ((0.0, 0.0), 0.0, (math.pi / 4, math.pi / 4), (-0.391421, -0.541421)),
    ((4.0, 2.0), -math.pi / 4, (-math.pi / 4, -math.pi / 8), (3.976297, 2.746329)),
    ((0.0, 0.0), 0.0, (math.pi / 8, -math.pi / 4), (-0.804328, 0.076537)),
    ((3.0, 3.0), 0.0, (math.pi / 4, -math.pi / 8), (2.239027, 2.705505)),
]


@pytest.mark.parametrize(("ee", "phi", "q", "base"), TABLE_BASES)
def test_base_pose_for_reproduces_tables(paper_robot, ee, phi, q, base):
    state = base_pose_for(paper_robot, ee, phi, q)
    assert (state.x, state.y) == pytest.approx(base, abs=1e-6)
    np.testing.assert_allclose(ee_position(paper_robot, state)[:2], ee, atol=1e-12)


def test_base_pose_for_is_the_inverse_of_forward_kinematics(any_robot, rng):
    for _ in range(50):
        s = random_state(any_robot, rng)
        target = ee_position(any_robot, s)
        back = base_pose_for(any_robot, target, s.phi, s.q)
        assert (back.x, back.y) == pytest.approx((s.x, s.y), abs=1e-12)


def test_base_pose_for_rejects_a_height_the_arm_does_not_have(paper_robot):
    from wmm_pin import UnreachableTarget

    with pytest.raises(UnreachableTarget, match="height"):
        base_pose_for(paper_robot, [1.0, 1.0, 0.5], 0.0, [0.0, 0.0])


def test_reach_of_the_paper_arm(paper_robot):
    inner, outer = arm_reach(paper_robot)
    assert inner == pytest.approx(abs(PAPER_L1 - PAPER_L2), abs=1e-12)
    assert outer == pytest.approx(PAPER_L1 + PAPER_L2, abs=1e-12)
    s = State(1.0, -1.0, 0.7, [0.0, 0.0])
    mount = np.array([1.0 + PAPER_D * math.cos(0.7), -1.0 + PAPER_D * math.sin(0.7)])
    np.testing.assert_allclose(mount_position(paper_robot, s)[:2], mount, atol=1e-14)
    for radius, expected in [(0.1, False), (0.21, True), (0.5, True), (0.59, True), (0.61, False)]:
        target = mount + radius * np.array([math.cos(2.0), math.sin(2.0)])
        assert reachable(paper_robot, s, target) is expected, radius


def test_reachable_agrees_with_sampled_configurations(paper_robot, rng):
    """Every point the arm reaches with some joints is reachable (ineq. 6 is a true bound)."""
    for _ in range(200):
        s = random_state(paper_robot, rng)
        assert reachable(paper_robot, s, ee_position(paper_robot, s)[:2])
