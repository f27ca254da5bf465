"""Collision avoidance in closed loop: the tracker, the CLI, the centralised team's pair rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from controllers.distance_limit import AvoidanceGains, CollisionAvoidance
from multi.centralised import CentralisedCoordinator
from multi.object_path import LinePath2, ObjectTrajectory
from multi.payload import Payload
from multi.team import Team
from wmm_pin.cli import main
from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.track import run_track
from wmm_pin.kinematics import body_velocity
from wmm_pin.proximity import shape_distance
from wmm_pin.resources import urdf_path
from wmm_pin.robot import WMM
from wmm_pin.state import Command

PILLAR = Path(__file__).resolve().parents[2] / "examples" / "pillar.toml"
D_S = 0.05


@pytest.fixture(scope="module")
def pillar_runs():
    """The Panda's 2 m line past the pillar, with and without avoidance (dt 0.02 s)."""
    runs = {}
    for avoid in (True, False):
        exp = experiment_from_dict(
            {
                "robot": {"arm": "panda"},
                "path": {"kind": "line"},
                "sim": {"dt": 0.02, "duration": 14.0},
                "collisions": {"scene": str(PILLAR), "avoidance": avoid},
            },
            "track",
        )
        runs[avoid] = run_track(exp)
    return runs


def test_the_pillar_is_avoided_and_hit_without_avoidance(pillar_runs):
    on, off = pillar_runs[True].metrics, pillar_runs[False].metrics
    assert on["collisions"] == 0 and on["min_obstacle_distance_m"] >= D_S - 1e-3
    assert off["collisions"] > 0 and off["min_obstacle_distance_m"] < 0.0


def test_the_run_is_unchanged_until_the_pillar_is_within_reach(pillar_runs):
    on, off = pillar_runs[True].log, pillar_runs[False].log
    series = on.meta["clearance"]
    times, distance = np.array(series["distance_t"]), np.array(series["obstacle_distance"])
    first = times[np.argmax(distance < 0.3 + 0.05)]  # a sample interval before any damper
    clear = on.t < first
    assert clear.sum() > 50
    np.testing.assert_allclose(on.ee_error[clear], off.ee_error[clear], atol=1e-9)


def test_scene_errors_on_the_command_line(tmp_path, capsys):
    bad = tmp_path / "scene.toml"
    bad.write_text('[[obstacles]]\nshape = "box"\nsize = [1, 0, 1]\nposition = [0, 0, 0]\n')
    for scene, words in (
        (bad, "collisions.scene: obstacles[0].size: every size must be positive"),
        (tmp_path / "none.toml", "collisions.scene: file not found"),
    ):
        assert main(["track", "--arm", "panda", "--path", "line", "--scene", str(scene)]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and words in lines[0], lines


def test_centralised_pair_rows_match_finite_differences():
    # two compact-arm robots side by side: the pair between their bases is one row over both
    robots = [WMM.mount(urdf_path("compact_arm")) for _ in range(2)]
    height = 0.5
    team = Team(robots, Payload.bar(0.9), ObjectTrajectory(LinePath2(1.0), height))
    gains = AvoidanceGains(influence_distance=1.0, max_pairs=4)
    limits = [CollisionAvoidance(r, None, gains) for r in robots]
    coordinator = CentralisedCoordinator(team, avoidance=limits)
    states = team.start
    coordinator.reset(states)
    coordinator.step(0.0, states)
    contacts = limits[0].contacts
    assert contacts and all(c.peer == 0 for c in contacts)
    first, nu = coordinator._pair_start, coordinator._xi
    block = coordinator._A[first : first + len(contacts), :nu]
    starts = coordinator._starts
    h = 1e-6
    for i, robot in enumerate(robots):
        config = robot.configuration(states[i])
        for k in range(robot.n_inputs):
            unit = np.zeros(robot.n_inputs)
            unit[k] = 1.0
            step = body_velocity(robot, Command(unit[0], unit[1], unit[2:])) * h
            moved = []
            for sign in (1.0, -1.0):
                placed = [limit.model for limit in limits]
                placed[i].state = None
                placed[i].update(robot.state(pin.integrate(robot.model, config, sign * step)))
                moved.append([
                    shape_distance(placed[0].shapes[c.own], placed[0].placement(c.own),
                                   placed[1].shapes[c.other], placed[1].placement(c.other))[0]
                    for c in contacts
                ])  # fmt: skip
                placed[i].state = None
                placed[i].update(states[i])
            rate = (np.array(moved[0]) - np.array(moved[1])) / (2.0 * h)
            np.testing.assert_allclose(block[:, starts[i] + k], rate, atol=1e-6)
    assert math.isfinite(float(coordinator._lower[first]))


def test_centralised_overlap_names_the_robots_of_the_pair(mounted_robots):
    # robot 1 overlaps robot 2 (its pairs count its peers from robot 2 on); robot 0, of
    # another kind, stands apart: the error names robot 2's shape, never robot 0's
    from multi.pair_rows import fill_pair_rows
    from wmm_pin.errors import CollisionError

    robots = [
        mounted_robots["panda"],
        WMM.mount(urdf_path("compact_arm")),
        mounted_robots["compact"],
    ]
    states = [
        robots[0].ready_state().replace(x=-3.0, y=0.0, phi=0.0),
        robots[1].ready_state().replace(x=0.0, y=0.0, phi=0.0),
        robots[2].ready_state().replace(x=0.5, y=0.0, phi=0.0),  # chassis 0.56 m long: overlap
    ]
    limits = [CollisionAvoidance(r) for r in robots]
    for i, limit in enumerate(limits):  # as the experiments set them
        limit.peers = [other.model for j, other in enumerate(limits) if j != i]
    n = [r.n_inputs for r in robots]
    starts = np.concatenate([[0], np.cumsum(n)]).tolist()
    rows = sum(limit.rows for limit in limits)
    with pytest.raises(CollisionError) as info:
        fill_pair_rows(
            limits, 0.5, states, starts, np.zeros((rows, starts[-1])), np.zeros(rows),
            np.zeros(starts[-1]),
        )  # fmt: skip
    assert info.value.pair.startswith(f"{robots[1].name}/")
    assert f"- {robots[2].name}/" in info.value.pair and robots[0].name not in info.value.pair
