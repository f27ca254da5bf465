"""The crashes the hostile-input suite found, kept as plain regression tests."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from controllers.sliding_mode import SlidingModeGains
from wmm_pin import (
    WMM,
    Command,
    InfeasibleTrajectory,
    InvalidParameter,
    WmmError,
    urdf_path,
)
from wmm_pin.experiments import experiment_from_dict, load_experiment, run_experiment
from wmm_pin.scenarios import SCENARIOS
from wmm_pin.sim import SimOptions, SimulationError, simulate
from wmm_pin.sweep import Sweep
from wmm_pin.trajectory import PostureTrajectory

SHORT = {"dt": 0.002, "duration": 0.02}


def test_a_joint_named_like_a_link():
    """Pinocchio's frames share one namespace: the link's frame is the one meant."""
    text = (
        urdf_path("paper_wmm").read_text().replace('joint name="ee_joint"', 'joint name="ee_link"')
    )
    robot = WMM.from_urdf_string(text)
    assert robot.ee_frame == "ee_link" and robot.n_arm == 2
    assert robot.model.frames[robot.ee_frame_id].type == pin.FrameType.BODY


@pytest.mark.parametrize(
    ("tables", "field"),
    [
        ({"robot": {"urdf": math.nan}}, "robot.urdf"),
        ({"robot": {"half_track": "wide"}}, "robot.half_track"),
        ({"scenario": {"name": [2]}}, "scenario.name"),
        ({"sim": {"control_period": 1e308}}, "sim.control_period"),
    ],
)
def test_experiment_values_of_the_wrong_kind(tables, field):
    with pytest.raises(InvalidParameter, match=f"^{field}"):
        experiment_from_dict(tables)


def test_huge_half_track_is_an_infeasible_trajectory():
    with pytest.raises(InvalidParameter, match="^robot.half_track: must be within 1e"):
        experiment_from_dict({"robot": {"half_track": 1e308}, "sim": SHORT})  # issue 11
    exp = experiment_from_dict({"robot": {"half_track": 1e9}, "sim": SHORT})
    with pytest.raises(InfeasibleTrajectory):
        run_experiment(exp)


def test_a_nan_command_with_encoders_stops_the_run_with_its_log(paper_robot):
    class Broken:
        diagnostic_names = ()

        def reset(self, state, reference):
            pass

        def command(self, t, state, reference):
            return Command.trusted(0.1, math.nan if t > 0.005 else 0.0, np.zeros(2))

    traj = PostureTrajectory(paper_robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)
    options = SimOptions(encoder=__import__("wmm_pin").WheelEncoder(2048))
    with pytest.raises(SimulationError, match="command: is non-finite") as info:
        simulate(paper_robot, Broken(), traj, dt=0.002, duration=0.1, options=options)
    # the log holds the samples before the bad command (t = 0, 2, 4 ms)
    assert info.value.log.steps == 2 and np.all(np.isfinite(info.value.log.est))


def test_huge_durations_and_periods_are_refused(paper_robot):
    traj = PostureTrajectory(paper_robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)
    from controllers.sliding_mode import SlidingModeTracker

    tracker = SlidingModeTracker(paper_robot)
    with pytest.raises(InvalidParameter, match="^duration"):
        simulate(paper_robot, tracker, traj, duration=1e308)
    with pytest.raises(InvalidParameter, match="^control_period"):
        simulate(paper_robot, tracker, traj, options=SimOptions(control_period=1e308))


def test_sweep_ranges_with_negative_zero_and_too_many_runs():
    sweep = Sweep.build({}, ranges={"sim.disturbance": [[0.0, -0.0], [0.0, 0.1]]})
    assert sweep.runs[0].params["sim.disturbance"][0] == 0.0
    with pytest.raises(InvalidParameter, match="^samples"):
        Sweep.build({}, samples=10**20)


def test_names_of_the_wrong_type():
    with pytest.raises(InvalidParameter, match="^heading_term"):
        SlidingModeGains(heading_term=np.array([1.0, math.inf]))
    with pytest.raises(InvalidParameter, match="^disturbance_kind"):
        SimOptions(disturbance_kind=np.array([1.0, math.inf]))
    assert issubclass(InvalidParameter, WmmError)


@pytest.fixture(scope="module")
def paper_robot():
    return WMM.paper()


@pytest.mark.parametrize(
    ("limits", "message"),
    [
        ({"v_max": 1e-300}, "would last"),
        ({"w_max": 1e-300}, "would last"),
        ({"a_max": 1e-300}, "no positive speed"),
        ({"j_max": 1e-300}, "no positive speed"),
    ],
)
def test_vanishing_limits_are_infeasible(limits, message):
    exp = experiment_from_dict({"scenario": {"name": "2"}, "limits": limits, "sim": SHORT})
    with pytest.raises(InfeasibleTrajectory, match=message):
        run_experiment(exp)


def test_a_team_of_too_many_robots(tmp_path):
    from wmm_pin.errors import InvalidTeam
    from wmm_pin.experiments.schema import MAX_ROBOTS

    path = tmp_path / "team.toml"
    path.write_text("[team]\nrobots = 99999999999999999999\n")
    with pytest.raises(InvalidTeam, match=f"^team.robots: must be from 2 to {MAX_ROBOTS}, got 1e"):
        load_experiment(path)


@pytest.mark.parametrize("name", ["two&#10;lines", "x" * 201, "tab&#9;bed"])
def test_a_robot_name_of_several_lines_or_too_long_is_refused(name):
    """Messages and the viewer show the robot's name unquoted: one printable line only."""
    from wmm_pin import WMM, urdf_path
    from wmm_pin.errors import InvalidURDF

    text = urdf_path("paper_wmm").read_text().replace('name="paper_wmm"', f'name="{name}"', 1)
    with pytest.raises(InvalidURDF, match="the robot's name must be one printable line") as error:
        WMM.from_urdf_string(text, "ee_link")
    assert "two" not in str(error.value) and "xxx" not in str(error.value)
