"""The team's plant: one kinematic plant per robot (the single robot's, every perturbation
included) and the spring-held object."""

from __future__ import annotations

import numpy as np
import pytest

from multi import (
    DecentralisedCoordinator,
    InvalidTeam,
    KinematicTeamPlant,
    LinePath2,
    ObjectTrajectory,
    Payload,
    Team,
    TeamPlant,
    simulate_team,
    team_metrics,
)
from wmm_pin import WMM, Command, WheelEncoder
from wmm_pin.kinematics import ee_position
from wmm_pin.plant import KinematicPlant
from wmm_pin.sim import SimOptions


@pytest.fixture(scope="module")
def team():
    robots = [WMM.mount("compact_arm", max_wheel_speed=4.8) for _ in range(2)]
    height = float(ee_position(robots[0], robots[0].ready_state())[2])
    return Team(robots, Payload.bar(1.2), ObjectTrajectory(LinePath2(1.0), height=height))


PERTURBED = SimOptions(slip=0.05, disturbance=(0.02, 0.05), encoder=WheelEncoder(2048))


def test_each_robot_is_a_kinematic_plant_with_its_own_stream(team, rng):
    plant = KinematicTeamPlant(team, PERTURBED, seed=11)
    assert isinstance(plant, TeamPlant)
    plant.reset(team.start)
    children = np.random.default_rng(11).spawn(team.size)
    lone = [KinematicPlant(r, PERTURBED) for r in team.robots]
    for single, state, child in zip(lone, team.start, children, strict=True):
        single.reset(state, child)
    for _ in range(50):
        commands = [
            Command(rng.uniform(0, 0.3), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5, r.n_arm))
            for r in team.robots
        ]
        plant.step(commands, 0.01)
        for single, command in zip(lone, commands, strict=True):
            single.step(command, 0.01)
    for member, single in zip(plant.robots, lone, strict=True):
        assert member.state == single.state
        assert member.measure() == single.measure()
    # the two robots drew different perturbations
    assert plant.robots[0].measure().x - plant.robots[0].state.x != pytest.approx(
        plant.robots[1].measure().x - plant.robots[1].state.x
    )


def test_the_object_sits_where_the_springs_balance(team):
    plant = KinematicTeamPlant(team)
    moved = [s.replace(x=s.x + dx) for s, dx in zip(team.start, (0.01, -0.02), strict=True)]
    plant.reset(moved)
    obj = plant.object_state()
    forces = np.array(obj.forces)
    np.testing.assert_allclose(forces.sum(axis=0), 0.0, atol=1e-9)  # internal forces only
    assert obj.grasp_distance_deviation == pytest.approx(0.03, abs=1e-9)  # the bar is 1.2 m
    assert obj.stretch[0] == pytest.approx(obj.stretch[1])


def test_options_per_robot_are_checked(team):
    with pytest.raises(InvalidTeam, match="^options"):
        KinematicTeamPlant(team, [SimOptions()])
    with pytest.raises(InvalidTeam, match="^control_period"):
        KinematicTeamPlant(team, [SimOptions(control_period=0.02), SimOptions()])


def test_a_perturbed_team_run_is_seeded_and_differs_from_the_clean_one(team):
    def run(options):
        return simulate_team(team, DecentralisedCoordinator(team), options=options, dt=0.01,
                             duration=2.0)  # fmt: skip

    clean = run(None)
    seeded = SimOptions(slip=0.05, disturbance=(0.02, 0.05), encoder=WheelEncoder(2048), seed=3)
    first = run([seeded, SimOptions(slip_spread=0.1)])  # the first robot's seed seeds the team
    again = run([seeded, SimOptions(slip_spread=0.1)])
    assert first.meta["seed"] == 3
    for one, other in zip(first.robots, again.robots, strict=True):
        np.testing.assert_array_equal(one.x, other.x)
    assert not np.array_equal(first.robots[0].x, clean.robots[0].x)
    # robot 0 fed odometry: what it was given differs from the truth; robot 1 saw the truth
    assert np.abs(first.robots[0].est[:, 0] - first.robots[0].x).max() > 1e-5
    np.testing.assert_array_equal(first.robots[1].est[:, 0], first.robots[1].x)
    assert team_metrics(first)["object_max_pos_error_m"] < 0.05
