"""The plant protocol: the kinematic plant against Pinocchio's integration, and the loop's use."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin import Command, InvalidParameter, InvalidState, State, WheelEncoder
from wmm_pin.kinematics import integrate
from wmm_pin.plant import KinematicPlant, Plant
from wmm_pin.scenarios import SCENARIOS
from wmm_pin.sim import SimOptions, StepRecord, simulate
from wmm_pin.trajectory import PostureTrajectory


def random_command(robot, rng, scale=1.0):
    return Command(
        rng.uniform(-0.5, 0.5) * scale,
        rng.uniform(-2.0, 2.0) * scale,
        rng.uniform(-1, 1, robot.n_arm),
    )


def test_is_a_plant(any_robot):
    assert isinstance(KinematicPlant(any_robot), Plant)


def test_a_step_is_pinocchio_integration_on_the_manifold(any_robot, rng):
    """One step of the plant against ``pin.integrate`` of (v, 0, w, qdot) dt from the same state
    (``kinematics.integrate``, whose base translation is the exact SE(2) arc)."""
    plant = KinematicPlant(any_robot, SimOptions(saturate_wheels=False))
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(-1.0, 1.0, any_robot.n_arm)
        state = State(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi), q)
        plant.reset(state)
        command = random_command(any_robot, rng)
        dt = rng.uniform(1e-4, 0.05)
        ours = plant.step(command, dt)
        theirs = integrate(any_robot, state, command, dt)
        worst = max(
            worst,
            abs(ours.x - theirs.x),
            abs(ours.y - theirs.y),
            abs(ours.phi - theirs.phi),
            float(np.abs(ours.q - theirs.q).max(initial=0.0)),
        )
    assert worst < 1e-12


def test_saturation_goes_through_the_base_and_the_wheels_turn_by_their_speeds(paper_robot):
    plant = KinematicPlant(paper_robot)
    plant.reset(paper_robot.ready_state())
    base = paper_robot.base
    command = Command(3.0, 1.0, np.zeros(2))  # 75 rad/s on a wheel limited to 30
    plant.step(command, 0.01)
    applied = plant.applied
    assert applied.saturated
    assert (applied.v, applied.w) == pytest.approx(base.saturate(3.0, 1.0))
    assert (applied.wheel_left, applied.wheel_right) == pytest.approx(
        base.wheel_speeds(applied.v, applied.w)
    )
    assert max(abs(applied.wheel_left), abs(applied.wheel_right)) == pytest.approx(30.0)
    assert plant.wheel_angles == pytest.approx(
        (applied.wheel_left * 0.01, applied.wheel_right * 0.01)
    )


def test_odometry_is_what_the_plant_measures(paper_robot):
    plant = KinematicPlant(paper_robot, SimOptions(encoder=WheelEncoder(1 << 20)))
    start = paper_robot.ready_state()
    plant.reset(start)
    for _ in range(200):
        plant.step(Command(0.3, 0.5, np.zeros(2)), 0.005)
    seen, truth = plant.measure(), plant.state
    assert seen is not truth and np.array_equal(seen.q, truth.q)
    resolution = 2 * math.pi / (1 << 20) * paper_robot.base.wheel_radius
    assert math.hypot(seen.x - truth.x, seen.y - truth.y) < 400 * resolution


def test_bad_commands_are_named(paper_robot):
    plant = KinematicPlant(paper_robot)
    plant.reset(paper_robot.ready_state())
    with pytest.raises(InvalidState, match="^command.qdot"):
        plant.step(Command(0.1, 0.0, np.zeros(3)), 0.01)
    with pytest.raises(InvalidState, match="^command"):
        plant.step(Command.trusted(math.inf, 0.0, np.zeros(2)), 0.01)


def test_simulate_takes_a_plant_and_hands_every_sample_to_the_observers(paper_robot):
    scen = SCENARIOS["2"]
    trajectory = PostureTrajectory(paper_robot, scen.start, scen.goal)
    options = SimOptions(disturbance=(0.02, 0.05), seed=4)
    records: list[StepRecord] = []
    tracker = SlidingModeTracker(paper_robot, period=0.01)
    log = simulate(
        paper_robot,
        tracker,
        trajectory,
        plant=KinematicPlant(paper_robot, options),
        dt=0.01,
        duration=2.0,
        observers=[records.append],
    )
    assert [r.k for r in records] == list(range(log.steps + 1))
    np.testing.assert_allclose([r.t for r in records], log.t)
    np.testing.assert_array_equal([r.state.x for r in records], log.x)
    assert log.meta["plant"] == "kinematic" and log.meta["seed"] == 4
    again = simulate(
        paper_robot, SlidingModeTracker(paper_robot, period=0.01), trajectory,
        options=options, dt=0.01, duration=2.0,
    )  # fmt: skip
    np.testing.assert_array_equal(again.x, log.x)  # the default plant is the same plant
    with pytest.raises(InvalidParameter, match="^options"):
        simulate(paper_robot, tracker, trajectory, plant=KinematicPlant(paper_robot),
                 options=options, dt=0.01)  # fmt: skip
