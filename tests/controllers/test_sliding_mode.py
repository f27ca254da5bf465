"""The sliding-mode tracker on the paper's scenarios, and its parts against independent checks.

The bounds asserted on Scenario 2 and the robustness box are the acceptance figures of issue 13:
an independent implementation of the paper reaches 1 mm at 4.77 s with a peak yaw rate of
1.45 rad/s; every recovery from the box (+-0.6 m, +-0.6 m, +-0.5 rad, centred on zero and on
Table 2's error) keeps |w| <= 3 rad/s, |v| <= 1.5 x cruise and TV(w)/TV(w_d) <= 5 and ends below
1 mm. docs/equations.md derives why the default law meets them and where the paper's does not.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from controllers.sliding_mode import (
    SlidingModeGains,
    SlidingModeTracker,
    damped_inverse,
    damped_solve,
    rows_solve,
)
from controllers.sliding_mode_gains import PAPER_LAW as INDEPENDENT_PAPER_LAW
from wmm_pin import WMM, InvalidParameter, State
from wmm_pin.errors import WrongReference
from wmm_pin.metrics import metrics
from wmm_pin.reference import EEReference
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import simulate
from wmm_pin.trajectory import PostureTrajectory

TABLE_2 = SCENARIOS["2"].initial_error
#: The paper's law with the gains of issue 13's independent implementation, the tracker's
#: command limits lifted (the print has none): heading term sgn(y_e), linear lateral term.
PAPER_LAW = {"heading_term": "paper", **INDEPENDENT_PAPER_LAW}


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


@pytest.fixture(scope="module")
def table_2(paper_robot, trajectories):
    return run(paper_robot, trajectories["2"], TABLE_2)


@pytest.fixture(scope="module", params=["table2", "other"])
def scenario_2(request, table_2, paper_robot, trajectories):
    if request.param == "table2":
        return table_2
    return run(paper_robot, trajectories["2"], (0.3, -0.4, 0.2))


def test_scenario_1_tracks_without_error(scenario_1):
    _, m = scenario_1
    assert m["max_pos_error_m"] < 1e-3
    assert m["max_heading_error_rad"] < 5e-3
    assert m["final_ee_error_m"] < 1e-3
    assert max(m["final_posture_error_rad"]) < 2e-3
    assert m["lateral_velocity_residual_max"] < 1e-10


def test_scenario_2_converges_without_heading_flip_or_chattering(scenario_2, trajectories):
    log, m = scenario_2
    assert m["time_to_1cm_s"] is not None and m["time_to_1cm_s"] < 6.0
    assert m["time_to_1mm_s"] is not None and m["time_to_1mm_s"] < m["motion_end_s"]
    assert m["final_ee_error_m"] < 1e-3
    assert max(m["final_posture_error_rad"]) < 2e-3
    assert m["max_heading_error_rad"] < math.pi / 2
    assert m["peak_w"] < 3.0
    assert m["peak_v"] <= 1.5 * trajectories["2"].profile.cruise
    assert m["tv_w_over_tv_wd"] < 5.0
    assert m["lateral_velocity_residual_max"] < 1e-10
    assert np.all(np.isfinite(log.diagnostics))


def test_scenario_2_is_as_fast_as_the_independent_implementation(table_2):
    _, m = table_2
    assert m["time_to_1mm_s"] <= 4.77
    assert m["peak_w"] <= 1.5
    assert m["peak_w_time_s"] > 0.0


def test_no_jump_from_rest(table_2, paper_robot, trajectories):
    """From rest the commands respect the acceleration limits from the first step.

    Successive commands are means over their periods, so they differ by h times the mean of two
    accelerations within the limits, plus (for v, kept as v_d + delta) the reference's own
    curvature term h^2 v_d'' / 2, bounded by the profile's jerk limit.
    """
    log, m = table_2
    g, h = SlidingModeGains(), log.t[1]
    slack = 0.5 * h * h * trajectories["2"].limits.j_max
    v = np.concatenate([[0.0], log.v])  # at rest before the first command
    w = np.concatenate([[0.0], log.w])
    dv, dw = np.diff(v), np.diff(w)
    assert np.abs(dw).max() <= g.yaw_accel_max * h * (1 + 1e-9)
    assert np.abs(dv).max() <= g.accel_max * h + slack
    r, b = paper_robot.base.wheel_radius, paper_robot.base.half_track
    wheels = np.abs(np.stack([(dv - b * dw) / r, (dv + b * dw) / r]))  # eq. (15)
    assert wheels.max() <= g.wheel_accel_max * h + slack / r
    # the yaw rate cannot reach its peak faster than the yaw-acceleration limit allows
    assert m["peak_w"] <= g.yaw_accel_max * (m["peak_w_time_s"] + h)


def test_the_wheel_acceleration_limit_binds(paper_robot, trajectories):
    gains = SlidingModeGains(wheel_accel_max=8.0)
    log, m = run(paper_robot, trajectories["2"], TABLE_2, gains, dt=2e-3, duration=3.0)
    r, b, h = paper_robot.base.wheel_radius, paper_robot.base.half_track, 2e-3
    v, w = np.concatenate([[0.0], log.v]), np.concatenate([[0.0], log.w])
    dv, dw = np.diff(v), np.diff(w)
    slack = 0.5 * h * h * trajectories["2"].limits.j_max / r
    wheels = np.abs(np.stack([(dv - b * dw) / r, (dv + b * dw) / r]))
    assert wheels.max() <= 8.0 * h + slack
    assert wheels.max() > 0.99 * 8.0 * h  # it did bind


def test_sliding_variables_reach_their_surfaces(scenario_2):
    """Reaching law (11): once reached, the sliding variables stay near zero."""
    log, _ = scenario_2
    s = np.abs(log.diagnostics)
    start = s[:10].max()
    late = s[log.t > 6.0].max()
    assert late < 1e-3 * max(start, 1e-3)


def box_starts(centre, random_count, seed):
    """The 8 corners of the robustness box around ``centre``, then seeded random starts."""
    half = (0.6, 0.6, 0.5)
    corners = [
        tuple(c + s * hw for c, s, hw in zip(centre, signs, half, strict=True))
        for signs in itertools.product((-1.0, 1.0), repeat=3)
    ]
    rng = np.random.default_rng(seed)
    random = [
        tuple(c + rng.uniform(-hw, hw) for c, hw in zip(centre, half, strict=True))
        for _ in range(random_count)
    ]
    return corners + random


@pytest.mark.parametrize(
    ("centre", "random_count"), [((0.0, 0.0, 0.0), 16), (TABLE_2, 4)], ids=["zero", "table2"]
)
def test_robust_to_random_initial_errors(paper_robot, trajectories, centre, random_count):
    """Recoveries from the box's corners and random starts in it are bounded and converge.

    At 500 Hz and 0.5 s past the end of the motion (the claim is convergence to 1 mm by the end
    of the manoeuvre, which holds at the paper's 1 kHz as at this rate).
    """
    traj = trajectories["2"]
    cruise = traj.profile.cruise
    for error in box_starts(centre, random_count, seed=12345):
        log, m = run(paper_robot, traj, error, dt=2e-3, duration=traj.duration + 0.5)
        assert np.all(np.isfinite(log.x)) and np.all(np.isfinite(log.v))
        assert m["time_to_1mm_s"] is not None, error
        assert m["peak_w"] <= 3.0, error
        assert m["peak_v"] <= 1.5 * cruise, error
        assert m["tv_w_over_tv_wd"] <= 5.0, error
        assert m["max_heading_error_rad"] < math.pi / 2, error


def test_paper_heading_term_with_gamma_0_above_every_reference_speed_flips_scenario_2(
    paper_robot, trajectories
):
    """sigma = sgn(y_e), gamma_0 = 1.2 m/s > v_d <= 0.5 m/s: with y_e < 0 the lateral gain
    v cos(phi_e) + gamma_0 sigma stays negative for the whole run, the base turns its back on
    the path and never gets within 1 mm."""
    gains = SlidingModeGains(**PAPER_LAW, gamma_0=1.2, authority=0.4, damping=0.4)
    _, m = run(paper_robot, trajectories["2"], TABLE_2, gains, dt=2e-3)
    assert m["time_to_1mm_s"] is None
    assert m["max_heading_error_rad"] > math.pi / 2


@pytest.mark.parametrize(("threshold", "converges"), [(0.4, True), (0.05, False)])
def test_paper_heading_term_with_small_gamma_0_converges_only_with_wide_damping(
    paper_robot, trajectories, threshold, converges
):
    """sigma = sgn(y_e), gamma_0 = 0.1 m/s: the lateral gain is wrong-signed only while
    v < 0.1 m/s; a damping threshold above gamma_0 mutes that direction until the base is fast
    enough (1 mm in Scenario 2), a threshold below it does not and the base turns around."""
    gains = SlidingModeGains(**PAPER_LAW, gamma_0=0.1, authority=threshold, damping=threshold)
    log, m = run(paper_robot, trajectories["2"], TABLE_2, gains, dt=2e-3)
    if converges:
        assert m["time_to_1mm_s"] is not None and m["max_heading_error_rad"] < math.pi / 2
    else:
        assert m["max_heading_error_rad"] > math.pi / 2


def test_zero_command_at_rest_on_the_goal(paper_robot, trajectories):
    traj = trajectories["1"]
    end = traj.at(traj.duration + 1.0)
    tracker = SlidingModeTracker(paper_robot)
    state = State(end.x, end.y, end.phi, end.q)
    tracker.reset(state, end)
    command = tracker.command(traj.duration + 1.0, state, end)
    assert (command.v, command.w) == pytest.approx((0.0, 0.0), abs=1e-15)
    np.testing.assert_allclose(command.qdot, 0.0, atol=1e-15)


def test_base_solve_is_exact_when_well_conditioned():
    rng = np.random.default_rng(3)
    for _ in range(100):
        m = rng.uniform(-2, 2, (2, 2))
        if np.linalg.svd(m, compute_uv=False).min() < 0.2:
            continue
        a = rng.uniform(-1, 1, 2)
        expected = np.linalg.solve(m, a)
        np.testing.assert_allclose(damped_solve(*m.ravel(), *a, 0.1, 0.1), expected, rtol=1e-10)
        # the paper's row-by-row form has the joint solution as its fixed point
        rows = rows_solve(*m.ravel(), *a, expected[1], 0.1, 0.1)
        if min(abs(m[0, 0]), abs(m[1, 1])) >= 0.1:
            np.testing.assert_allclose(rows, expected, rtol=1e-9, atol=1e-12)


def test_base_solve_is_the_selective_damped_least_squares_of_numpys_svd():
    """Either side of the threshold (the cheap well-conditioned test and the eigen path)."""
    rng = np.random.default_rng(11)
    threshold, damping = 0.3, 0.2
    for scale in (1e-3, 0.1, 0.3, 1.0, 3.0):
        for _ in range(200):
            m = rng.uniform(-1, 1, (2, 2)) * scale
            m[1] += rng.uniform(-0.3, 0.3) * m[0]  # some nearly singular ones
            a = rng.uniform(-1, 1, 2)
            u, sigma, vt = np.linalg.svd(m)
            lam2 = damping**2 * np.clip(1.0 - (sigma / threshold) ** 2, 0.0, None)
            expected = vt.T @ (sigma / (sigma**2 + lam2) * (u.T @ a))
            got = damped_solve(*m.ravel(), *a, threshold, damping)
            np.testing.assert_allclose(got, expected, rtol=1e-8, atol=1e-10)


def test_base_solve_stays_bounded_through_the_singularity():
    """At det M = 0 the damped solve returns a bounded command, continuous in M."""
    damping = 0.1
    results = []
    for eps in (1e-3, 1e-6, 0.0, -1e-6, -1e-3):
        # v = -gamma_0 + eps, phi_e = 0: M = [[1, 0], [0, eps]]
        results.append(damped_solve(1.0, 0.0, 0.0, eps, 0.3, 0.2, 0.1, damping))
    results = np.array(results)
    assert np.all(np.isfinite(results))
    assert np.abs(results).max() < 0.3 / (2 * damping) + 1.0
    assert np.abs(np.diff(results[:, 1])).max() < 0.1  # no jump across det = 0


def test_damped_inverse_is_the_inverse_above_the_threshold_and_bounded_below():
    d = np.linspace(-1.0, 1.0, 20001)
    values = np.array([damped_inverse(x, 0.4, 0.4) for x in d])
    outside = np.abs(d) >= 0.4
    np.testing.assert_allclose(values[outside], 1.0 / d[outside], rtol=1e-15)
    assert np.abs(values).max() <= 1.0 / 0.4 + 1e-12  # |d| / (d^2 + lambda^2) <= 1 / threshold
    assert np.abs(np.diff(values)).max() < 1e-3  # continuous, through d = 0 too


def test_wheel_speed_limit_is_never_exceeded():
    robot = WMM.paper(max_wheel_speed=14.0)
    traj = PostureTrajectory(robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)
    log, m = run(robot, traj, TABLE_2)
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
        ({"solve": "lu"}, "solve"),
        ({"reverse_max": 2.0}, "reverse_max"),
        ({"reverse_max": -0.1}, "reverse_max"),
        ({"lateral_band": 0.0}, "lateral_band"),
        ({"yaw_accel_max": 0.0}, "yaw_accel_max"),
        ({"gamma_0": math.inf}, "gamma_0"),
    ],
)
def test_gains_validation(kwargs, field):
    with pytest.raises(InvalidParameter) as info:
        SlidingModeGains(**kwargs)
    assert info.value.field == field


def test_limits_may_be_lifted_and_reversing_forbidden():
    gains = SlidingModeGains(yaw_accel_max=math.inf, speed_max=math.inf, reverse_max=0.0)
    assert (gains.yaw_accel_max, gains.speed_max, gains.reverse_max) == (math.inf, math.inf, 0.0)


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


def test_arm_rows_of_the_wrong_size_are_refused_by_name(paper_robot, trajectories):
    ref = trajectories["1"].at(0.5)
    state = State(ref.x, ref.y, ref.phi, ref.q)
    tracker = SlidingModeTracker(paper_robot)
    tracker.reset(state, ref)
    short = ref._replace(qdot=ref.qdot[:1])
    with pytest.raises(InvalidParameter, match="reference.q"):
        tracker.command(0.5, state, short)
    longer = State(ref.x, ref.y, ref.phi, np.append(ref.q, 0.0))
    with pytest.raises(InvalidParameter, match="state.q"):
        tracker.command(0.5, longer, ref)
    tracker.command(0.5, state, ref)  # the right sizes still pass


@pytest.mark.parametrize("gains", [{}, {"solve": "rows", "heading_term": "paper"}])
def test_the_float_law_is_the_command_bit_for_bit(paper_robot, trajectories, gains):
    traj = trajectories["2"]
    refs = traj.sample(np.arange(40) * 1e-3)
    state = State(refs[0].x + 0.05, refs[0].y - 0.1, refs[0].phi + 0.2, refs[0].q + 0.1)
    by_command = SlidingModeTracker(paper_robot, SlidingModeGains(**gains))
    by_floats = SlidingModeTracker(paper_robot, SlidingModeGains(**gains))
    offered = by_floats.float_law(refs, 40)
    assert offered is not None
    law, rows = offered
    for tracker in (by_command, by_floats):
        tracker.reset(state, refs[0])
    for k, row in enumerate(rows):  # the same state each step: the integrators move, not the pose
        command = by_command.command(k * 1e-3, state, refs[k])
        v, w, qdot, diagnostics = law(state.x, state.y, state.phi, tuple(state.q.tolist()), row)
        assert (command.v, command.w, command.qdot.tolist()) == (v, w, list(qdot))
        assert diagnostics == by_command.diagnostics == by_floats.diagnostics
    assert k == 39  # every row read, no more
    for name in ("v", "w", "saturated", "_dv", "_qdot", "_dq"):
        assert getattr(by_command, name) == getattr(by_floats, name)


def test_the_float_law_declines_what_it_cannot_read(paper_robot, trajectories):
    traj = trajectories["2"]
    tracker = SlidingModeTracker(paper_robot)
    refs = traj.sample(np.arange(10) * 1e-3)
    assert tracker.float_law(list(refs), 10) is None  # not PostureSamples
    assert tracker.float_law(refs, 11) is None  # too few samples
    assert tracker.float_law(refs, 10) is not None
