"""Team runs: the issue's figures, each checked against an independent computation of the log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multi import GraspSprings
from multi.springs import grasp_distance_deviation
from multi.team_log import METRIC_KEYS
from wmm_pin.kinematics import ee_position, lateral_velocities
from wmm_pin.metrics import settling_time
from wmm_pin.state import State

MODES = ("decentralised", "centralised")
#: The internal-force bound of the issue at the default stiffness 1e4 N/m [N].
FORCE_BOUND = 20.0
#: The default team wheel limit on the shipped mobile base (0.48 m/s at the rim of its 0.1 m
#: wheels), and one robot's halved.
NOMINAL = 4.8
HALVED = [NOMINAL, NOMINAL, NOMINAL / 2]


def _check_log_consistency(team, log):
    """Recompute the logged object signals from the robots' logged states alone."""
    obj = log.object
    springs = GraspSprings(team.offsets, team.springs.stiffness)
    for k in np.linspace(0, log.steps, 7).astype(int):
        ends = np.array(
            [ee_position(r, State(rl.x[k], rl.y[k], rl.phi[k], rl.q[k]))
             for r, rl in zip(team.robots, log.robots, strict=True)]
        )  # fmt: skip
        np.testing.assert_allclose(ends, [rl.ee[k] for rl in log.robots], atol=1e-12)
        pose = springs.equilibrium(ends.tolist())
        assert math.remainder(pose[3] - obj.pose[k, 3], 2 * math.pi) == pytest.approx(0, abs=1e-9)
        np.testing.assert_allclose(pose[:3], obj.pose[k, :3], atol=1e-12)
        # internal force: stiffness times the distance between each end effector and its grasp
        grasps = team.grasp_points(obj.pose[k])
        stretch = np.linalg.norm(ends - grasps, axis=1) * team.springs.stiffness
        np.testing.assert_allclose(np.linalg.norm(obj.forces[k], axis=1), stretch, atol=1e-9)
        assert obj.grasp_distance_deviation[k] == pytest.approx(
            grasp_distance_deviation(ends, team.offsets), abs=1e-12
        )
    for rl in log.robots:
        residual = lateral_velocities(rl.x, rl.y, rl.phi, log.meta["dt"])
        assert np.abs(residual).max() < 1e-9


@pytest.mark.parametrize("mode", MODES)
def test_three_robots_carry_a_plate_along_the_s_curve(team_run, mode):
    team, log, figures = team_run(mode=mode)
    assert tuple(figures) == METRIC_KEYS
    obj = log.object
    # the motion asked for: a 5 m S-curve with a 90 degree turn of the object, rest to rest
    assert team.trajectory.path.length == 5.0
    assert obj.pose_d[-1, 3] - obj.pose_d[0, 3] == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(obj.pose[-1, :2], team.trajectory.end_pose()[:2], atol=1e-3)
    assert figures["object_max_pos_error_m"] < 5e-3
    assert figures["object_final_pos_error_m"] < 1e-3
    assert figures["object_max_heading_error_rad"] < 5e-3
    assert figures["max_grasp_distance_deviation_m"] < 2e-3
    assert figures["max_internal_force_n"] < FORCE_BOUND
    assert figures["lateral_velocity_residual_max"] < 1e-9  # round-off: zero by construction
    assert figures["min_time_scale"] == 1.0
    assert len(figures["per_robot_max_ee_error_m"]) == 3
    assert max(figures["per_robot_max_ee_error_m"]) < 5e-3
    assert figures["saturation_steps"] == [0, 0, 0]
    _check_log_consistency(team, log)


@pytest.mark.parametrize("mode", MODES)
def test_halved_wheel_limit_slows_the_team_and_keeps_the_force_bound(team_run, mode):
    team, log, figures = team_run(mode=mode, max_wheel_speed=HALVED)
    nominal_team, nominal_log, nominal = team_run(mode=mode)
    for robot in nominal_team.robots:  # unset: 0.48 m/s at the rim of each robot's wheels
        assert robot.base.max_wheel_speed * robot.base.wheel_radius == pytest.approx(0.48)
        assert robot.base.max_wheel_speed == pytest.approx(NOMINAL)
    assert team.robots[2].base.max_wheel_speed == NOMINAL / 2
    assert figures["min_time_scale"] < 0.8  # slowed, and reported
    assert log.t[-1] > nominal_log.t[-1] + 2.0  # and took longer
    assert figures["max_internal_force_n"] < FORCE_BOUND
    assert figures["max_grasp_distance_deviation_m"] < 2e-3
    assert figures["object_max_pos_error_m"] < 5e-3
    assert figures["object_final_pos_error_m"] < 1e-3
    # the slowest member set the pace: its wheels stayed within their limit (no saturation)
    assert log.coordinator.rate_use[:, 2].max() < 1.0
    assert figures["saturation_steps"] == [0, 0, 0]
    assert nominal["min_time_scale"] == 1.0


