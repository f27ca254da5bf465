"""The task-space QP's parts: the arm's bound rows, the cost, the exact solve, against formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.qp import OSQP_INFINITY, exact_solution
from controllers.task_space_gains import TaskSpaceGains
from controllers.task_space_qp import JointBounds, TaskSpaceCost
from tests.conftest import start_state
from wmm_pin.kinematics import ee_jacobian


def _damper(robot, gains, q):
    """The bounds of the damper and the velocity limits, written out joint by joint."""
    lower, upper = [], []
    for j, value in enumerate(q):
        vmax = robot.qdot_max[j] if math.isfinite(robot.qdot_max[j]) else OSQP_INFINITY
        lo, hi = -vmax, vmax
        if math.isfinite(robot.q_lower[j]) and math.isfinite(robot.q_upper[j]):
            k, m = gains.limit_gain, gains.limit_margin
            lo = min(max(k * (robot.q_lower[j] + m - value), -vmax), vmax)
            hi = max(min(k * (robot.q_upper[j] - m - value), vmax), -vmax)
        lower.append(lo)
        upper.append(max(hi, lo))
    return np.array(lower), np.array(upper)


@pytest.mark.parametrize("name", ["panda", "kinova"])
def test_joint_bounds_follow_the_damper_in_and_out_of_the_limit_bands(mounted_robots, name, rng):
    robot = mounted_robots[name]
    gains = TaskSpaceGains()
    lower, upper = np.zeros(robot.n_arm), np.zeros(robot.n_arm)
    bounds = JointBounds(robot, gains, lower, upper)
    middle = robot.q_mid
    finite = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    near = np.where(finite, robot.q_upper - 0.01, middle)  # inside the upper margin
    past = np.where(finite, robot.q_lower - 0.05, middle)  # beyond the lower limit
    # away from the limits, then near them, away again (the rows are rewritten), random ones
    postures = [middle, near, middle, middle, past, middle]
    low, high = np.where(finite, robot.q_lower, -4.0), np.where(finite, robot.q_upper, 4.0)
    postures += [rng.uniform(low, high) for _ in range(20)]
    for q in postures:
        bounds.update(q)
        expected_lower, expected_upper = _damper(robot, gains, q)
        np.testing.assert_allclose(lower, expected_lower, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(upper, expected_upper, rtol=0.0, atol=1e-12)
    bounds.update(near)  # a joint inside its upper margin is pushed back down
    assert np.all(upper[finite] < 0.0)


@pytest.mark.parametrize(
    ("name", "rotation_weight", "centring_weight"),
    [("panda", 0.0, 0.0), ("panda", 0.5, 0.1), ("kinova", 0.0, 0.1), ("paper", 0.0, 0.0)],
)
def test_cost_is_the_weighted_task_error_plus_the_pulls(
    mounted_robots, name, rotation_weight, centring_weight, rng
):
    robot = mounted_robots[name]
    gains = TaskSpaceGains(rotation_weight=rotation_weight, centring_weight=centring_weight)
    xc = rng.normal(size=6)
    cost = TaskSpaceCost(robot, gains, xc)
    posture = start_state(robot).q + rng.normal(scale=0.3, size=robot.n_arm)
    cost.set_posture(posture)
    state = start_state(robot)
    state = state.replace(q=state.q + rng.normal(scale=0.2, size=robot.n_arm))
    jac = ee_jacobian(robot, state)
    rotate = rotation_weight > 0.0
    cost.update(jac, state.q, rotate)
    # the definition: P = J^T W J + D, q = -J^T W x_c + posture and centring pulls on the arm
    rows = 6 if rotate else 3
    weights = np.diag([1.0, 1.0, 1.0, rotation_weight, rotation_weight, rotation_weight][:rows])
    task = jac[:rows]
    limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    damping = np.full(robot.n_inputs, gains.damping)
    damping[2:] += gains.posture_weight + gains.centring_weight * limited
    difference = state.q - posture
    continuous = [robot.info.joints[j].type == "continuous" for j in robot.arm_joints]
    difference[continuous] = np.angle(np.exp(1j * difference[continuous]))  # the short way
    pulls = gains.posture_weight * gains.posture_gain * difference
    pulls += gains.centring_weight * gains.posture_gain * limited * (state.q - robot.q_mid)
    np.testing.assert_allclose(cost.P, task.T @ weights @ task + np.diag(damping), atol=1e-12)
    expected_q = -task.T @ weights @ xc[:rows]
    expected_q[2:] += pulls
    np.testing.assert_allclose(cost.q, expected_q, atol=1e-12)


def test_exact_solution_checks_bounds_pair_rows_and_dense_rows(rng):
    n = 5
    root = rng.normal(size=(n, n))
    p = root @ root.T + np.eye(n)
    q = rng.normal(size=n)
    x = np.linalg.solve(p, -q)
    base_rows = ((1.0, -2.0), (1.0, 2.0))
    rows = rng.normal(size=(2, n))
    values = np.concatenate([x, [x[0] - 2 * x[1], x[0] + 2 * x[1]], rows @ x])
    lower, upper = values - 0.1, values + 0.1
    np.testing.assert_allclose(exact_solution(p, q, lower, upper, base_rows, rows), x, atol=1e-12)
    for row in range(values.shape[0]):  # each kind of row can bind on either side
        for side in (lower, upper):
            moved = side.copy()
            moved[row] = values[row] + (0.05 if side is lower else -0.05)
            bounds = (moved, upper) if side is lower else (lower, moved)
            assert exact_solution(p, q, *bounds, base_rows, rows) is None
    assert exact_solution(-p, q, lower, upper, base_rows, rows) is None  # not positive definite
