"""Team start-up: every end effector on its grasp; bad team input gives a clear error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multi import (
    DuplicateGrasp,
    EmptyTeam,
    GraspOutOfReach,
    InvalidTeam,
    ObjectTrajectory,
    Payload,
    SCurvePath,
    Team,
)
from wmm_pin import WMM, UnreachableTarget, WmmError, urdf_path
from wmm_pin.kinematics import ee_position


@pytest.fixture(scope="module")
def mixed():
    return [WMM.mount("panda"), WMM.mount("ur5"), WMM.mount(urdf_path("compact_arm"))]


def _trajectory(height):
    return ObjectTrajectory(SCurvePath(5.0, 0.6), height)


@pytest.mark.parametrize("height", [0.45, 0.6])
def test_every_end_effector_starts_on_its_grasp(mixed, height):
    team = Team(mixed, Payload.plate(0.6, 3), _trajectory(height))
    points = team.grasp_points(team.trajectory.start_pose())
    for robot, state, point in zip(team.robots, team.start, points, strict=True):
        np.testing.assert_allclose(ee_position(robot, state), point, atol=1e-6)
        assert state.phi == pytest.approx(0.0)  # the path leaves along +x
        assert np.all(state.q >= robot.q_lower) and np.all(state.q <= robot.q_upper)


def test_paper_robot_joins_when_the_height_fits(mixed):
    paper = WMM.paper()
    height = float(ee_position(paper, paper.neutral_state())[2])
    team = Team([paper, mixed[0]], Payload.bar(), _trajectory(height))
    np.testing.assert_allclose(
        ee_position(paper, team.start[0]), team.grasp_points(team.trajectory.start_pose())[0],
        atol=1e-9,
    )  # fmt: skip
    with pytest.raises(GraspOutOfReach, match=r"grasps\[back\]") as info:
        Team([paper, mixed[0]], Payload.bar(), _trajectory(height + 0.2))
    assert isinstance(info.value, UnreachableTarget)


def test_zero_robots(mixed):
    with pytest.raises(EmptyTeam, match="robots") as info:
        Team([], Payload.plate(), _trajectory(0.5))
    assert info.value.field == "robots"
    assert isinstance(info.value, WmmError)


def test_two_robots_on_one_grasp(mixed):
    with pytest.raises(DuplicateGrasp, match="robots 0 and 2 both hold grasp 'g1'") as info:
        Team(mixed, Payload.plate(0.6, 3), _trajectory(0.5), assignment=["g1", 0, "g1"])
    assert info.value.field == "assignment"


def test_grasp_out_of_reach(mixed):
    team = Team(mixed, Payload.plate(0.6, 3), _trajectory(0.5))
    far = [team.start[0].replace(x=team.start[0].x - 3.0), *team.start[1:]]
    with pytest.raises(GraspOutOfReach, match=r"grasps\[g0\]") as info:
        Team(mixed, Payload.plate(0.6, 3), _trajectory(0.5), initial_states=far)
    assert info.value.field == "grasps[g0]"
    with pytest.raises(GraspOutOfReach, match=r"grasps\[g0\].*height 3"):
        Team(mixed, Payload.plate(0.6, 3), _trajectory(3.0))


def test_more_robots_than_grasps_and_bad_sizes(mixed):
    with pytest.raises(InvalidTeam, match="3 robots but the payload has only 2 grasps"):
        Team(mixed, Payload.bar(), _trajectory(0.5))
    with pytest.raises(InvalidTeam, match="headings"):
        Team(mixed, Payload.plate(0.6, 3), _trajectory(0.5), headings=[0.0])
    with pytest.raises(InvalidTeam, match="assignment"):
        Team(mixed, Payload.plate(0.6, 3), _trajectory(0.5), assignment=[0, 1, 7])


def test_displaced_start_moves_the_bases(mixed):
    team = Team(mixed, Payload.plate(0.6, 3), _trajectory(0.5), headings=math.pi / 2)
    moved = team.displaced([[0.02, 0.0], [0.0, 0.02], [-0.02, 0.0]])
    for a, b, robot in zip(team.start, moved, team.robots, strict=True):
        assert a.phi == pytest.approx(math.pi / 2)
        shift = ee_position(robot, b) - ee_position(robot, a)
        assert np.linalg.norm(shift) == pytest.approx(0.02)


def test_grasps_that_leave_the_heading_free_are_refused(mixed):
    """One ball grasp, or two above one another, let the object turn about them: the object's
    pose estimate (the springs' fit) has no heading, and a run drifted by the radius times the
    path's turn (0.849 m for one robot on the 0.6 m plate through the S-curve's 90 degrees)."""
    from multi import Grasp

    with pytest.raises(InvalidTeam, match="heading unknown") as info:
        Team(mixed[:1], Payload.plate(0.6, 3), _trajectory(0.5))
    assert info.value.field == "robots"
    stacked = Payload("box", (0.2, 0.2, 0.4), (Grasp("low", (0.1, 0.0, -0.1)),
                                              Grasp("high", (0.1, 0.0, 0.1))))  # fmt: skip
    with pytest.raises(InvalidTeam, match="heading unknown"):
        Team(mixed[:2], stacked, _trajectory(0.5))
