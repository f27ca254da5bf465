"""Grasp springs: the equilibrium pose against an independent minimisation and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from multi import GraspSprings, InvalidTeam, Payload
from multi.springs import grasp_distance_deviation


def _energy(pose, points, offsets, stiffness):
    x, y, z, psi = pose
    c, s = math.cos(psi), math.sin(psi)
    g = np.column_stack(
        [x + c * offsets[:, 0] - s * offsets[:, 1], y + s * offsets[:, 0] + c * offsets[:, 1],
         z + offsets[:, 2]]
    )  # fmt: skip
    return 0.5 * float((stiffness * ((points - g) ** 2).sum(axis=1)).sum())


def test_rigid_points_give_back_the_pose_and_no_force(rng):
    payload = Payload.plate(0.7, 5)
    springs = GraspSprings(payload.grasp_positions)
    pose = (1.5, -2.0, 0.6, 2.8)
    points = payload.grasp_points(pose)
    found = springs.equilibrium(points.tolist())
    np.testing.assert_allclose(found, pose, atol=1e-12)
    assert np.abs(springs.forces(points.tolist(), found)).max() < 1e-8


@pytest.mark.parametrize("stiffness", [1e4, [1e4, 2e4, 5e3, 1e4]])
def test_equilibrium_minimises_the_spring_energy_and_balances(stiffness, rng):
    payload = Payload.table()
    offsets = payload.grasp_positions
    k = np.broadcast_to(np.asarray(stiffness, dtype=float), (4,))
    springs = GraspSprings(offsets, stiffness)
    points = payload.grasp_points((0.3, 0.2, 0.7, 0.4)) + rng.normal(0, 0.01, (4, 3))
    pose = springs.equilibrium(points.tolist())
    best = minimize(_energy, x0=[0.3, 0.2, 0.7, 0.4], args=(points, offsets, k),
                    method="BFGS", options={"gtol": 1e-12})  # fmt: skip
    np.testing.assert_allclose(pose, best.x, atol=1e-7)
    assert _energy(pose, points, offsets, k) <= best.fun + 1e-12
    forces = np.array(springs.forces(points.tolist(), pose))
    np.testing.assert_allclose(forces.sum(axis=0), 0.0, atol=1e-9)  # no net force
    lever = payload.grasp_points(pose) - np.array(pose[:3])
    moment_z = (lever[:, 0] * forces[:, 1] - lever[:, 1] * forces[:, 0]).sum()
    assert abs(moment_z) < 1e-9  # no net moment about the vertical


@pytest.mark.parametrize("k1,k2", [(1e4, 1e4), (1e4, 3e4)])
def test_two_grasps_pulled_apart_closed_form(k1, k2):
    # A bar of grasp distance d held at d + delta: two springs in series, each carrying
    # k1 k2 / (k1 + k2) delta; spring i stretches by delta k_j / (k1 + k2).
    bar = Payload.bar(1.2)
    d = 1.1
    delta = 0.004
    springs = GraspSprings(bar.grasp_positions, [k1, k2])
    points = [[-0.55 - 0.3, 0.0, 0.5], [0.55 - 0.3 + delta, 0.0, 0.5]]
    pose = springs.equilibrium(points)
    forces = springs.forces(points, pose)
    tension = k1 * k2 / (k1 + k2) * delta
    assert forces[0][0] == pytest.approx(-tension, rel=1e-9)
    assert forces[1][0] == pytest.approx(tension, rel=1e-9)
    assert springs.stretch(forces, pose) == pytest.approx([tension, tension], rel=1e-9)
    # the bar's left grasp sits delta k2 / (k1 + k2) inside the left end effector
    assert pose[0] - 0.55 - points[0][0] == pytest.approx(delta * k2 / (k1 + k2), abs=1e-12)
    assert grasp_distance_deviation(np.array(points), bar.grasp_positions) == pytest.approx(delta)
    assert d == pytest.approx(np.linalg.norm(np.diff(bar.grasp_positions, axis=0)))


def test_squeeze_is_negative():
    bar = Payload.bar(1.2)
    springs = GraspSprings(bar.grasp_positions)
    points = [[-0.549, 0.0, 0.0], [0.549, 0.0, 0.0]]
    pose = springs.equilibrium(points)
    assert springs.stretch(springs.forces(points, pose), pose) == pytest.approx([-10.0, -10.0])


def test_stiffness_validated():
    with pytest.raises(InvalidTeam, match="stiffness"):
        GraspSprings(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], -1.0)
