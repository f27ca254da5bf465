"""One way to name a robot and its options everywhere: Python, flags, ``[robot]`` keys."""

from __future__ import annotations

import json

import pytest

from tests.real_robots import REAL_ROBOTS
from wmm_pin import FrameNotFound, URDFNotFound, urdf_path
from wmm_pin.arms import resolve_robot
from wmm_pin.cli import main
from wmm_pin.errors import InvalidTeam
from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.robots import build_robot
from wmm_pin.experiments.schema import ROBOT_OPTIONS, TEAM
from wmm_pin.experiments.team import build_robots
from wmm_pin.robot import WMM

HUSKY = next(r for r in REAL_ROBOTS if r.key == "husky_ur5")


def test_every_from_urdf_option_is_a_robot_key():
    import inspect

    keywords = set(inspect.signature(WMM.from_urdf).parameters) - {"cls", "path"}
    assert {k.name for k in ROBOT_OPTIONS} == keywords
    team_keys = set(TEAM.section("robot").names)
    assert keywords - team_keys == {"max_wheel_speed"}  # a team's is team.max_wheel_speed


def test_one_resolver_for_paths_shipped_and_example_robot_data_names(tmp_path):
    shipped = urdf_path("paper_wmm")
    assert resolve_robot("paper_wmm") == resolve_robot("paper_wmm.urdf") == shipped.resolve()
    assert resolve_robot(str(shipped)) == shipped.resolve()
    assert resolve_robot("tiago").name == "tiago.urdf"
    with pytest.raises(URDFNotFound):
        resolve_robot(str(tmp_path / "none.urdf"))
    with pytest.raises(FrameNotFound, match="valid robots: .*paper_wmm"):
        resolve_robot("no_such_robot")


def test_a_track_file_takes_every_robot_option():
    robot_table = {
        "urdf": str(HUSKY.file),
        "ee_frame": "ur5_arm_tool0",
        "left_wheels": list(HUSKY.left),
        "right_wheels": list(HUSKY.right),
        "wheel_radius": 0.17,
        "max_wheel_speed": 6.0,
        "track_multiplier": 1.875,
        "locked": {"ur5_arm_wrist_3_joint": 0.5},
    }
    robot = build_robot(experiment_from_dict({"robot": robot_table, "path": {}}, "track"))
    assert len(robot.wheels) == 4 and robot.base.wheel_radius == 0.17
    assert robot.base.max_wheel_speed == 6.0
    assert robot.base.half_track == pytest.approx(1.875 * 0.2854)
    assert robot.locked["ur5_arm_wrist_3_joint"] == 0.5 and robot.n_arm == 5
    named = build_robot(experiment_from_dict({"robot": {"urdf": "paper_wmm"}}, "track"))
    assert named.ee_frame == "ee_link"


@pytest.mark.parametrize(
    ("table", "field"),
    [
        ({"wheel_joints": ["front_left_wheel_joint", "rear_right_wheel_joint"]}, None),
        ({"left_wheels": ["front_left_wheel_joint"]}, "robot.right_wheels"),
        ({"left_wheels": ["nope"], "right_wheels": ["front_right_wheel_joint"]},
         "robot.left_wheels"),
        ({"locked": {"ur5_arm_elbow_joint": 9.0}}, "robot.locked"),
    ],
)  # fmt: skip
def test_bad_robot_options_name_their_key(table, field):
    from wmm_pin.errors import InvalidParameter, WheelsOffAxle

    exp = experiment_from_dict({"robot": {"urdf": str(HUSKY.file), **table}}, "track")
    with pytest.raises((InvalidParameter, WheelsOffAxle)) as info:
        build_robot(exp)
    if field is None:
        assert isinstance(info.value, WheelsOffAxle)
    else:
        assert info.value.field.startswith(field)


def test_a_team_of_complete_robots_with_their_options():
    tables = {
        "robot": {"urdf": str(HUSKY.file), "track_multiplier": 1.875},
        "team": {"robots": 2, "max_wheel_speed": [4.0, 5.0]},
    }
    robots = build_robots(experiment_from_dict(tables, "team"))
    assert [len(r.wheels) for r in robots] == [4, 4]
    assert [r.base.max_wheel_speed for r in robots] == [4.0, 5.0]
    assert robots[0].base.half_track == pytest.approx(1.875 * 0.2854)
    with pytest.raises(InvalidTeam, match=r"team\.arm: not with robot\.urdf"):
        experiment_from_dict({**tables, "team": {"robots": 2, "arm": "panda"}}, "team")


def test_team_flags_name_every_member_robot(tmp_path, capsys):
    out = tmp_path / "team.json"
    argv = ["team", "--robot", "paper_wmm", "--robots", "2", "--payload", "bar", "--path",
            "line", "--dt", "0.01", "--duration", "1", "--wheel-radius", "0.05"]  # fmt: skip
    assert main([*argv, "--json", str(out)]) == 0
    assert json.loads(out.read_text())["object_final_pos_error_m"] < 1e-3
    assert "2 x paper_wmm bar line" in capsys.readouterr().out
    assert main([*argv, "--arm", "panda"]) == 2
    assert "--arm: not with robot.urdf" in capsys.readouterr().err


def test_view_rebuilds_the_robot_of_the_logged_experiment(tmp_path, capsys):
    """A mounted arm's log names no URDF file: the view builds it from the logged [robot]."""
    log = tmp_path / "run.npz"
    argv = ["track", "--arm", "compact_arm", "--path", "line", "--duration", "0.2"]
    assert main([*argv, "--log", str(log)]) == 0
    page = tmp_path / "run.html"
    assert main(["view", str(log), "--html", str(page)]) == 0
    assert page.stat().st_size > 0 and "wrote" in capsys.readouterr().out
