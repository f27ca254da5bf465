"""The closed-loop simulator: sensing options, seeding, logs, and failure handling."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin import Command, InvalidParameter, WheelEncoder
from wmm_pin.errors import SimulationError
from wmm_pin.log import Log
from wmm_pin.metrics import settling_time, total_variation
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import SimOptions, simulate
from wmm_pin.trajectory import PostureTrajectory


@pytest.fixture(scope="module")
def traj2(paper_robot):
    return PostureTrajectory(paper_robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)


def run(robot, traj, options=None, dt=2e-3, error=SCENARIOS["2"].initial_error, **kwargs):
    tracker = SlidingModeTracker(robot, period=dt)
    start = displaced_start(traj.at(0.0), error)
    return simulate(robot, tracker, traj, dt=dt, initial_state=start, options=options, **kwargs)


def test_log_shapes_and_the_reference_start(paper_robot, traj2):
    log = run(paper_robot, traj2)
    n = log.steps + 1
    assert log.t.shape == (n,) and log.q.shape == (n, 2) and log.diagnostics.shape == (n, 4)
    assert log.diagnostic_names == ("s1", "s2", "s_theta_1", "s_theta_2")
    assert log.t[-1] == pytest.approx(traj2.duration + 2.0, abs=2e-3)
    # the Table 2 initial error, in the desired frame
    assert (log.x_e[0], log.y_e[0], log.phi_e[0]) == pytest.approx(SCENARIOS["2"].initial_error)
    np.testing.assert_allclose(log.theta_e[0], 0.0, atol=1e-15)


def test_wheel_angles_integrate_the_wheel_speeds(paper_robot, traj2):
    log = run(paper_robot, traj2)
    dt = log.t[1]
    np.testing.assert_allclose(
        log.wheel_angles[-1], np.sum(log.wheel_speeds[:-1], axis=0) * dt, rtol=1e-12
    )
    # (left, right): turning left, the right wheel runs faster
    turning = log.w[:-1] > 0.1
    assert np.all(log.wheel_speeds[:-1][turning, 1] > log.wheel_speeds[:-1][turning, 0])


def test_odometry_feeds_the_controller(paper_robot, traj2):
    """With encoders and no disturbance, odometry matches the truth to the resolution's bound."""
    log = run(paper_robot, traj2, SimOptions(encoder=WheelEncoder(4096)))
    drift = np.hypot(log.est[:, 0] - log.x, log.est[:, 1] - log.y)
    r, b = paper_robot.base.wheel_radius, paper_robot.base.half_track
    res = 2 * math.pi / 4096
    length = float(np.sum(np.abs(log.v[:-1])) * log.t[1])
    assert drift.max() <= 2 * r * res + length * r * res / b
    assert not np.array_equal(log.est[:, 0], log.x)  # the controller saw the estimate
    assert log.position_error[-1] < 1e-2


def test_disturbance_is_seeded_and_bounded(paper_robot, traj2):
    options = SimOptions(disturbance=(0.05, 0.1), seed=7)
    first, second = run(paper_robot, traj2, options), run(paper_robot, traj2, options)
    np.testing.assert_array_equal(first.x, second.x)
    other = run(paper_robot, traj2, SimOptions(disturbance=(0.05, 0.1), seed=8))
    assert not np.array_equal(first.x, other.x)
    # a disturbance of amplitude a on the speed leaves at most the offset a / gamma_x that the
    # surface x_e' + gamma_x x_e = 0 balances against it (here 0.05 / 1.5 = 33 mm)
    bound = 0.05 / SlidingModeTracker(paper_robot).gains.gamma_x
    assert first.position_error[first.t > 6.0].max() < bound
    assert first.meta["options"]["seed"] == 7


