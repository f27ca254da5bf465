"""The object's S-curve and timing: derivatives against finite differences, rest-to-rest."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multi import InvalidTeam, LinePath2, ObjectTrajectory, SCurvePath
from multi.coordination import grasp_motion


def test_scurve_length_tangent_and_curvature():
    path = SCurvePath(5.0, 0.6, start=(1.0, -2.0), direction=0.3)
    s = np.linspace(0.0, 5.0, 20001)
    points = np.array([path.point(v)[:2] for v in s])
    # arc length of the polyline through the points is the path's length
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).sum() == pytest.approx(5.0, abs=1e-6)
    np.testing.assert_allclose(points[0], (1.0, -2.0), atol=1e-12)
    h = 1e-4
    for v in (0.3, 1.7, 2.5, 4.1):
        x, y, tx, ty, kx, ky = path.point(v)
        ahead, behind = np.array(path.point(v + h)), np.array(path.point(v - h))
        np.testing.assert_allclose((ahead[:2] - behind[:2]) / (2 * h), (tx, ty), atol=1e-7)
        np.testing.assert_allclose((ahead[2:4] - behind[2:4]) / (2 * h), (kx, ky), atol=1e-7)
        assert math.hypot(tx, ty) == pytest.approx(1.0)
    # leaves and arrives along its direction, with zero curvature
    for v in (0.0, 5.0):
        _, _, tx, ty, kx, ky = path.point(v)
        assert math.atan2(ty, tx) == pytest.approx(0.3, abs=1e-12)
        assert abs(kx) + abs(ky) < 1e-12


def test_bad_path_names_the_field():
    with pytest.raises(InvalidTeam, match="path.bend"):
        SCurvePath(5.0, 2.0)
    with pytest.raises(InvalidTeam, match="path.length"):
        LinePath2(-1.0)


@pytest.fixture(scope="module")
def trajectory():
    return ObjectTrajectory(SCurvePath(5.0, 0.6), 0.6, heading=0.2, turn=0.5 * math.pi)


def test_rest_to_rest_with_a_90_degree_turn(trajectory):
    start, end = trajectory.at(0.0, 0.0), trajectory.at(99.0, trajectory.duration)
    assert end.psi - start.psi == pytest.approx(0.5 * math.pi)
    for ref in (start, end):
        assert max(abs(ref.vx), abs(ref.vy), abs(ref.psi_dot)) < 1e-12
        assert max(abs(ref.ax), abs(ref.ay), abs(ref.psi_ddot)) < 1e-9
    assert start.z == end.z == 0.6


@pytest.mark.parametrize("tau", [0.5, 3.0, 9.0, 17.0, 20.5])
def test_velocity_and_acceleration_are_the_time_derivatives(trajectory, tau):
    h = 1e-4
    refs = [trajectory.at(0.0, tau + d) for d in (-h, 0.0, h)]
    pose = np.array([r.pose for r in refs])
    ref = refs[1]
    np.testing.assert_allclose(
        (pose[2] - pose[0]) / (2 * h), (ref.vx, ref.vy, 0.0, ref.psi_dot), atol=1e-7
    )
    rates = np.array([(r.vx, r.vy, r.psi_dot) for r in refs])
    np.testing.assert_allclose(
        (rates[2] - rates[0]) / (2 * h), (ref.ax, ref.ay, ref.psi_ddot), atol=1e-6
    )
    # the grasp of a rigid object: g' and g'' are the derivatives of g too
    offset = [0.5, -0.3, 0.1]
    g = np.array([grasp_motion(offset, r)[0] for r in refs])
    _, g_dot, g_ddot = grasp_motion(offset, ref)
    np.testing.assert_allclose((g[2] - g[0]) / (2 * h), g_dot, atol=1e-7)
    np.testing.assert_allclose((g[2] - 2 * g[1] + g[0]) / h**2, g_ddot, atol=1e-4)


def test_time_scale_slows_the_motion(trajectory):
    # with tau' = lambda, velocities scale by lambda and accelerations by lambda^2 (+ lambda')
    full = trajectory.at(0.0, 4.0)
    slow = trajectory.at(0.0, 4.0, scale=0.5)
    assert slow.pose == full.pose
    assert (slow.vx, slow.vy, slow.psi_dot) == pytest.approx(
        (0.5 * full.vx, 0.5 * full.vy, 0.5 * full.psi_dot)
    )
    # simulate tau' = lambda(t) with lambda falling linearly: d/dt of the velocity is the
    # acceleration the reference reports
    h = 1e-4

    def at(t):
        lam = 1.0 - 0.2 * t
        tau = 4.0 + t - 0.1 * t * t
        return trajectory.at(t, tau, lam, -0.2)

    a, b, mid = at(-h), at(h), at(0.0)
    assert (b.vx - a.vx) / (2 * h) == pytest.approx(mid.ax, abs=1e-6)
    assert (b.psi_dot - a.psi_dot) / (2 * h) == pytest.approx(mid.psi_ddot, abs=1e-6)
