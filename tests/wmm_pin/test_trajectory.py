"""The posture-to-posture planner: consistency of the reference, limits, end postures, errors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from wmm_pin import WMM, InfeasibleTrajectory, InvalidParameter
from wmm_pin.kinematics import base_pose_for, ee_position
from wmm_pin.path_shapes import PATH_SHAPES, plan_path
from wmm_pin.quintic_path import QuinticPath
from wmm_pin.reference import PostureReference, PostureSamples
from wmm_pin.scenarios import SCENARIOS
from wmm_pin.speed_profile import SpeedProfile
from wmm_pin.trajectory import MotionLimits, Posture, PostureTrajectory

DT = 1e-3


@pytest.fixture(
    scope="module", params=list(itertools.product(["1", "2"], PATH_SHAPES)), ids="-".join
)
def planned(request, paper_robot):
    name, shape = request.param
    scen = SCENARIOS[name]
    traj = PostureTrajectory(paper_robot, scen.start, scen.goal, MotionLimits(path=shape))
    times = np.arange(0.0, traj.duration + DT / 2, DT)
    return traj, traj.sample_arrays(times)


def test_reference_is_a_unicycle_motion(planned):
    """Central differences of the sampled reference against its own derivatives."""
    _, a = planned
    inner = slice(1, -1)

    def d(name):
        return (a[name][2:] - a[name][:-2]) / (2 * DT)

    # O(DT^2) truncation of the central difference: bounded by DT^2 times the third derivative
    np.testing.assert_allclose(d("x"), (a["v"] * np.cos(a["phi"]))[inner], atol=1e-6)
    np.testing.assert_allclose(d("y"), (a["v"] * np.sin(a["phi"]))[inner], atol=1e-6)
    # the truncation of d(phi) is DT^2 / 6 times the third derivative of phi, w'' here taken
    # from the samples
    w_jerk = np.abs(np.diff(a["w_dot"])).max() / DT
    np.testing.assert_allclose(d("phi"), a["w"][inner], atol=max(1e-6, 1.5 * DT**2 / 6 * w_jerk))
    np.testing.assert_allclose(d("v"), a["v_dot"][inner], atol=1e-6)
    np.testing.assert_allclose(d("w"), a["w_dot"][inner], atol=1e-5)
    np.testing.assert_allclose(d("q"), a["qdot"][inner], atol=1e-6)
    np.testing.assert_allclose(d("qdot"), a["qddot"][inner], atol=1e-6)


def test_starts_and_ends_at_rest_on_the_postures(planned, paper_robot):
    traj, a = planned
    for key in ("v", "v_dot", "w"):
        assert a[key][0] == pytest.approx(0.0, abs=1e-12)
        assert a[key][-1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(a["qdot"][[0, -1]], 0.0, atol=1e-9)
    goal = traj.goal_posture
    end = traj.at(traj.duration)
    assert (end.x, end.y) == pytest.approx((traj.goal_state.x, traj.goal_state.y), abs=1e-9)
    assert math.remainder(end.phi - goal.phi, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(end.q, goal.q, atol=1e-12)
    from wmm_pin import State

    def ee(ref):
        return ee_position(paper_robot, State(ref.x, ref.y, ref.phi, ref.q))

    np.testing.assert_allclose(ee(end)[:2], goal.ee_xy, atol=1e-9)
    start = traj.at(0.0)
    np.testing.assert_allclose(ee(start)[:2], traj.start_posture.ee_xy, atol=1e-12)
    assert start.phi == pytest.approx(traj.start_posture.phi, abs=1e-12)


def test_limits_hold(planned, paper_robot):
    traj, a = planned
    lim = traj.limits
    assert np.all(a["v"] >= -1e-12)  # driven forward
    assert a["v"].max() <= lim.v_max + 1e-12
    assert np.abs(a["v_dot"]).max() <= lim.a_max * (1 + 1e-9)
    jerk = np.diff(a["v_dot"]) / DT
    assert np.abs(jerk).max() <= lim.j_max * (1 + 1e-2)
    assert np.abs(a["w"]).max() <= lim.w_max * (1 + 1e-3)
    kappa = np.divide(a["w"], a["v"], out=np.zeros_like(a["w"]), where=a["v"] > 1e-6)
    assert (a["v"] ** 2 * np.abs(kappa)).max() <= lim.a_lat_max * (1 + 1e-3)
    base = paper_robot.base
    wheels = np.maximum(
        np.abs(a["v"] + base.half_track * a["w"]), np.abs(a["v"] - base.half_track * a["w"])
    )
    assert wheels.max() / base.wheel_radius <= lim.wheel_speed_fraction * base.max_wheel_speed


def test_logged_ee_reference_is_the_paper_closed_form_of_the_reference_posture(
    planned, paper_robot
):
    from test_kinematics import paper_ee_xy

    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin.sim import simulate

    traj, _ = planned
    log = simulate(paper_robot, SlidingModeTracker(paper_robot, period=0.05), traj, dt=0.05)
    for k in range(0, log.steps + 1, max(1, log.steps // 7)):
        expected = paper_ee_xy(log.x_d[k], log.y_d[k], log.phi_d[k], *log.q_d[k])
        np.testing.assert_allclose(log.ee_d[k, :2], expected, atol=1e-14)


def test_path_geometry():
    start, goal = (-0.4, -0.5, 0.0), (4.0, 2.7, -math.pi / 4)
    path = QuinticPath(start, goal)
    x, y, heading, kappa, _ = path.geometry(np.array([0.0, 1.0]))
    assert (x[0], y[0], heading[0]) == pytest.approx(start, abs=1e-12)
    assert (x[1], y[1]) == pytest.approx(goal[:2], abs=1e-12)
    assert math.remainder(heading[1] - goal[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert kappa == pytest.approx([0.0, 0.0], abs=1e-12)  # zero curvature at both ends
    # arc length against a fine polyline
    u = np.linspace(0.0, 1.0, 200001)
    points = path.point(u)
    assert path.length == pytest.approx(np.hypot(*np.diff(points, axis=1)).sum(), rel=1e-9)
    # u(s) inverts s(u)
    s = np.linspace(0.0, path.length, 11)
    u_s = path.parameter(s)
    partial = [
        np.hypot(*np.diff(path.point(np.linspace(0, ui, 20001)), axis=1)).sum() for ui in u_s
    ]
    np.testing.assert_allclose(partial, s, atol=1e-8)


def test_path_with_end_curvatures_and_two_tangent_lengths():
    start, goal = (-0.4, -0.5, 0.3), (4.0, 2.7, -math.pi / 4)
    path = QuinticPath(start, goal, tangents=(2.0, 5.0), end_curvatures=(0.4, -0.7))
    x, y, heading, kappa, _ = path.geometry(np.array([0.0, 1.0]))
    assert (x[0], y[0], heading[0]) == pytest.approx(start, abs=1e-12)
    assert (x[1], y[1]) == pytest.approx(goal[:2], abs=1e-12)
    assert kappa == pytest.approx([0.4, -0.7], abs=1e-12)
    # the tangent lengths are |P'| at the ends: central differences of the points
    h = 1e-6
    ends = [np.hypot(*(path.point(u + h) - path.point(u - h))) / (2 * h) for u in (h, 1 - h)]
    assert ends == pytest.approx([2.0, 5.0], rel=1e-6)
    # curvature from the points alone (turning of the chord directions over arc length)
    u = np.linspace(0.0, 1.0, 20001)
    pts = path.point(u)
    seg = np.diff(pts, axis=1)
    turn = np.diff(np.unwrap(np.arctan2(seg[1], seg[0])))
    ds = 0.5 * (np.hypot(*seg)[1:] + np.hypot(*seg)[:-1])
    np.testing.assert_allclose(turn / ds, path.geometry(u[1:-1])[3], atol=2e-3)


def test_least_time_path_is_faster_and_its_peak_curvature_is_the_cruise_cap(paper_robot):
    """Scenario 1's cruise is capped by the least-bending path's curvature (0.434 m/s under the
    1 rad/s yaw limit); the least-time path lowers the peak until the 0.5 m/s speed limit caps
    instead, kappa = w_max / v_max = 2 1/m, and takes less time."""
    scen = SCENARIOS["1"]
    bending = PostureTrajectory(paper_robot, scen.start, scen.goal)
    fast = PostureTrajectory(paper_robot, scen.start, scen.goal, MotionLimits(path="least_time"))
    assert bending.profile.cruise == pytest.approx(1.0 / bending.path.max_curvature())
    assert fast.path.max_curvature() < bending.path.max_curvature()
    assert fast.path.max_curvature() == pytest.approx(2.0, rel=2e-3)
    assert fast.profile.cruise == pytest.approx(0.5, rel=2e-3)
    assert fast.duration < bending.duration - 1.0
    for end, pose in ((0.0, fast.start_state), (1.0, fast.goal_state)):
        x, y, heading, _, _ = fast.path.geometry(np.array([end]))
        assert (x[0], y[0]) == pytest.approx((pose.x, pose.y), abs=1e-12)
        assert math.remainder(heading[0] - pose.phi, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_unknown_path_family_is_refused():
    with pytest.raises(InvalidParameter, match="^path"):
        MotionLimits(path="spiral")
    with pytest.raises(InvalidParameter, match="^duration"):
        plan_path((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), "least_time")


def test_speed_profile_on_a_short_path_lowers_the_cruise():
    profile = SpeedProfile.fit(0.1, v_max=0.5, a_max=0.5, j_max=1.0)
    assert profile.cruise < 0.5
    s, v, a = profile.evaluate(np.linspace(0.0, profile.duration, 2001))
    assert s[-1] == pytest.approx(0.1, abs=1e-12)
    assert np.abs(a).max() <= 0.5 * (1 + 1e-9)


def test_slow_joints_stretch_the_manoeuvre():
    robot = WMM.paper()
    scen = SCENARIOS["1"]
    fast = PostureTrajectory(robot, scen.start, scen.goal)
    slow_robot = WMM.from_urdf_string(
        robot.info.xml.replace('velocity="3.0"', 'velocity="0.1"'), "ee_link"
    )
    slow = PostureTrajectory(slow_robot, scen.start, scen.goal)
    assert slow.duration > fast.duration
    a = slow.sample_arrays(np.linspace(0.0, slow.duration, 5001))
    assert np.abs(a["qdot"]).max() <= 0.1 * (1 + 1e-9)
    assert a["x"][-1] == pytest.approx(slow.goal_state.x, abs=1e-9)


def test_arm_only_motion_when_the_base_does_not_move(paper_robot):
    start = Posture((0.6, 0.0), 0.0, (0.0, 0.0))
    state = base_pose_for(paper_robot, (0.6, 0.0), 0.0, (0.0, 0.0))
    goal_ee = ee_position(paper_robot, state.replace(q=np.array([0.0, 0.0])))
    traj = PostureTrajectory(paper_robot, start, Posture(tuple(goal_ee[:2]), 0.0, (0.0, 0.0)))
    assert traj.path is None and traj.duration == 0.0


@pytest.mark.parametrize(
    ("goal", "error"),
    [
        (Posture((4.0, 2.0), 0.0, (3.5, 0.0)), InfeasibleTrajectory),  # joint beyond its limit
        (Posture((4.0, 2.0), 0.0, (0.1,)), InvalidParameter),  # wrong number of joints
        (Posture((4.0, 2.0), 0.0, (math.nan, 0.0)), InvalidParameter),
    ],
)
def test_infeasible_requests(paper_robot, goal, error):
    with pytest.raises(error):
        PostureTrajectory(paper_robot, SCENARIOS["1"].start, goal)


def test_turning_in_place_is_refused(paper_robot):
    start = Posture((0.6, 0.0), 0.0, (0.0, 0.0))
    state = base_pose_for(paper_robot, (0.6, 0.0), 0.0, (0.0, 0.0))
    turned = ee_position(paper_robot, state.replace(phi=1.0))
    with pytest.raises(InfeasibleTrajectory, match="turn in place"):
        PostureTrajectory(paper_robot, start, Posture(tuple(turned[:2]), 1.0, (0.0, 0.0)))


@pytest.mark.parametrize("field", ["v_max", "a_max", "j_max", "a_lat_max", "w_max"])
def test_limits_validation(field):
    with pytest.raises(InvalidParameter) as info:
        MotionLimits(**{field: -1.0})
    assert info.value.field == field


def test_sampled_references_and_their_kept_arrays_agree(planned):
    """Each reference of ``sample`` is the row of its arrays, read-only, and ``at`` agrees."""
    traj = planned[0]
    times = np.linspace(-0.5, traj.duration + 0.5, 41)
    samples = traj.sample(times)
    assert isinstance(samples, PostureSamples) and len(samples) == len(times)
    for k, ref in enumerate(samples):
        alone = traj.at(times[k])
        for name, value, single in zip(PostureReference._fields, ref, alone, strict=True):
            np.testing.assert_array_equal(value, samples.arrays[name][k])
            np.testing.assert_allclose(value, single, rtol=0, atol=1e-12)
        assert not ref.q.flags.writeable and not ref.qddot.flags.writeable


def test_sampled_references_index_iterate_and_slice_alike(planned):
    """Indexing (negative too), iterating and slicing give the same references, made on read."""
    traj = planned[0]
    samples = traj.sample(np.linspace(0.0, traj.duration, 7))
    listed = list(samples)
    assert len(listed) == 7
    for k in range(-7, 7):
        for a, b in zip(samples[k], listed[k], strict=True):
            assert np.array_equal(a, b)
    assert [r.t for r in samples[2:5]] == [r.t for r in listed[2:5]]
    assert [r.t for r in samples[::-3]] == [r.t for r in listed[::-3]]
    assert isinstance(samples[3].x, float) and type(samples[3]) is PostureReference
    for k in (7, -8):
        with pytest.raises(IndexError):
            samples[k]


def test_sampled_references_refuse_columns_of_different_lengths(planned):
    arrays = planned[0].sample_arrays(np.linspace(0.0, 1.0, 5))
    arrays["w"] = arrays["w"][:4]
    with pytest.raises(ValueError, match="different lengths"):
        PostureSamples(arrays)


@pytest.mark.parametrize("shape", [(), (5,), (4, 3)])
def test_path_polynomials_are_numpys_polyval_bit_for_bit(shape):
    """The path's in-place Horner evaluation gives np.polyval's floats exactly."""
    path = QuinticPath((0.0, 0.0, 0.0), (2.0, 1.0, 0.5))
    u = np.random.default_rng(3).uniform(0.0, 1.0, shape)
    for rows, got in ((path._coef, path.point(u)), (path._d1, path.d1(u))):
        expected = np.array([np.polyval(c, u) for c in rows])
        assert got.shape == expected.shape and np.array_equal(got, expected)


@pytest.mark.parametrize("length", [0.0, 0.05, 2.0])
def test_speed_profile_at_one_time_is_evaluate_at_that_time(length):
    profile = SpeedProfile.fit(length, 0.5, 0.4, 2.0)
    times = np.linspace(-0.3, profile.duration + 0.3, 97)
    s, v, a = profile.evaluate(times)
    for k, t in enumerate(times.tolist()):
        assert profile.at(t) == pytest.approx((s[k], v[k], a[k]), rel=1e-12, abs=1e-15)