def test_without_slowing_the_halved_limit_breaks_the_force_bound(team_run):
    team, log, figures = team_run(max_wheel_speed=HALVED, slowing=False)
    assert figures["min_time_scale"] == 1.0
    assert figures["saturation_steps"][2] > 0 or log.coordinator.rate_use[:, 2].max() >= 1.0 - 1e-9
    assert figures["max_internal_force_n"] > FORCE_BOUND
    assert figures["max_grasp_distance_deviation_m"] > 2e-3


def test_centralised_qp_without_slowing_keeps_the_grasps_but_lets_the_object_lag(team_run):
    # the QP's soft rigid-grasp equalities weigh more than the object twist: it slows the
    # object itself rather than stretch the grasps, so the object falls behind its reference
    _, _, figures = team_run(mode="centralised", max_wheel_speed=HALVED, slowing=False)
    assert figures["max_internal_force_n"] < FORCE_BOUND
    assert figures["object_max_pos_error_m"] > 0.05


@pytest.mark.parametrize("mode", MODES)
def test_from_2cm_grasp_errors_the_object_settles_below_1mm_within_5s(team_run, mode):
    team, log, figures = team_run(mode=mode, initial_error=0.02, duration=7.0)
    first = [np.linalg.norm(rl.ee[0] - rl.ee_d[0]) for rl in log.robots]
    np.testing.assert_allclose(first, 0.02, atol=1e-9)
    obj = log.object
    assert obj.position_error[0] > 0.01  # the object starts off its path
    assert obj.internal_force[0] > FORCE_BOUND  # and the grasps start inconsistent
    assert settling_time(log.t, obj.position_error, 1e-3) <= 5.0
    assert settling_time(log.t, np.abs(obj.heading_error), 1e-3) <= 5.0


@pytest.mark.parametrize("count", [2, 4, 8, 16])
def test_rings_of_2_to_16_compact_arms(team_run, count):
    team, log, figures = team_run(robots=count, arm="compact_arm")
    assert team.size == count and len(log.robots) == count
    radii = np.linalg.norm(team.offsets[:, :2], axis=1)
    np.testing.assert_allclose(radii, radii[0])  # a ring of grasps
    assert figures["object_max_pos_error_m"] < 5e-3
    assert figures["object_final_pos_error_m"] < 1e-3
    assert figures["object_max_heading_error_rad"] < 5e-3
    assert figures["max_grasp_distance_deviation_m"] < 2e-3
    assert figures["max_internal_force_n"] < FORCE_BOUND
    assert figures["lateral_velocity_residual_max"] < 1e-9


def test_mixed_arms(team_run):
    team, log, figures = team_run(robots=3, arm=["panda", "ur5", "compact_arm"])
    assert [r.n_arm for r in team.robots] == [7, 6, 6]
    assert figures["object_max_pos_error_m"] < 5e-3
    assert figures["max_internal_force_n"] < FORCE_BOUND
    _check_log_consistency(team, log)


def test_forces_scale_with_a_uniform_stiffness(team_run):
    # one stiffness for every grasp leaves the equilibrium (and so the run) unchanged: the
    # forces scale with it
    short = {"robots": 3, "arm": "compact_arm", "initial_error": 0.01, "duration": 1.0}
    _, soft, _ = team_run(**short)
    _, stiff, figures = team_run(**short, stiffness=2.5e4)
    np.testing.assert_allclose(stiff.object.pose, soft.object.pose, atol=1e-12)
    np.testing.assert_allclose(stiff.object.forces, 2.5 * soft.object.forces, rtol=1e-9, atol=1e-9)
    assert stiff.meta["stiffness_n_per_m"] == [2.5e4] * 3
