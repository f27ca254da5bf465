"""Experiments from Python: load_experiment / run_experiment of every kind, the robot table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_pin import WMM, InvalidParameter, urdf_path
from wmm_pin.experiments import (
    Result,
    experiment_from_dict,
    load_experiment,
    run_experiment,
    run_point,
)
from wmm_pin.experiments.robots import build_robot, start_state
from wmm_pin.kinematics import ee_position
from wmm_pin.log import Log
from wmm_pin.scenarios import scenario


def test_a_scenario_file_runs_from_python(tmp_path):
    path = tmp_path / "exp.toml"
    path.write_text('[scenario]\nname = "2"\n[sim]\ndt = 0.002\nduration = 1.0\nseed = 4\n')
    result = run_experiment(load_experiment(path))
    assert isinstance(result, Result) and isinstance(result.log, Log)
    assert result.robot.name == "paper_wmm" and result.robots == (result.robot,)
    assert result.metrics["steps"] == 500  # 1 s at 2 ms
    # Table 2's initial error is the largest error of the run (the base converges from it)
    assert result.metrics["max_pos_error_m"] == pytest.approx(
        math.hypot(*scenario("2").initial_error[:2]), rel=1e-9
    )
    assert result.log.meta["seed"] == 4 and result.log.meta["scenario"] == "2"
    assert result.log.meta["experiment"] == load_experiment(path).tables()


def test_postures_and_robot_overrides_reach_the_run():
    start = {"ee": [0.9, 0.0], "phi": 0.0, "q": [0.0, 0.3, -0.5, 0.0]}
    goal = {"ee": [1.5, 0.4], "phi": 0.3, "q": [0.4, -0.2, 0.6, 1.0]}
    exp = experiment_from_dict({
        "robot": {"urdf": str(urdf_path("spatial_wmm")), "ee_frame": "tool", "half_track": 0.05},
        "start": start, "goal": goal, "sim": {"dt": 0.005, "duration": 0.5},
    })  # fmt: skip
    result = run_experiment(exp)
    assert result.robot.base.half_track == 0.05
    assert result.log.meta["scenario"] is None
    first = result.trajectory.at(0.0)
    np.testing.assert_allclose(ee_position(result.robot, first)[:2], start["ee"], atol=1e-9)


def test_a_track_experiment_with_perturbations():
    exp = experiment_from_dict({
        "kind": "track",
        "robot": {"arm": "compact_arm"},
        "path": {"kind": "line", "length": 0.3, "initial_error": [0.03, -0.04, 0.0]},
        "sim": {"dt": 0.02, "duration": 1.0, "slip": 0.05, "control_period": 0.04, "seed": 2},
    })  # fmt: skip
    result = run_experiment(exp)
    assert result.metrics["max_ee_error_m"] >= 0.05 - 1e-9  # the path starts 5 cm away
    options = result.log.meta["options"]
    assert options["slip"] == 0.05 and options["control_period"] == 0.04
    assert result.log.meta["seed"] == 2 and result.metrics["steps"] == 50


def test_run_point_is_json_data():
    metrics = run_point({"scenario": {"name": "1"}, "sim": {"dt": 0.005, "duration": 0.1}})
    assert metrics["steps"] == 20 and all(not isinstance(v, float) or math.isfinite(v)
                                          for v in metrics.values())  # fmt: skip


def test_the_robot_table_builds_every_kind_of_robot():
    paper = build_robot(experiment_from_dict({"robot": {"max_wheel_speed": 9.0}}))
    assert paper.name == "paper_wmm" and paper.base.max_wheel_speed == 9.0
    mounted = build_robot(
        experiment_from_dict({"kind": "track", "robot": {"arm": "compact_arm",
                              "mount": [0.05, 0, 0, 0, 0, 0], "posture": [0.1] * 6}})
    )  # fmt: skip
    assert mounted.n_arm == 6
    np.testing.assert_array_equal(start_state(mounted).q, [0.1] * 6)
    with pytest.raises(InvalidParameter, match=r"^robot\.posture"):
        build_robot(experiment_from_dict({"robot": {"posture": [9.0, 9.0]}}))


def test_start_state_is_the_ready_posture_or_mid_range():
    paper = WMM.paper()
    np.testing.assert_array_equal(start_state(paper).q, paper.ready_state().q)
    bare = WMM.from_urdf(urdf_path("spatial_wmm"), "tool")  # no ready posture known
    lower, upper = bare.q_lower, bare.q_upper
    limited = np.isfinite(lower) & np.isfinite(upper)
    expected = np.where(
        limited, 0.5 * (np.where(limited, lower, 0) + np.where(limited, upper, 0)), 0
    )
    np.testing.assert_allclose(start_state(bare).q, expected)


@pytest.mark.parametrize(
    ("robot", "field", "words"),
    [
        ({"urdf": "urdf/paper_wmm.urdf", "ee_frame": "nowhere"}, "robot.ee_frame", "valid frames"),
        ({"arm": "no_such_arm"}, "robot.arm", "valid robots"),
        ({"urdf": "urdf/paper_wmm.urdf", "locked": {"nojoint": 0.0}}, "robot.locked", "valid"),
    ],
)
def test_names_the_robot_lacks_are_named_by_key_without_quoting(robot, field, words):
    robot = {k: str(urdf_path("paper_wmm")) if k == "urdf" else v for k, v in robot.items()}
    with pytest.raises(InvalidParameter) as info:
        build_robot(experiment_from_dict({"kind": "track", "robot": robot}))
    assert info.value.field == field and words in info.value.reason
    for bad in ("nowhere", "no_such_arm", "nojoint"):
        assert f"'{bad}'" not in str(info.value)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ('[scenario]\nname = "1"\n[sim]\ndt = 0.005\nduration = 0.2\n', "Scenario 1: 40 steps"),
        ('kind = "track"\n[robot]\narm = "compact_arm"\n[path]\nkind = "line"\nlength = 0.2\n'
         "[sim]\ndt = 0.05\nduration = 0.5\n", "compact_arm line: 10 steps"),
        ('[team]\nrobots = 2\narm = "compact_arm"\n[payload]\nkind = "bar"\n'
         '[path]\nkind = "line"\nlength = 0.5\n[sim]\nduration = 0.2\nslip = [0.0, 0.1]\n',
         "2 x compact_arm bar line (decentralised): 20 steps"),
    ],
)  # fmt: skip
def test_wmm_run_takes_every_kind(tmp_path, capsys, text, words):
    from wmm_pin.cli import main

    path = tmp_path / "exp.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 0
    assert words in capsys.readouterr().out


#: The planner's default limits (``[limits]``), doubled below.
PLANNER_LIMITS = {"v_max": 0.5, "a_max": 0.5, "j_max": 1.0, "a_lat_max": 0.5, "w_max": 1.0}


def test_the_tracker_keeps_up_with_a_faster_reference():
    """Planner limits doubled: the tracker's command limits follow the reference's peaks.

    With the default command limits (speed_max 0.75 m/s) a reference cruising at 0.9 m/s would be
    out of reach for good; raised to 1.5 x the reference's peaks, Scenario 2 converges as at the
    paper's limits. A limit the [gains] table sets is kept, and then the run lags.
    """
    limits = {key: 2.0 * value for key, value in PLANNER_LIMITS.items()}
    tables = {"kind": "scenario", "scenario": {"name": "2"}, "limits": limits, "sim": {"dt": 0.002}}
    result = run_experiment(experiment_from_dict(tables))
    peak_v = float(np.max(np.abs(result.log.v_d)))
    assert peak_v > 0.75
    gains = result.log.meta["gains"]
    assert gains["speed_max"] == pytest.approx(1.5 * peak_v, rel=1e-3)
    assert result.metrics["time_to_1mm_s"] < result.trajectory.duration
    assert result.metrics["peak_v"] <= gains["speed_max"] + 1e-9

    kept = {**tables, "gains": {"speed_max": 0.75}}
    lagging = run_experiment(experiment_from_dict(kept))
    assert lagging.log.meta["gains"]["speed_max"] == 0.75
    assert lagging.metrics["final_ee_error_m"] > 1e-2
