"""``wmm team``: the issue's command in both modes, experiment files, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from multi.team_log import METRIC_KEYS, TeamLog
from wmm_pin.cli import main


@pytest.mark.parametrize("extra", [[], ["--centralised"]])
def test_issue_command_meets_the_figures(extra, tmp_path, capsys):
    out = tmp_path / "figures.json"
    argv = ["team", "--robots", "3", "--payload", "plate", "--path", "s-curve", "--json", str(out)]
    assert main(argv + extra) == 0
    figures = json.loads(out.read_text())
    assert tuple(figures) == METRIC_KEYS
    assert figures["object_max_pos_error_m"] < 5e-3
    assert figures["object_final_pos_error_m"] < 1e-3
    assert figures["object_max_heading_error_rad"] < 5e-3
    assert figures["max_grasp_distance_deviation_m"] < 2e-3
    assert figures["max_internal_force_n"] < 20.0
    assert figures["lateral_velocity_residual_max"] < 1e-9
    assert "centralised" in capsys.readouterr().out or not extra


def test_experiment_file_plots_and_logs(tmp_path, capsys):
    config = tmp_path / "team.toml"
    config.write_text(
        '[team]\nrobots = 2\narm = "compact_arm"\n[payload]\nkind = "bar"\n'
        '[path]\nkind = "line"\nlength = 1.0\n[sim]\ndt = 0.01\nduration = 2.0\n'
    )
    out = tmp_path / "f.json"
    code = main(["team", "--config", str(config), "--json", str(out),
                 "--plots", str(tmp_path / "plots"),
                 "--log", str(tmp_path / "team.npz")])  # fmt: skip
    assert code == 0
    figures = json.loads(out.read_text())
    assert figures["steps"] == 200
    assert len(figures["per_robot_max_ee_error_m"]) == 2
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "errors.png", "forces.png", "paths.png",
    ]  # fmt: skip
    log = TeamLog.load_npz(tmp_path / "team.npz")
    assert log.object.forces.shape == (201, 2, 3) and len(log.robots) == 2
    largest = np.linalg.norm(log.object.forces, axis=2).max()
    assert largest == pytest.approx(figures["max_internal_force_n"], rel=1e-12)


def test_html_export_draws_the_payload_and_grasps(tmp_path, capsys):
    from tests.wmm_pin.test_meshcat_view import decode_html

    page = tmp_path / "team.html"
    argv = ["team", "--robots", "2", "--arm", "compact_arm", "--payload", "bar", "--path", "line",
            "--dt", "0.01", "--duration", "2", "--html", str(page)]  # fmt: skip
    assert main(argv) == 0
    paths = {c.get("path", "") for c in decode_html(page) if isinstance(c, dict)}
    assert any("objects/payload" in p for p in paths)
    assert any("objects/grasps/1" in p for p in paths)


@pytest.mark.parametrize(
    "argv,message",
    [
        (["--robots", "0"], "--robots: must be from 2 to 64, got 0"),
        (["--payload", "sphere"], "--payload: not one of bar, plate, table"),
        (["--robots", "3", "--payload", "bar"], "3 robots but the payload has only 2 grasps"),
        (["--robots", "2", "--arm", "panda,ur5,panda"], "--arm: 3 values listed for 2 robots"),
        (["--slip", "0.6", "--slip-spread", "0.5"], "--slip: slip + slip_spread must stay below 1"),
        (["--control-period", "0.015"], "--control-period: 0.015 s is not a whole number of steps"),
        (["--encoder-noise", "0.01"], "--encoder-noise: needs an encoder"),
    ],
)
def test_bad_input_is_a_clear_error(argv, message, capsys):
    assert main(["team", *argv]) == 2
    assert message in capsys.readouterr().err


def test_bad_experiment_file(tmp_path, capsys):
    config = tmp_path / "team.toml"
    config.write_text("[team]\nrobtos = 3\n")
    assert main(["team", "--config", str(config)]) == 2
    assert "team.robtos: unknown key" in capsys.readouterr().err


def test_shipped_experiment_file_runs(tmp_path):
    config = Path(__file__).resolve().parents[2] / "examples" / "team_halved_wheels.toml"
    out = tmp_path / "f.json"
    assert main(["team", "--config", str(config), "--duration", "1.0", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["steps"] == 100
