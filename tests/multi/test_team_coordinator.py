"""Coordinators: the centralised QP's rows against kinematics, its solver, the limit uses."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from multi import (
    CentralisedCoordinator,
    Coordinator,
    DecentralisedCoordinator,
    InvalidTeam,
    ObjectTrajectory,
    Payload,
    SCurvePath,
    SlowingLaw,
    Team,
)
from multi.coordination import grasp_motion
from wmm_pin import WMM
from wmm_pin.errors import NoSolutionFound
from wmm_pin.kinematics import ee_jacobian, ee_position, mount_position


@pytest.fixture(scope="module")
def team():
    robots = [WMM.mount(arm, max_wheel_speed=4.8) for arm in ("panda", "ur5", "compact_arm")]
    heights = [ee_position(r, r.ready_state())[2] for r in robots]
    path = ObjectTrajectory(SCurvePath(5.0, 0.6), height=float(np.median(heights)))
    return Team(robots, Payload.plate(0.6, 3), path)


def _points(team, states):
    return [ee_position(r, s).tolist() for r, s in zip(team.robots, states, strict=True)]


def _moved(team, rng):
    return [
        s.replace(x=s.x + rng.normal(0, 0.01), phi=s.phi + rng.normal(0, 0.05),
                  q=s.q + rng.normal(0, 0.05, s.q.shape))
        for s in team.start
    ]  # fmt: skip


def test_centralised_rows_are_the_jacobians_and_the_rigid_grasp_map(team, rng):
    coordinator = CentralisedCoordinator(team)
    assert isinstance(coordinator, Coordinator)
    coordinator.reset(list(team.start))
    states = _moved(team, rng)
    commands = coordinator.step(0.0, states)
    # the coordinator's estimate is the rigid fit of the end effectors it measured itself
    pose = team.springs.equilibrium(_points(team, states))
    np.testing.assert_allclose(coordinator.pose_hat, pose, atol=1e-12)
    problem = coordinator.problem
    n, starts = team.size, coordinator._starts
    xi_col = coordinator._xi
    for i, (robot, state) in enumerate(zip(team.robots, states, strict=True)):
        block = problem.A[3 * i : 3 * i + 3, starts[i] : starts[i + 1]]
        np.testing.assert_allclose(block, ee_jacobian(robot, state, position_only=True), atol=1e-12)
        # -G_i xi is minus the velocity of the grasp point of the rigid object moving with xi
        xi = np.array([0.3, -0.2, 0.05, 0.4])
        h = 1e-6
        ahead = team.grasp_points(np.array(pose) + h * xi)[i]
        behind = team.grasp_points(np.array(pose) - h * xi)[i]
        rate = (ahead - behind) / (2 * h)
        np.testing.assert_allclose(-problem.A[3 * i : 3 * i + 3, xi_col : xi_col + 4] @ xi, rate,
                                   atol=1e-7)  # fmt: skip
        # equalities l = u: the rigid-grasp constraint, softened by the slack only
        np.testing.assert_array_equal(
            problem.lower[3 * i : 3 * i + 3], problem.upper[3 * i : 3 * i + 3]
        )
        # J_i u_i is the end effector's velocity under the command: central differences on the
        # manifold (pin.integrate of the planar base and the arm)
        u = np.concatenate([[commands[i].v, commands[i].w], commands[i].qdot])
        velocity = np.concatenate([[u[0], 0.0, u[1]], u[2:]])
        config = robot.configuration(state)
        ends = []
        for sign in (1.0, -1.0):
            moved = pin.integrate(robot.model, config, sign * h * velocity)
            ends.append(ee_position(robot, robot.state(moved)))
        np.testing.assert_allclose(block @ u, (ends[0] - ends[1]) / (2 * h), atol=1e-6)
    assert problem.A.shape == (3 * n + problem.P.shape[0] + 2 * n, problem.P.shape[0])


def test_centralised_keeps_one_solver_and_raises_no_solution_found(team):
    coordinator = CentralisedCoordinator(team)
    states = list(team.start)
    coordinator.reset(states)
    solver = coordinator._solver
    for k in range(3):
        coordinator.step(k * 0.01, states)
    assert coordinator._solver is solver
    stubborn = CentralisedCoordinator(team, osqp_settings={"max_iter": 1, "check_termination": 1})
    stubborn.reset(states)
    moved = [s.replace(x=s.x + 0.05) for s in states]
    with pytest.raises(NoSolutionFound, match="osqp status"):
        stubborn.step(0.0, moved)


def test_decentralised_references_are_one_rigid_body(team, rng):
    coordinator = DecentralisedCoordinator(team, consistency=0.6, consistency_residual=0.5)
    assert isinstance(coordinator, Coordinator)
    coordinator.reset(list(team.start))
    states = _moved(team, rng)
    commands = coordinator.step(0.0, states)
    points = _points(team, states)
    pose = team.springs.equilibrium(points)
    assert len(commands) == team.size
    # beta from the fit's residual: the largest distance of an end effector from its grasp on
    # the fitted object
    residual = np.linalg.norm(np.array(points) - team.grasp_points(pose), axis=1).max()
    beta = 0.6 * min(1.0, residual / 0.5)
    assert 0.0 < beta < 0.6
    assert coordinator.beta == pytest.approx(beta, rel=1e-12)
    ref = coordinator.object_reference
    blend = [r + beta * (p - r) for r, p in zip(ref.pose[:3], pose[:3], strict=True)]
    blend.append(ref.psi + beta * math.remainder(pose[3] - ref.psi, 2 * math.pi))
    for i, tracker in enumerate(coordinator.trackers):
        # the tracker's error is its end effector minus the grasp of the commanded pose
        expected = np.array(points[i]) - np.array(
            grasp_motion(team.offsets[i].tolist(), ref, blend)[0]
        )
        np.testing.assert_allclose(tracker.problem.error[:3], expected, atol=1e-12)


def test_limit_uses_match_the_wheel_and_joint_ratios(team, rng):
    coordinator = DecentralisedCoordinator(team)
    coordinator.reset(list(team.start))
    states = _moved(team, rng)
    commands = coordinator.step(0.0, states)
    for robot, command, state, (rate, position) in zip(
        team.robots, commands, states, coordinator.signals.uses, strict=True
    ):
        wheel = robot.base.wheel_speed_ratio(command.v, command.w)
        joint = float(np.max(np.abs(command.qdot) / robot.qdot_max))
        assert rate == pytest.approx(max(wheel, joint), rel=1e-12)
        # position use: the larger of the worst joint's |q - mid| / half-range and the reach
        half = 0.5 * (robot.q_upper - robot.q_lower)
        joints = float(np.max(np.abs(state.q - robot.q_mid) / half))
        reach = np.linalg.norm(ee_position(robot, state) - mount_position(robot, state))
        from wmm_pin.kinematics import arm_reach

        assert position == pytest.approx(max(joints, reach / arm_reach(robot)[1]), rel=1e-12)
        assert 0.0 < position < 1.0


def test_slowing_law_is_validated():
    with pytest.raises(InvalidTeam, match="slowing.target"):
        SlowingLaw(target=1.5)
    with pytest.raises(InvalidTeam, match="slowing.lag"):
        SlowingLaw(lag=0.0)


def test_slowing_law_allows_what_the_most_constrained_robot_can_follow():
    law = SlowingLaw(target=0.8, position_start=0.92, floor=0.05)
    assert law.allowed(1.0, [(0.4, 0.5), (0.5, 0.5)]) == 1.0  # room everywhere
    # rate uses scale with the time scale: a robot at its wheel limit at lambda = 0.9 allows
    # 0.9 * 0.8 / 1.0; the most constrained robot sets the team's pace
    assert law.allowed(0.9, [(0.4, 0.5), (1.0, 0.5), (0.85, 0.5)]) == pytest.approx(0.72)
    # position uses (joint position, reach) bring it down linearly from 0.92 to the floor at 1
    assert law.allowed(1.0, [(0.1, 0.96)]) == pytest.approx(1.0 - 0.95 * 0.5)
    assert law.allowed(1.0, [(0.1, 1.2)]) == 0.05
    # lambda follows with a lag, rate-limited, and not at all when disabled
    assert law.follow(1.0, 0.5, 0.01) == pytest.approx(1.0 - 2.0 * 0.01)
    assert law.follow(0.5, 1.0, 0.01) == pytest.approx(0.5 + 0.3 * 0.01)
    assert SlowingLaw(enabled=False).follow(1.0, 0.1, 0.01) == 1.0
