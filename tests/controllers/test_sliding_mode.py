"""The sliding-mode tracker on the paper's scenarios, and its parts against independent checks.

The figures asserted here are the acceptance figures of the paper issue; EQUATIONS.md explains
why the printed law fails Scenario 2 (a test below shows it does).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from wmm_pin import WMM, InvalidParameter, State
from wmm_pin.errors import WrongReference
from wmm_pin.metrics import metrics
from wmm_pin.reference import EEReference
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import simulate
from wmm_pin.trajectory import PostureTrajectory


@pytest.fixture(scope="module")
def trajectories(paper_robot):
    return {n: PostureTrajectory(paper_robot, s.start, s.goal) for n, s in SCENARIOS.items()}


def run(robot, traj, error=(0.0, 0.0, 0.0), gains=None, dt=1e-3, **kwargs):
    start = displaced_start(traj.at(0.0), error)
    log = simulate(
        robot,
        SlidingModeTracker(robot, gains, period=dt),
        traj,
        dt=dt,
        initial_state=start,
        **kwargs,
    )
    return log, metrics(log)


@pytest.fixture(scope="module")
def scenario_1(paper_robot, trajectories):
    return run(paper_robot, trajectories["1"])


@pytest.fixture(
    scope="module", params=[SCENARIOS["2"].initial_error, (0.3, -0.4, 0.2)], ids=["table2", "other"]
)
def scenario_2(request, paper_robot, trajectories):
    return run(paper_robot, trajectories["2"], request.param)


def test_scenario_1_tracks_without_error(scenario_1):
    _, m = scenario_1
    assert m["max_pos_error_m"] < 1e-3
    assert m["max_heading_error_rad"] < 5e-3
    assert m["final_ee_error_m"] < 1e-3
    assert max(m["final_posture_error_rad"]) < 2e-3
    assert m["lateral_velocity_residual_max"] < 1e-10


def test_scenario_2_converges_without_heading_flip_or_chattering(scenario_2):
    log, m = scenario_2
    assert m["time_to_1cm_s"] is not None and m["time_to_1cm_s"] < 6.0
    assert m["time_to_1mm_s"] is not None and m["time_to_1mm_s"] < m["motion_end_s"]
    assert m["final_ee_error_m"] < 1e-3
    assert max(m["final_posture_error_rad"]) < 2e-3
    assert m["max_heading_error_rad"] < math.pi / 2
    assert m["peak_w"] < 3.0
    assert m["tv_w_over_tv_wd"] < 5.0
    assert m["lateral_velocity_residual_max"] < 1e-10
    assert np.all(np.isfinite(log.diagnostics))


def test_sliding_variables_reach_their_surfaces(scenario_2):
    """Reaching law (11): once reached, the sliding variables stay near zero."""
    log, _ = scenario_2
    s = np.abs(log.diagnostics)
    start = s[:10].max()
    late = s[log.t > 6.0].max()
    assert late < 1e-3 * max(start, 1e-3)


def test_the_law_as_printed_fails_scenario_2(paper_robot, trajectories):
    """sigma = sgn(y_e) in s2 (the paper's) turns the base away from its path in Scenario 2."""
    paper = SlidingModeGains(heading_term="paper", lateral_band=math.inf)
    _, m = run(paper_robot, trajectories["2"], SCENARIOS["2"].initial_error, paper)
    assert (
        m["time_to_1mm_s"] is None or m["max_heading_error_rad"] > math.pi / 2 or m["peak_w"] > 3.0
    )


def test_robust_to_random_initial_errors(paper_robot, trajectories):
    """100 random initial errors: x_e, y_e in [-0.6, 0.6] m, phi_e in [-0.5, 0.5] rad, seeded.

    At 500 Hz and 0.5 s past the end of the motion (the claim is convergence to 1 mm by the end
    of the manoeuvre, which holds at the paper's 1 kHz as at this rate).
    """
    rng = np.random.default_rng(12345)
    converged = 0
    traj = trajectories["2"]
    for _ in range(100):
        error = (rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.5, 0.5))
        log, m = run(paper_robot, traj, error, dt=2e-3, duration=traj.duration + 0.5)
        assert np.all(np.isfinite(log.x)) and np.all(np.isfinite(log.v))
        converged += m["time_to_1mm_s"] is not None
    assert converged >= 95


def test_zero_command_at_rest_on_the_goal(paper_robot, trajectories):
    traj = trajectories["1"]
    end = traj.at(traj.duration + 1.0)
    tracker = SlidingModeTracker(paper_robot)
    state = State(end.x, end.y, end.phi, end.q)
    tracker.reset(state, end)
    command = tracker.command(traj.duration + 1.0, state, end)
    assert (command.v, command.w) == pytest.approx((0.0, 0.0), abs=1e-15)
    np.testing.assert_allclose(command.qdot, 0.0, atol=1e-15)


