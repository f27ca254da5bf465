"""Perturbation models of the simulator, each checked against a computation by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin import Command, InvalidParameter, WheelEncoder
from wmm_pin.perturbations import DISTURBANCE_KINDS, disturbance, reflect, slip_factors
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import SimOptions, simulate
from wmm_pin.trajectory import PostureTrajectory

DT = 2e-3


@pytest.fixture(scope="module")
def traj2(paper_robot):
    return PostureTrajectory(paper_robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)


class Constant:
    """Commands a fixed (v, w, qdot) and records the states it is shown."""

    diagnostic_names = ()

    def __init__(self, v=0.2, w=0.0, qdot=(0.0, 0.0)):
        self.v, self.w, self.qdot = v, w, np.array(qdot, dtype=float)
        self.seen = []

    def reset(self, state, reference):
        self.seen = []

    def command(self, t, state, reference):
        self.seen.append((t, state.x, state.y, state.phi))
        return Command(self.v, self.w, self.qdot)


def straight(robot, traj, controller, options, duration=1.0):
    start = traj.at(0.0)
    from wmm_pin import State

    state = State(0.0, 0.0, 0.0, start.q)
    return simulate(
        robot, controller, traj, duration=duration, dt=DT, initial_state=state, options=options
    )


# ----------------------------------------------------------------------------- signals
def series(signal, steps, dt=DT):
    """The signal sampled over ``steps`` steps of ``dt``, shape (steps, channels)."""
    return np.array([signal.sample(k * dt, dt) for k in range(steps)])


def test_reflect_is_a_triangle_wave():
    x = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, -1.5, -3.0]
    expected = [0.0, 0.5, 1.0, 0.5, 0.0, -1.0, 0.0, -0.5, 1.0]
    assert [reflect(v, 1.0) for v in x] == pytest.approx(expected)


@pytest.mark.parametrize("kind", DISTURBANCE_KINDS)
def test_disturbances_are_bounded_and_seeded(kind):
    amp = np.array([0.05, 0.2])
    first = series(disturbance(kind, amp, 0.1, 2.0, np.random.default_rng(1)), 5000)
    again = series(disturbance(kind, amp, 0.1, 2.0, np.random.default_rng(1)), 5000)
    assert first.shape == (5000, 2)
    assert np.all(np.abs(first) <= amp + 1e-15)
    np.testing.assert_array_equal(first, again)


def test_held_draws_do_not_depend_on_the_step():
    """A uniform draw is held for its period in time, whatever the step length."""
    fine = series(disturbance("uniform", [1.0], 0.1, 1.0, np.random.default_rng(4)), 1000, 1e-3)
    coarse = series(disturbance("uniform", [1.0], 0.1, 1.0, np.random.default_rng(4)), 100, 1e-2)
    np.testing.assert_array_equal(fine[::10], coarse)


def test_disturbance_shapes():
    rng = np.random.default_rng(3)
    uniform = series(disturbance("uniform", [1.0], 0.1, 1.0, rng), 1000)[:, 0]
    # held for period / dt = 50 steps, then redrawn
    assert np.all(uniform[:50] == uniform[0]) and uniform[50] != uniform[49]
    assert np.all(series(disturbance("constant", [0.3], 0.1, 1.0, rng), 10) == 0.3)
    sine = series(disturbance("sine", [0.5], 0.1, 2.0, rng), 1000)[:, 0]
    t = np.arange(1000) * DT
    # a sin(wt + p) = a cos(p) sin(wt) + a sin(p) cos(wt): the phase by least squares
    basis = np.column_stack([np.sin(2 * math.pi * 2.0 * t), np.cos(2 * math.pi * 2.0 * t)])
    cos_p, sin_p = np.linalg.lstsq(basis, sine / 0.5, rcond=None)[0]
    assert math.hypot(cos_p, sin_p) == pytest.approx(1.0, abs=1e-12)
    phase = math.atan2(sin_p, cos_p)
    np.testing.assert_allclose(sine, 0.5 * np.sin(2 * math.pi * 2.0 * t + phase), atol=1e-12)
    # a random walk of std a after one period: the increments have std a sqrt(dt / T)
    # (away from the bounds, where the reflection leaves the increments alone)
    walk = series(disturbance("random_walk", [1.0], 0.1, 1.0, rng), 40000)[:, 0]
    inner = np.abs(walk[:-1]) < 0.5  # a 3.5-sigma step from there cannot reach a bound
    assert np.diff(walk)[inner].std() == pytest.approx(math.sqrt(DT / 0.1), rel=0.03)


def test_slip_factors():
    keep = series(slip_factors(0.1, 0.2, 0.1, np.random.default_rng(0)), 1000)
    assert keep.shape == (1000, 2)
    assert np.all((keep <= 0.9) & (keep >= 0.7))
    assert np.all(series(slip_factors(0.25, 0.0, 0.1, np.random.default_rng(0)), 10) == 0.75)


# ----------------------------------------------------------------------------- in the loop
def test_constant_slip_shortens_the_motion_the_encoders_overestimate(paper_robot, traj2):
    options = SimOptions(slip=0.25, encoder=WheelEncoder(100000))
    log = straight(paper_robot, traj2, Constant(v=0.2), options)
    t_end = log.t[-1]
    assert log.x[-1] == pytest.approx(0.75 * 0.2 * t_end, rel=1e-9)
    # the wheels turned the full commanded amount; odometry believes it
    r = paper_robot.base.wheel_radius
    assert log.wheel_angles[-1, 1] * r == pytest.approx(0.2 * t_end, rel=1e-9)
    assert log.est[-1, 0] == pytest.approx(0.2 * t_end, abs=1e-4)


def test_constant_disturbance_adds_to_the_velocity(paper_robot, traj2):
    options = SimOptions(disturbance=(0.05, 0.0), disturbance_kind="constant")
    log = straight(paper_robot, traj2, Constant(v=0.2), options)
    assert log.x[-1] == pytest.approx(0.25 * log.t[-1], rel=1e-9)
    assert np.all(log.v == 0.2)  # the log keeps the command


def test_joint_disturbance_and_rate_limit(paper_robot, traj2):
    controller = Constant(v=0.0, qdot=(2.0, -0.1))
    options = SimOptions(joint_rate_limit=0.5)
    log = straight(paper_robot, traj2, controller, options)
    np.testing.assert_allclose(np.diff(log.q[:, 0]), 0.5 * DT, rtol=1e-9)
    np.testing.assert_allclose(np.diff(log.q[:, 1]), -0.1 * DT, rtol=1e-9)
    dist = SimOptions(joint_disturbance=0.3, disturbance_kind="constant")
    log = straight(paper_robot, traj2, Constant(v=0.0, qdot=(0.0, 0.0)), dist)
    np.testing.assert_allclose(np.diff(log.q, axis=0), 0.3 * DT, rtol=1e-9)


def test_plant_wheel_speed_limit(paper_robot, traj2):
    log = straight(paper_robot, traj2, Constant(v=0.8), SimOptions(wheel_speed_limit=5.0))
    r = paper_robot.base.wheel_radius
    assert np.all(log.saturated[:-1])  # the last sample's command is not applied
    assert log.x[-1] == pytest.approx(5.0 * r * log.t[-1], rel=1e-9)


def test_zero_order_hold_calls_the_controller_every_control_period(paper_robot, traj2):
    controller = Constant(v=0.2)
    log = straight(paper_robot, traj2, controller, SimOptions(control_period=5 * DT))
    assert len(controller.seen) == math.ceil((log.steps + 1) / 5)
    np.testing.assert_allclose([s[0] for s in controller.seen], log.t[::5])


def test_tracker_period_must_equal_the_control_period(paper_robot, traj2):
    options = SimOptions(control_period=0.01)
    start = displaced_start(traj2.at(0.0), SCENARIOS["2"].initial_error)
    with pytest.raises(InvalidParameter, match="control_period"):
        simulate(paper_robot, SlidingModeTracker(paper_robot, period=DT), traj2, dt=DT,
                 initial_state=start, options=options)  # fmt: skip
    with pytest.raises(InvalidParameter, match="control_period.*whole number"):
        simulate(paper_robot, SlidingModeTracker(paper_robot, period=0.003), traj2, dt=DT,
                 initial_state=start, options=SimOptions(control_period=0.003))  # fmt: skip
    log = simulate(paper_robot, SlidingModeTracker(paper_robot, period=0.01), traj2, dt=DT,
                   initial_state=start, options=options)  # fmt: skip
    assert log.position_error[-1] < 1e-2  # still converges at 100 Hz
    assert np.all(log.v[:5] == log.v[0]) and log.v[5] != log.v[4]  # held for 5 steps
    assert log.meta["control_period"] == 0.01


def test_sensing_delay_shows_the_state_of_d_steps_ago(paper_robot, traj2):
    controller = Constant(v=0.2, w=0.3)
    log = straight(paper_robot, traj2, controller, SimOptions(sensing_delay=5 * DT))
    seen = np.array([s[1] for s in controller.seen])
    np.testing.assert_array_equal(seen[5:], log.x[:-5])
    np.testing.assert_array_equal(seen[:5], log.x[0])
    np.testing.assert_array_equal(log.est[:, 0], seen)


def test_encoder_noise_moves_the_estimate_and_is_seeded(paper_robot, traj2):
    clean = SimOptions(encoder=WheelEncoder(4096), seed=2)
    noisy = SimOptions(encoder=WheelEncoder(4096), encoder_noise=0.01, seed=2)
    base = straight(paper_robot, traj2, Constant(v=0.2, w=0.2), clean)
    first = straight(paper_robot, traj2, Constant(v=0.2, w=0.2), noisy)
    second = straight(paper_robot, traj2, Constant(v=0.2, w=0.2), noisy)
    np.testing.assert_array_equal(first.est, second.est)
    np.testing.assert_array_equal(first.x, base.x)  # the plant does not see the noise
    assert 1e-5 < np.abs(first.est[:, 2] - base.est[:, 2]).max() < 0.05


def test_a_fresh_seed_is_recorded_and_reproduces_the_run(paper_robot, traj2):
    options = SimOptions(disturbance=(0.05, 0.1), slip_spread=0.1, pose_noise=(1e-3, 0, 0))
    first = straight(paper_robot, traj2, Constant(v=0.2), options)
    seed = first.meta["seed"]
    assert isinstance(seed, int) and first.meta["options"]["slip_spread"] == 0.1
    again = straight(paper_robot, traj2, Constant(v=0.2), SimOptions(
        disturbance=(0.05, 0.1), slip_spread=0.1, pose_noise=(1e-3, 0, 0), seed=seed))  # fmt: skip
    np.testing.assert_array_equal(first.x, again.x)
    np.testing.assert_array_equal(first.est, again.est)


def test_each_perturbation_has_its_own_stream(paper_robot, traj2):
    """Adding pose noise does not change the disturbance the plant receives."""
    quiet = SimOptions(disturbance=(0.05, 0.1), seed=5)
    noisy = SimOptions(disturbance=(0.05, 0.1), pose_noise=(0.01, 0.01, 0.01), seed=5)
    first = straight(paper_robot, traj2, Constant(v=0.2), quiet)
    second = straight(paper_robot, traj2, Constant(v=0.2), noisy)
    np.testing.assert_array_equal(first.x, second.x)  # open loop: same plant motion


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"slip": 1.0}, "slip"),
        ({"slip": -0.1}, "slip"),
        ({"slip": 0.6, "slip_spread": 0.5}, "slip"),
        ({"encoder_noise": 0.1}, "encoder_noise"),
        ({"disturbance_kind": "gaussian"}, "disturbance_kind"),
        ({"disturbance_frequency": 0.0}, "disturbance_frequency"),
        ({"control_period": -1.0}, "control_period"),
        ({"sensing_delay": math.nan}, "sensing_delay"),
        ({"wheel_speed_limit": 0.0}, "wheel_speed_limit"),
        ({"joint_rate_limit": math.inf}, "joint_rate_limit"),
        ({"joint_disturbance": "big"}, "joint_disturbance"),
        ({"disturbance": (0.1,)}, "disturbance"),
        ({"pose_noise": (0.1, math.nan, 0.0)}, r"pose_noise\[1\]"),
        ({"seed": -3}, "seed"),
        ({"saturate_wheels": "yes"}, "saturate_wheels"),
        ({"encoder": 2048}, "encoder"),
    ],
)
def test_options_name_the_bad_field(changes, field):
    with pytest.raises(InvalidParameter, match=f"^{field}"):
        SimOptions(**changes)


def test_delay_must_be_whole_steps_and_runs_are_bounded(paper_robot, traj2):
    with pytest.raises(InvalidParameter, match="sensing_delay"):
        straight(paper_robot, traj2, Constant(), SimOptions(sensing_delay=0.0011))
    with pytest.raises(InvalidParameter, match="max_steps"):
        simulate(paper_robot, Constant(), traj2, dt=1e-9, duration=10.0)
