"""The issue-4 examples run headless, as a newcomer runs them, and report sound figures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _figures(stdout: str) -> dict[str, str]:
    figures = {}
    for line in stdout.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0].endswith(("_m", "_s", "_ratio", "_max", "_median")):
            figures[parts[0]] = parts[1]
    return figures


@pytest.mark.parametrize(
    "name", ["panda_on_diff_drive", "custom_arm_urdf", "mobile_manipulator_urdf"]
)
def test_example_runs_headless(name, tmp_path):
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / f"{name}.py"), "--no-viz", "--duration", "5",
         "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    figures = _figures(result.stdout)
    assert float(figures["max_joint_limit_ratio"]) <= 1.0
    assert float(figures["max_joint_velocity_ratio"]) <= 1.0
    assert float(figures["max_wheel_speed_ratio"]) <= 1.0
    assert float(figures["time_to_1mm_s"]) <= 5.0
    assert float(figures["lateral_velocity_residual_max"]) < 1e-8
    assert not list(tmp_path.glob("*.png"))  # --no-viz