def test_base_solve_is_exact_when_well_conditioned(paper_robot):
    tracker = SlidingModeTracker(paper_robot)
    rng = np.random.default_rng(3)
    for _ in range(100):
        m = rng.uniform(-2, 2, (2, 2))
        if np.linalg.svd(m, compute_uv=False).min() < 0.2:
            continue
        a = rng.uniform(-1, 1, 2)
        np.testing.assert_allclose(
            tracker._solve(*m.ravel(), *a), np.linalg.solve(m, a), rtol=1e-10
        )


def test_base_solve_stays_bounded_through_the_singularity(paper_robot):
    """At det M = 0 the damped solve returns a bounded command, continuous in M."""
    g = SlidingModeGains()
    tracker = SlidingModeTracker(paper_robot, g)
    results = []
    for eps in (1e-3, 1e-6, 0.0, -1e-6, -1e-3):
        # v = -gamma_0 + eps, phi_e = 0: M = [[1, 0], [0, eps]]
        results.append(tracker._solve(1.0, 0.0, 0.0, eps, 0.3, 0.2))
    results = np.array(results)
    assert np.all(np.isfinite(results))
    assert np.abs(results).max() < 0.3 / (2 * g.damping) + 1.0
    assert np.abs(np.diff(results[:, 1])).max() < 0.1  # no jump across det = 0


def test_wheel_speed_limit_is_never_exceeded(trajectories):
    robot = WMM.paper(max_wheel_speed=14.0)
    traj = PostureTrajectory(robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)
    log, m = run(robot, traj, SCENARIOS["2"].initial_error)
    wheels = np.abs(log.wheel_speeds).max(axis=1)
    assert wheels.max() <= 14.0 * (1 + 1e-12)
    assert np.all(
        np.abs(log.v + robot.base.half_track * log.w) / robot.base.wheel_radius
        <= 14.0 * (1 + 1e-12)
    )
    assert m["time_to_1mm_s"] is not None


def test_joint_velocity_and_position_limits_are_respected(paper_robot, trajectories):
    traj = trajectories["1"]
    ref = traj.at(0.0)
    tracker = SlidingModeTracker(paper_robot)
    # arm far from its reference, one joint at its limit
    state = State(ref.x, ref.y, ref.phi, [paper_robot.q_upper[0], -2.0])
    tracker.reset(state, ref)
    for k in range(200):
        command = tracker.command(k * 1e-3, state, ref)
        assert np.all(np.abs(command.qdot) <= paper_robot.qdot_max + 1e-12)
        q_next = state.q + command.qdot * 1e-3
        assert np.all(q_next <= paper_robot.q_upper + 1e-12) and np.all(
            q_next >= paper_robot.q_lower - 1e-12
        )
        state = state.replace(q=q_next)


def test_any_number_of_joints(spatial_robot):
    from wmm_pin.trajectory import Posture

    start = Posture((0.9, 0.0), 0.0, (0.0, 0.3, -0.5, 0.0))
    goal = Posture((3.0, 1.5), 0.5, (0.4, -0.2, 0.6, 1.0))
    traj = PostureTrajectory(spatial_robot, start, goal)
    _, m = run(spatial_robot, traj, (-0.1, 0.2, 0.1))
    assert m["final_ee_error_m"] < 1e-3
    assert max(m["final_posture_error_rad"]) < 2e-3
    assert len(m["final_posture_error_rad"]) == 1 + 4


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"gamma_x": -1.0}, "gamma_x"),
        ({"p_y": math.nan}, "p_y"),
        ({"heading_term": "other"}, "heading_term"),
        ({"reverse_max": 2.0}, "reverse_max"),
        ({"lateral_band": 0.0}, "lateral_band"),
    ],
)
def test_gains_validation(kwargs, field):
    with pytest.raises(InvalidParameter) as info:
        SlidingModeGains(**kwargs)
    assert info.value.field == field


def test_bad_period(paper_robot):
    with pytest.raises(InvalidParameter, match="period"):
        SlidingModeTracker(paper_robot, period=0.0)


def test_an_end_effector_reference_is_refused_by_name(paper_robot, trajectories):
    state = paper_robot.ready_state()
    tracker = SlidingModeTracker(paper_robot)
    tracker.reset(state, trajectories["1"].at(0.0))
    ee = EEReference(0.0, np.zeros(3), np.zeros(3), np.zeros(3))
    for call in (tracker.reset, lambda s, r: tracker.command(0.0, s, r)):
        with pytest.raises(WrongReference, match="SlidingModeTracker tracks a PostureReference"):
            call(state, ee)
