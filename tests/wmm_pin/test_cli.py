"""The ``wmm`` command line, run as a user runs it."""

from __future__ import annotations

import subprocess
import sys

from wmm_pin import urdf_path


def run_wmm(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "wmm_pin.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_inspect_prints_the_model_summary():
    result = run_wmm("inspect", str(urdf_path("paper_wmm")))
    assert result.returncode == 0, result.stderr
    assert "joint1" in result.stdout and "ee_link" in result.stdout
    assert "wheel radius 0.04 m, half track 0.04 m" in result.stdout


def test_inspect_of_a_broken_file_is_one_line_without_traceback(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="x"><link name="a"></robot>')
    result = run_wmm("inspect", str(broken))
    assert result.returncode != 0
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "malformed XML" in lines[0]


def test_inspect_of_a_missing_file(tmp_path):
    result = run_wmm("inspect", str(tmp_path / "none.urdf"))
    assert result.returncode == 2 and "not found" in result.stderr
