"""``wmm scenario``, ``wmm run`` and ``wmm demo``, run as a user runs them."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

METRIC_KEYS = {
    "final_ee_error_m", "final_posture_error_rad", "max_pos_error_m", "max_heading_error_rad",
    "time_to_1cm_s", "time_to_1mm_s", "peak_v", "peak_w", "peak_wheel_speed", "tv_w_over_tv_wd",
    "lateral_velocity_residual_max", "steps", "wall_s",
}  # fmt: skip


def wmm(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "wmm_pin.cli", *args],
        capture_output=True, text=True, timeout=300, env={**os.environ, **(env or {})},
    )  # fmt: skip


def test_scenario_json_to_stdout_and_plots(tmp_path):
    log = str(tmp_path / "log.csv")
    result = wmm("scenario", "2", "--json", "/dev/stdout", "--plots", str(tmp_path),
                 "--dt", "0.002", "--log", log)  # fmt: skip
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)
    assert METRIC_KEYS <= set(metrics)
    assert metrics["time_to_1mm_s"] is not None
    for name in ("path.png", "velocities.png", "errors.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    assert (tmp_path / "log.csv").is_file()
    assert "Scenario 2" in result.stderr  # the summary moves out of the way of the JSON


def test_flags_reach_the_run(tmp_path):
    out = tmp_path / "m.json"
    result = wmm("scenario", "2", "--json", str(out), "--dt", "0.002", "--duration", "3",
                 "--initial-error", "0.1", "0.2", "0.0", "--disturbance", "0.01", "0.01",
                 "--odometry", "--seed", "4")  # fmt: skip
    assert result.returncode == 0, result.stderr
    metrics = json.loads(out.read_text())
    assert metrics["steps"] == 1500
    assert metrics["max_pos_error_m"] >= (0.1**2 + 0.2**2) ** 0.5 - 1e-12


def test_progress_bar_on_long_runs():
    result = wmm("scenario", "1", "--dt", "0.0003", env={"WMM_PROGRESS": "1"})
    assert result.returncode == 0
    assert "100.0%" in result.stderr and "Scenario 1 [" in result.stderr


def test_experiment_file(tmp_path):
    exp = tmp_path / "exp.toml"
    exp.write_text(
        '[scenario]\nname = "2"\ninitial_error = [0.3, -0.4, 0.2]\n'
        "[gains]\ngamma_x = 1.5\n[sim]\ndt = 0.002\nseed = 1\n"
    )
    result = wmm("run", str(exp), "--json", "-")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["max_pos_error_m"] == pytest.approx(0.5, rel=1e-6)


def test_experiment_file_with_postures_and_robot(tmp_path):
    exp = tmp_path / "exp.toml"
    urdf = os.path.join(os.path.dirname(__file__), "..", "..", "urdf", "spatial_wmm.urdf")
    exp.write_text(
        f'[robot]\nurdf = "{urdf}"\nee_frame = "tool"\n'
        "[start]\nee = [0.9, 0.0]\nphi = 0.0\nq = [0.0, 0.3, -0.5, 0.0]\n"
        "[goal]\nee = [3.0, 1.5]\nphi = 0.5\nq = [0.4, -0.2, 0.6, 1.0]\n[sim]\ndt = 0.002\n"
    )
    result = wmm("run", str(exp), "--json", "-")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["final_ee_error_m"] < 1e-3


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[gains]\ngama_x = 1.0\n", "gains.gama_x: unknown key"),
        ("[sim]\ndt = 'fast'\n", "sim.dt: expected a number, got a string"),
        ('[scenario]\nname = "7"\n', "scenario.name: not one of 1, 2"),
        ("[scenario\n", "not valid TOML"),
        ("[extra]\n", "extra: unknown section; valid sections: robot, scenario, start, goal"),
        ("[start]\nee = [0.0, 0.0]\nphi = 0.0\n", "start.q: missing"),
    ],
)
def test_bad_experiment_files_name_the_field(tmp_path, text, message):
    exp = tmp_path / "bad.toml"
    exp.write_text(text)
    result = wmm("run", str(exp))
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr
