"""Every perturbation reaches a team: one value for all robots or one per robot, seeded."""

from __future__ import annotations

import json

import numpy as np
import pytest

from multi.team_log import METRIC_KEYS, TeamLog
from wmm_pin.cli import main
from wmm_pin.errors import InvalidTeam
from wmm_pin.experiments import PerRobot, experiment_from_dict, run_experiment

#: A short team run: two compact arms carry a bar 1 m along a line (1.5 s at 10 ms).
SMALL = {
    "team": {"robots": 2, "arm": "compact_arm"},
    "payload": {"kind": "bar"},
    "path": {"kind": "line", "length": 1.0},
}
PERTURBED = {"disturbance": [0.02, 0.05], "slip": 0.05, "odometry_ticks": 2048}


def team(sim: dict) -> dict:
    return {**SMALL, "sim": {"duration": 1.5, **sim}}


def without_wall(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k != "wall_s"}


@pytest.fixture(scope="module")
def runs():
    """The unperturbed run, the perturbed one twice with seed 1, and once with seed 2."""
    return {
        name: run_experiment(experiment_from_dict(team(sim)))
        for name, sim in (
            ("nominal", {"seed": 1}),
            ("perturbed", {**PERTURBED, "seed": 1}),
            ("again", {**PERTURBED, "seed": 1}),
            ("other seed", {**PERTURBED, "seed": 2}),
        )
    }


def test_perturbations_change_the_run_and_the_seed_reproduces_it(runs):
    nominal, perturbed = runs["nominal"], runs["perturbed"]
    assert tuple(perturbed.metrics) == METRIC_KEYS
    assert without_wall(perturbed.metrics) != without_wall(nominal.metrics)
    assert perturbed.metrics["object_max_pos_error_m"] > nominal.metrics["object_max_pos_error_m"]
    assert without_wall(runs["again"].metrics) == without_wall(perturbed.metrics)
    for mine, theirs in zip(runs["again"].log.robots, perturbed.log.robots, strict=True):
        np.testing.assert_array_equal(mine.x, theirs.x)  # bit for bit
        np.testing.assert_array_equal(mine.est, theirs.est)
    assert without_wall(runs["other seed"].metrics) != without_wall(perturbed.metrics)


def test_every_robot_gets_the_options_and_odometry_drifts_from_the_truth(runs):
    log = runs["perturbed"].log
    assert log.meta["seed"] == 1
    for options in log.meta["options"]:
        assert options["slip"] == 0.05 and options["encoder"] == 2048
        assert list(options["disturbance"]) == [0.02, 0.05]
    for robot in log.robots:
        # the disturbance moves the base in ways the wheels do not measure
        drift = np.hypot(robot.x - robot.est[:, 0], robot.y - robot.est[:, 1])
        assert drift[-1] > 1e-4
    nominal = runs["nominal"].log.robots[0]
    np.testing.assert_array_equal(nominal.est[:, 0], nominal.x)  # the true pose, unperturbed


def test_the_perturbed_team_log_round_trips(runs, tmp_path):
    log = runs["perturbed"].log
    back = TeamLog.load_npz(log.save_npz(tmp_path / "team.npz"))
    assert back.meta["seed"] == 1 and back.meta["options"][1]["slip"] == 0.05
    np.testing.assert_array_equal(back.object.pose, log.object.pose)
    for mine, theirs in zip(back.robots, log.robots, strict=True):
        np.testing.assert_array_equal(mine.est, theirs.est)


def test_per_robot_lists_set_each_robot():
    exp = experiment_from_dict(team({"slip": [0.0, 0.1], "disturbance": [[0, 0], [0.01, 0.02]]}))
    assert isinstance(exp.get("sim.slip"), PerRobot)
    log = run_experiment(exp.updated({"sim.duration": 0.2})).log
    assert [o["slip"] for o in log.meta["options"]] == [0.0, 0.1]
    assert [list(o["disturbance"]) for o in log.meta["options"]] == [[0, 0], [0.01, 0.02]]
    assert exp.tables()["sim"]["slip"] == [0.0, 0.1]
    assert experiment_from_dict(exp.tables()) == exp


@pytest.mark.parametrize(
    ("sim", "message"),
    [
        ({"slip": [0.1, 0.2, 0.3]}, "sim.slip: 3 values listed for 2 robots"),
        ({"disturbance": [[0.1, 0.1]]}, "sim.disturbance: 1 values listed for 2 robots"),
        ({"slip": [0.1, "x"]}, "sim.slip[1]: expected a number, got a string"),
        ({"slip": [0.1, 1.5]}, "sim.slip[1]: must be >= 0 and < 1, got 1.5"),
        ({"slip": [0.5, 0.1], "slip_spread": 0.5}, "sim.slip[0]: slip + slip_spread must stay"),
        ({"encoder_noise": [0.0, 0.01], "odometry_ticks": [2048, 0]}, "sim.odometry_ticks[1]"),
        ({"encoder_noise": [0.0, 0.01]}, "sim.encoder_noise[1]: needs an encoder"),
        ({"sensing_delay": [0.0, 0.015]}, "sim.sensing_delay[1]: 0.015 s is not a whole number"),
        ({"control_period": [0.01, 0.02]}, "sim.control_period: expected a number, got a list"),
        ({"seed": [1, 2]}, "sim.seed: expected an integer, got a list of 2"),
    ],
)
def test_per_robot_list_errors_name_the_key(sim, message):
    with pytest.raises(InvalidTeam) as info:
        experiment_from_dict(team(sim))
    assert str(info.value).startswith(message)


def test_the_robot_count_of_the_flags_is_checked_against_the_file_lists(tmp_path, capsys):
    config = tmp_path / "team.toml"
    config.write_text('[team]\nrobots = 2\narm = "compact_arm"\n[sim]\nslip = [0.0, 0.1]\n')
    assert main(["team", "--config", str(config), "--robots", "3"]) == 2
    assert "sim.slip: 2 values listed for 3 robots" in capsys.readouterr().err


def test_team_command_takes_the_perturbation_flags(tmp_path, capsys):
    out = tmp_path / "f.json"
    argv = ["team", "--robots", "2", "--arm", "compact_arm", "--payload", "bar", "--path", "line",
            "--duration", "1.0", "--disturbance", "0.02", "0.05", "--slip", "0.05",
            "--odometry-ticks", "2048", "--seed", "1", "--json", str(out),
            "--log", str(tmp_path / "team.npz")]  # fmt: skip
    assert main(argv) == 0
    assert tuple(json.loads(out.read_text())) == METRIC_KEYS
    log = TeamLog.load_npz(tmp_path / "team.npz")
    assert log.meta["seed"] == 1
    assert all(o["slip"] == 0.05 and o["encoder"] == 2048 for o in log.meta["options"])
    assert main(["team", "--slip", "1.5"]) == 2
    assert "--slip: must be >= 0 and < 1, got 1.5" in capsys.readouterr().err
