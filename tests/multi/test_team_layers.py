"""Layers: ``wmm_pin`` never imports ``multi`` (except its command line); no plotting on import."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np

from multi import TeamLog

ROOT = Path(__file__).resolve().parents[2]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_wmm_pin_and_controllers_do_not_import_multi():
    for folder in ("wmm_pin", "controllers"):
        for path in (ROOT / folder).rglob("*.py"):
            if path.parts[-2] == "cli":
                continue
            assert "multi" not in _imports(path), path


def test_multi_imports_no_plotting_library_until_figures_are_asked_for():
    code = (
        "import sys, multi, multi.experiment, multi.team_sim, multi.figures\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_team_log_round_trips_as_one_file(team_run, tmp_path):
    _, log, _ = team_run(robots=2, arm="compact_arm", payload="bar", duration=1.0)
    back = TeamLog.load_npz(log.save_npz(tmp_path / "team.npz"))
    assert [p.name for p in tmp_path.iterdir()] == ["team.npz"]
    np.testing.assert_array_equal(back.object.forces, log.object.forces)
    np.testing.assert_array_equal(back.object.pose, log.object.pose)
    np.testing.assert_array_equal(back.coordinator.time_scale, log.coordinator.time_scale)
    for robot_back, robot_log in zip(back.robots, log.robots, strict=True):
        np.testing.assert_array_equal(robot_back.x, robot_log.x)
        np.testing.assert_array_equal(robot_back.ee_d, robot_log.ee_d)
        assert robot_back.x_d is None  # a team robot tracks its grasp, not a posture
    assert back.meta == log.meta
    assert back.object.forces.shape == (101, 2, 3)
    assert not any(np.isnan(r.ee_d).any() for r in back.robots)  # no NaN padding
