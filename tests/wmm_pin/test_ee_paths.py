"""End-effector paths and their timing: derivatives against finite differences, geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_pin import InvalidParameter
from wmm_pin.ee_paths import (
    CirclePath,
    EETrajectory,
    SplinePath,
    TimingLaw,
    circle,
    line,
    read_waypoints,
    spline,
)
from wmm_pin.reference import EEReference, Trajectory

WAYPOINTS = np.array([[0.0, 0.0, 0.5], [0.6, 0.3, 0.5], [1.2, -0.2, 0.6], [2.0, 0.1, 0.55]])


def _trajectories():
    return {
        "line": line([0.0, 0.0, 0.5], [2.0, 1.0, 0.5], speed=0.2),
        "circle": circle([0.5, 0.0, 0.4], 0.5, heading=0.3, speed=0.2),
        "spline": spline(WAYPOINTS, speed=0.25),
    }


@pytest.fixture(params=["line", "circle", "spline"])
def trajectory(request) -> EETrajectory:
    return _trajectories()[request.param]


def test_is_a_trajectory_of_end_effector_references(trajectory):
    assert isinstance(trajectory, Trajectory)
    ref = trajectory.at(1.0)
    assert isinstance(ref, EEReference)
    assert ref.position.shape == ref.velocity.shape == ref.acceleration.shape == (3,)


def test_velocity_and_acceleration_are_the_derivatives(trajectory):
    h = 1e-5
    worst_v = worst_a = 0.0
    for t in np.linspace(0.05, trajectory.duration - 0.05, 37):
        before, now, after = trajectory.at(t - h), trajectory.at(t), trajectory.at(t + h)
        worst_v = max(
            worst_v,
            float(np.abs((after.position - before.position) / (2 * h) - now.velocity).max()),
        )
        worst_a = max(
            worst_a,
            float(np.abs((after.velocity - before.velocity) / (2 * h) - now.acceleration).max()),
        )
    assert worst_v < 1e-6
    assert worst_a < 1e-4


def test_rest_to_rest_within_speed_and_acceleration(trajectory):
    start, end = trajectory.at(0.0), trajectory.at(trajectory.duration)
    for ref in (start, end):
        assert np.linalg.norm(ref.velocity) < 1e-12 and np.linalg.norm(ref.acceleration) < 1e-9
    times = np.linspace(0, trajectory.duration, 2001)
    speeds = [np.linalg.norm(trajectory.at(t).velocity) for t in times]
    law = trajectory.timing
    assert max(speeds) <= law.speed + 1e-9
    tangential = [abs(law.at(t)[2]) for t in times]
    assert max(tangential) <= law.accel * (1 + 1e-9)
    # the reference rests at its end afterwards
    np.testing.assert_allclose(trajectory.at(trajectory.duration + 5).position, end.position)


def test_line_and_circle_geometry():
    traj = _trajectories()["line"]
    np.testing.assert_allclose(traj.at(traj.duration).position, [2.0, 1.0, 0.5], atol=1e-12)
    path = CirclePath.through([0.5, 0.0, 0.4], 0.5, 0.3)
    np.testing.assert_allclose(path.centre, [0.5 - 0.5 * math.sin(0.3), 0.5 * math.cos(0.3), 0.4])
    for s in np.linspace(0, path.length, 50):
        p, tangent, curvature = path.point(s)
        assert np.linalg.norm(p - path.centre) == pytest.approx(0.5, abs=1e-12)
        assert np.linalg.norm(tangent) == pytest.approx(1.0, abs=1e-12)
        assert np.linalg.norm(curvature) == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(path.point(path.length)[0], [0.5, 0.0, 0.4], atol=1e-12)
    # leaves along the heading
    np.testing.assert_allclose(path.point(0.0)[1], [math.cos(0.3), math.sin(0.3), 0], atol=1e-12)


def test_spline_passes_through_waypoints_at_unit_speed_in_arc_length():
    path = SplinePath(WAYPOINTS)
    points = np.array([path.point(s)[0] for s in np.linspace(0, path.length, 4001)])
    for waypoint in WAYPOINTS:
        assert np.linalg.norm(points - waypoint, axis=1).min() < 1e-3
    # arc length: the sum of small chords equals the length
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1).sum()
    assert chords == pytest.approx(path.length, rel=1e-6)
    for s in np.linspace(0, path.length, 13):
        assert np.linalg.norm(path.point(s)[1]) == pytest.approx(1.0, abs=1e-12)


def test_waypoints_from_csv(tmp_path):
    file = tmp_path / "wp.csv"
    file.write_text("x,y,z\n" + "\n".join(",".join(map(str, row)) for row in WAYPOINTS))
    np.testing.assert_allclose(read_waypoints(file), WAYPOINTS)
    traj = spline(file)
    np.testing.assert_allclose(traj.at(0).position, WAYPOINTS[0], atol=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0,0\n1,2\n")
    with pytest.raises(InvalidParameter, match="expected x,y,z"):
        read_waypoints(bad)


def test_short_paths_lower_the_cruise_speed():
    law = TimingLaw(0.01, speed=0.5, accel=0.2)
    s, sd, sdd = law.at(law.duration)
    assert s == pytest.approx(0.01)
    peak = max(law.at(t)[1] for t in np.linspace(0, law.duration, 1001))
    assert peak < 0.5
    assert max(abs(law.at(t)[2]) for t in np.linspace(0, law.duration, 1001)) <= 0.2 + 1e-9


@pytest.mark.parametrize(
    "make",
    [
        lambda: line([0, 0, 0], [0, 0, 0]),
        lambda: line([0, 0, 0], [1, 0, math.nan]),
        lambda: circle([0, 0, 0], -1.0),
        lambda: spline([[0, 0, 0]]),
        lambda: line([0, 0, 0], [1, 0, 0], speed=0.0),
    ],
)
def test_bad_paths_raise_named_errors(make):
    with pytest.raises(InvalidParameter):
        make()


def test_sample_equals_at_and_jerk_is_bounded(trajectory):
    times = np.linspace(0.0, trajectory.duration + 1.0, 301)
    for ref, t in zip(trajectory.sample(times), times, strict=True):
        one = trajectory.at(t)
        np.testing.assert_allclose(ref.position, one.position, atol=1e-12)
        np.testing.assert_allclose(ref.velocity, one.velocity, atol=1e-12)
        np.testing.assert_allclose(ref.acceleration, one.acceleration, atol=1e-12)
    law, h = trajectory.timing, 1e-4
    jerks = [
        abs(law.at(t + h)[2] - law.at(t - h)[2]) / (2 * h)
        for t in np.linspace(h, law.duration - h, 2001)
    ]
    assert max(jerks) <= law.jerk * (1 + 1e-3)