def test_disturbance_is_motion_the_wheels_do_not_see(paper_robot, traj2):
    log = run(
        paper_robot,
        traj2,
        SimOptions(disturbance=(0.05, 0.0), seed=1, encoder=WheelEncoder(100000)),
    )
    drift = np.hypot(log.est[:, 0] - log.x, log.est[:, 1] - log.y)
    assert drift.max() > 1e-3  # odometry drifts away from the truth


def test_pose_noise_is_seeded(paper_robot, traj2):
    options = SimOptions(pose_noise=(0.001, 0.001, 0.002), seed=3)
    log = run(paper_robot, traj2, options)
    noise = log.est - np.column_stack([log.x, log.y, log.phi])
    assert noise[:, 0].std() == pytest.approx(0.001, rel=0.1)
    np.testing.assert_array_equal(run(paper_robot, traj2, options).est, log.est)


def test_log_round_trips_through_npz_and_csv(paper_robot, traj2, tmp_path):
    log = run(paper_robot, traj2, duration=1.0)
    loaded = Log.load_npz(log.save_npz(tmp_path / "run.npz"))
    np.testing.assert_array_equal(loaded.x, log.x)
    np.testing.assert_array_equal(loaded.diagnostics, log.diagnostics)
    assert loaded.diagnostic_names == log.diagnostic_names
    assert loaded.meta["robot"] == "paper_wmm"
    with open(log.save_csv(tmp_path / "run.csv")) as handle:
        rows = list(csv.reader(handle))
    assert len(rows) == log.steps + 2
    header = rows[0]
    assert {"t", "x_e", "s1", "s_theta_2", "q_1", "ee_x", "wheel_angle_left"} <= set(header)
    assert float(rows[-1][header.index("x")]) == pytest.approx(log.x[-1], rel=1e-11)


class NaNController:
    period = 2e-3
    diagnostic_names = ()

    def reset(self, state, reference):
        self.calls = 0

    def command(self, t, state, reference):
        self.calls += 1
        return Command.trusted(math.nan if self.calls > 5 else 0.0, 0.0, np.zeros(2))


def test_non_finite_command_stops_with_the_log_so_far(paper_robot, traj2):
    with pytest.raises(SimulationError, match="non-finite") as info:
        simulate(paper_robot, NaNController(), traj2, dt=2e-3)
    # the log holds the five samples before the bad command
    assert info.value.log.steps == 4
    assert np.all(np.isfinite(info.value.log.x))


def test_a_trajectory_that_samples_too_few_references_is_refused(paper_robot, traj2):
    class Short:
        duration = traj2.duration

        def at(self, t):
            return traj2.at(t)

        def sample(self, times):
            return traj2.sample(times[:-1])

    with pytest.raises(InvalidParameter, match="trajectory"):
        simulate(paper_robot, SlidingModeTracker(paper_robot, period=2e-3), Short(), dt=2e-3)


def test_period_mismatch_and_bad_steps(paper_robot, traj2):
    with pytest.raises(InvalidParameter, match="period"):
        simulate(paper_robot, SlidingModeTracker(paper_robot, period=1e-3), traj2, dt=2e-3)
    with pytest.raises(InvalidParameter, match="dt"):
        simulate(paper_robot, SlidingModeTracker(paper_robot), traj2, dt=-1.0)
    with pytest.raises(InvalidParameter, match="duration"):
        simulate(paper_robot, SlidingModeTracker(paper_robot), traj2, duration=math.nan)
    with pytest.raises(InvalidParameter, match="disturbance"):
        SimOptions(disturbance=(-1.0, 0.0))


def test_settling_time_and_total_variation():
    t = np.arange(6.0)
    assert settling_time(t, np.array([5, 3, 0.5, 2, 0.5, 0.1]), 1.0) == 4.0
    assert settling_time(t, np.full(6, 0.1), 1.0) == 0.0
    assert settling_time(t, np.array([0.1, 0.1, 0.1, 0.1, 0.1, 5.0]), 1.0) is None
    assert total_variation(np.array([0.0, 1.0, -1.0, 0.0])) == 4.0
