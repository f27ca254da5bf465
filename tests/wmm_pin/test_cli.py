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


def test_a_reader_that_leaves_early_ends_the_command_quietly():
    """``wmm inspect ... | head``: the pipe's reader is gone; no message, SIGPIPE's status."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        result = subprocess.run(
            [sys.executable, "-m", "wmm_pin.cli", "inspect", str(urdf_path("spatial_wmm"))],
            stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120, check=False,
        )  # fmt: skip
    finally:
        os.close(write_end)
    assert (result.returncode, result.stderr) == (141, "")


def test_a_broken_pipe_elsewhere_is_an_error(monkeypatch, capsys):
    """A pipe or socket other than standard output (a server's) breaking is reported."""
    from wmm_pin.cli import inspect, main

    def broken(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(inspect, "run", broken)
    assert main(["inspect", str(urdf_path("paper_wmm"))]) == 2
    assert capsys.readouterr().err == "wmm: error: Broken pipe\n"
