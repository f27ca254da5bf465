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


LATE_FAILURE = """
import sys
from wmm_pin.cli import inspect, main
from wmm_pin.errors import InvalidParameter

def printed_then_failed(args):
    print("some output")
    raise InvalidParameter("x", "late failure")

inspect.run = printed_then_failed
sys.exit(main(["inspect", sys.argv[1]]))
"""


def test_an_error_after_output_to_a_reader_gone_is_one_line():
    """Printed, then a WmmError, the reader gone: the error's one line and its status, no
    traceback at exit (the review's case)."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    command = [sys.executable, "-c", LATE_FAILURE, str(urdf_path("paper_wmm"))]
    # buffered, as a pipe is by default (unbuffered, the print itself meets the closed pipe:
    # the quiet 141 of the test above)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    try:
        result = subprocess.run(
            command, stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120,
            check=False, env=env,
        )  # fmt: skip
    finally:
        os.close(write_end)
    assert (result.returncode, result.stderr) == (2, "wmm: error: x: late failure\n")


def test_a_command_started_with_standard_output_closed_runs():
    """``wmm inspect FILE >&-``: Python has no ``sys.stdout``; the command still ends well."""
    import os

    result = subprocess.run(
        [sys.executable, "-m", "wmm_pin.cli", "inspect", str(urdf_path("paper_wmm"))],
        stderr=subprocess.PIPE, text=True, timeout=120, check=False,
        preexec_fn=lambda: os.close(1),
    )  # fmt: skip
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr


def test_a_broken_pipe_elsewhere_is_an_error(monkeypatch, capsys):
    """A pipe or socket other than standard output (a server's) breaking is reported."""
    from wmm_pin.cli import inspect, main

    def broken(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(inspect, "run", broken)
    assert main(["inspect", str(urdf_path("paper_wmm"))]) == 2
    assert capsys.readouterr().err == "wmm: error: Broken pipe\n"
