"""A team's object and the obstacles: measured in every run, refused up front with avoidance.

The dampers hold the robots off the obstacles, not the object, whose path is given: a path
through an obstacle is a named error when avoidance is on, and without avoidance the overlap is
measured (``min_object_distance_m``) and counted in ``collisions``. The box distances are
checked against closed forms, the sampled poses against the trajectory's own ``at``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from controllers.distance_limit import CollisionAvoidance
from multi.centralised import CentralisedCoordinator
from multi.decentralised import DecentralisedCoordinator
from multi.object_path import LinePath2, ObjectTrajectory, SCurvePath
from multi.payload import Payload
from multi.team import Team
from wmm_pin import WMM, urdf_path
from wmm_pin.cli import main
from wmm_pin.errors import InvalidTeam
from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.team import run_team
from wmm_pin.proximity import Obstacles, box_distances
from wmm_pin.scene import Obstacle, Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: The plate's extents (Payload.plate(): a square of side 1.2 m, 2 cm thick).
PLATE = (1.2, 1.2, 0.02)
#: The tall pillar the team example had till the object was measured: the plate's path runs
#: 36 mm into it (a base 26 mm).
TALL_PILLAR = '[[obstacles]]\nshape = "cylinder"\nsize = [0.1, 1.2]\nposition = [1.7, -0.52, 0.6]\n'


@pytest.mark.parametrize(
    ("obstacle", "yaw", "expected"),
    [
        (Obstacle("cylinder", (0.1, 1.2), (1.0, 0.0, 0.6)), 0.0, 1.0 - 0.1 - 0.6),
        # turned 45 deg: the corner, 0.6 sqrt(2) from the centre, points at the pillar
        (Obstacle("cylinder", (0.1, 1.2), (1.0, 0.0, 0.6)), math.pi / 4, 0.9 - 0.6 * math.sqrt(2)),
        # a low box under the plate (top at 0.5 m, the plate's underside at 0.74 m)
        (Obstacle("box", (0.2, 0.2, 0.5), (0.3, 0.2, 0.25)), 0.3, 0.74 - 0.5),
        # the plate's edge 3 cm inside a wall
        (Obstacle("box", (0.1, 2.0, 1.0), (0.6 + 0.05 - 0.03, 0.0, 0.5)), 0.0, -0.03),
    ],
)
def test_box_distances_are_the_closed_forms(obstacle, yaw, expected):
    far = Obstacle("box", (0.1, 0.1, 0.1), (9.0, 9.0, 0.05))
    distances, closest = box_distances(
        PLATE, np.array([[0.0, 0.0, 0.75, yaw]]), Obstacles(Scene((far, obstacle)))
    )
    assert distances[0] == pytest.approx(expected, abs=1e-6)
    assert closest[0] == 1


def test_box_distances_without_obstacles_are_infinite():
    distances, closest = box_distances(PLATE, np.zeros((3, 4)), None)
    assert np.isinf(distances).all() and (closest == -1).all()


def test_the_object_poses_are_the_trajectory_s_at_its_nominal_timing():
    trajectory = ObjectTrajectory(SCurvePath(4.0, 1.0), 0.75)
    times, poses = trajectory.poses(spacing=0.01)
    assert times[0] == 0.0 and times[-1] == pytest.approx(trajectory.duration)
    for k in range(0, len(times), 37):
        np.testing.assert_allclose(poses[k], trajectory.at(times[k], times[k]).pose, atol=1e-12)
    steps = np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1)
    assert steps.max() <= 0.01 + 1e-9


def _team_through(obstacle: Obstacle) -> tuple[Team, list[CollisionAvoidance]]:
    """Two compact arms carrying a 1.2 m bar 2 m along x, and their dampers with ``obstacle``."""
    robot = WMM.mount(urdf_path("compact_arm"))
    team = Team([robot, robot], Payload.bar(1.2, mass=2.0), ObjectTrajectory(LinePath2(2.0), 0.5))
    limits = [CollisionAvoidance(r, Scene((obstacle,))) for r in team.robots]
    for i, limit in enumerate(limits):
        limit.peers = [other.model for j, other in enumerate(limits) if j != i]
    return team, limits


@pytest.mark.parametrize("coordinator", [DecentralisedCoordinator, CentralisedCoordinator])
def test_an_object_path_through_an_obstacle_is_refused_with_avoidance(coordinator):
    """A post in the bar's way, lower than the robots' arms reach, at x = 1 m: the bar meets it
    at t where its front end (0.6 m ahead of its centre) reaches it."""
    post = Obstacle("cylinder", (0.05, 0.6), (1.0, 0.0, 0.3), name="post")
    team, limits = _team_through(post)
    with pytest.raises(InvalidTeam, match=r"^path: the object's path runs through 'post' from t ="):
        coordinator(team, avoidance=limits)
    for limit in limits:
        limit.enabled = False
    coordinator(team, avoidance=limits)  # without avoidance nothing is refused (it is measured)


def test_the_cli_refuses_it_in_one_line(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(TALL_PILLAR + 'name = "pillar"\n')
    argv = ["team", "--robots", "3", "--payload", "plate", "--path", "s-curve", "--scene",
            str(scene)]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wmm: error: path: the object's path runs through")
    assert "'pillar' from t = 4.96 s (by up to 36 mm" in err[0]


def test_without_avoidance_the_object_s_overlap_is_measured_and_counted(tmp_path):
    """The tall pillar: the plate goes into it (coal, on the logged object poses)."""
    scene = tmp_path / "scene.toml"
    scene.write_text(TALL_PILLAR)
    exp = experiment_from_dict(
        {
            "team": {"robots": 3, "arm": "panda"},
            "payload": {"kind": "plate"},
            "path": {"kind": "s-curve"},
            "sim": {"dt": 0.02, "duration": 8.0},
            "collisions": {"scene": str(scene), "avoidance": False},
        },
        "team",
    )
    result = run_team(exp)
    f = result.metrics
    # the closed form in the plane (the pillar spans the plate's height): the pillar's centre in
    # the plate's frame, its distance to the plate's square (the centre stays outside it), less
    # the pillar's radius
    x, y, _, psi = result.log.object.pose.T
    dx, dy = 1.7 - x, -0.52 - y
    local = np.abs(np.stack([np.cos(psi) * dx + np.sin(psi) * dy,
                             -np.sin(psi) * dx + np.cos(psi) * dy]))  # fmt: skip
    assert (local.max(axis=0) > 0.6).all()
    distances = np.linalg.norm(np.maximum(local - 0.6, 0.0), axis=0) - 0.1
    assert f["min_object_distance_m"] == pytest.approx(float(distances.min()), abs=1e-6)
    assert -0.05 < f["min_object_distance_m"] < -0.02
    assert f["collisions"] >= int((distances < 0.0).sum()) > 0
    assert result.log.meta["clearance"]["object_distance"] is not None


def test_a_pose_that_is_not_finite_is_not_clear():
    scene = Obstacles(Scene((Obstacle("cylinder", (0.1, 1.0), (1.0, 0.0, 0.5)),)))
    poses = np.array([[np.nan, 0.0, 0.75, 0.0], [0.0, 0.0, 0.75, 0.0]])
    distances, _ = box_distances(PLATE, poses, scene)
    assert np.isnan(distances[0]) and distances[1] == pytest.approx(1.0 - 0.1 - 0.6, abs=1e-6)


def test_every_enabled_robot_s_scene_is_checked():
    """Robot 0 sees no obstacle on the bar's way, robot 1 a post on it: refused."""
    post = Obstacle("cylinder", (0.05, 0.6), (1.0, 0.0, 0.3), name="post")
    team, limits = _team_through(post)
    clear = CollisionAvoidance(
        team.robots[0], Scene((Obstacle("box", (0.1, 0.1, 0.1), (9.0, 9.0, 0.05)),))
    )
    clear.peers = limits[0].peers
    with pytest.raises(InvalidTeam, match="runs through 'post'"):
        DecentralisedCoordinator(team, avoidance=[clear, limits[1]])


@pytest.fixture(scope="module")
def team_example_runs():
    """examples/team_obstacles.toml with and without avoidance (kinematic, dt 0.02 s)."""
    runs = {}
    for avoid in (True, False):
        exp = experiment_from_dict(
            {
                "team": {"robots": 3, "arm": "panda"},
                "payload": {"kind": "plate"},
                "path": {"kind": "s-curve"},
                "sim": {"dt": 0.02},
                "collisions": {"scene": str(EXAMPLES / "team_obstacles.toml"), "avoidance": avoid},
            },
            "team",
        )
        runs[avoid] = run_team(exp).metrics
    return runs


def test_the_team_example_is_clear_with_avoidance_and_collides_without(team_example_runs):
    on, off = team_example_runs[True], team_example_runs[False]
    assert on["collisions"] == 0
    for key in ("min_obstacle_distance_m", "min_robot_distance_m", "min_object_distance_m"):
        assert on[key] >= 0.05 - 1e-3, key
    assert off["collisions"] > 0 and off["min_obstacle_distance_m"] < 0.0
    assert off["min_object_distance_m"] > 0.05  # the plate passes over both obstacles
