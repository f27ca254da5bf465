"""``wmm track``, run as a user runs it."""

from __future__ import annotations

import json

from tests.wmm_pin.test_cli import run_wmm
from wmm_pin.cli import main
from wmm_pin.tracking import FIGURE_KEYS


def test_acceptance_command_meets_the_figures():
    result = run_wmm("track", "--arm", "panda", "--path", "circle", "--json", "/dev/stdout")
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    assert tuple(figures) == FIGURE_KEYS
    assert figures["steady_ee_error_m"] < 1e-3
    assert figures["max_joint_limit_ratio"] <= 1 and figures["max_joint_velocity_ratio"] <= 1
    assert figures["max_wheel_speed_ratio"] <= 1
    assert figures["lateral_velocity_residual_max"] < 1e-8
    assert "panda circle" in result.stderr  # the summary goes to stderr when JSON is on stdout


def test_from_a_toml_file_with_flags_overriding(tmp_path):
    config = tmp_path / "exp.toml"
    config.write_text(
        '[robot]\narm = "compact_arm"\n[path]\nkind = "line"\nlength = 1.0\n'
        "initial_error = [0.06, -0.08, 0.0]\n[gains]\nsurface = 3.0\n[sim]\ndt = 0.01\n"
    )
    out = tmp_path / "figures.json"
    html = str(tmp_path / "run.html")
    result = run_wmm("track", "--config", str(config), "--speed", "0.15", "--json", str(out),
                     "--html", html)  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = json.loads(out.read_text())
    assert figures["max_ee_error_m"] > 0.099  # the initial error
    assert figures["time_to_1mm_s"] <= 5.0
    assert (tmp_path / "run.html").stat().st_size > 1000


def test_plots(tmp_path):
    result = run_wmm("track", "--arm", "compact_arm", "--path", "line", "--length", "0.5",
                     "--dt", "0.05", "--duration", "2", "--plots", str(tmp_path))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "path.png").is_file() and (tmp_path / "tracking.png").is_file()


def test_waypoints_from_csv(tmp_path):
    csv = tmp_path / "wp.csv"
    csv.write_text("x,y,z\n0,0,0\n0.5,0.2,0\n1.0,-0.1,0.05\n")
    result = run_wmm("track", "--arm", "ur5", "--path", str(csv), "--json", "-")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["steady_ee_error_m"] < 1e-3


def test_errors_are_one_line(tmp_path, capsys):
    for args, words in (
        (("--arm", "pandax", "--path", "line"), "robot.arm: neither a file nor a known robot"),
        (("--arm", "panda", "--path", "line", "--initial-error", "0", "0", "3"), "height"),
        (("--arm", "panda", "--ee-frame", "left_wheel", "--path", "line"), "ee_frame"),
        (("--arm", str(tmp_path / "none.urdf"), "--path", "line"), "not found"),
        (("--config", str(tmp_path / "none.toml")), "experiment: file not found"),
        (("--path", "line", "--slip", "2"), "--slip: must be >= 0 and < 1, got 2"),
    ):
        assert main(["track", *args]) == 2, args  # a WmmError, printed as one line
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and words in lines[0], (args, lines)


def test_experiment_file_errors_name_the_key(tmp_path, capsys):
    for text, words in (
        ('[path]\nkind = "line"\nradiuss = 1.0\n', "path.radiuss"),
        ('[robots]\narm = "panda"\n', "robots: unknown section; valid sections: robot, path"),
        ('[scenario]\nname = "2"\n', "scenario: unknown section; valid sections: robot, path"),
        ('kind = "scenario"\n', "kind: a scenario experiment where a track one is expected"),
        ("[sim]\ndt = 'fast'\n", "sim.dt"),
        ("[gains]\nsurfac = 1.0\n", "gains.surfac"),
    ):
        config = tmp_path / "bad.toml"
        config.write_text(text)
        assert main(["track", "--config", str(config)]) == 2, text
        assert words in capsys.readouterr().err


def test_complete_robot_from_example_robot_data():
    result = run_wmm("track", "--robot", "tiago", "--ee-frame", "arm_tool_link", "--path", "line",
                     "--json", "-")  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    assert figures["steady_ee_error_m"] < 1e-3
    assert figures["max_joint_limit_ratio"] < 1.0
    assert figures["max_joint_velocity_ratio"] <= 1.0
