"""Layers: only the command line and the experiments import ``controllers`` and ``multi``.

Nothing in the library imports the command line, and nothing plots on import.
"""

from __future__ import annotations

import ast
import json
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


#: The packages of ``wmm_pin`` that compose the others (they may import every package).
COMPOSITION = ("cli", "experiments")


def _modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def test_only_the_composition_layer_imports_controllers_and_multi():
    for path in (ROOT / "wmm_pin").rglob("*.py"):
        if path.relative_to(ROOT / "wmm_pin").parts[0] in COMPOSITION:
            continue
        assert not {"multi", "controllers"} & _imports(path), path
    for path in (ROOT / "controllers").rglob("*.py"):
        assert "multi" not in _imports(path), path


def test_nothing_but_the_command_line_imports_it():
    for folder in ("wmm_pin", "controllers", "multi"):
        for path in (ROOT / folder).rglob("*.py"):
            if path.relative_to(ROOT).parts[:2] == ("wmm_pin", "cli"):
                continue
            assert not any(m.startswith("wmm_pin.cli") for m in _modules(path)), path


def test_multi_imports_no_plotting_library_until_figures_are_asked_for():
    code = (
        "import sys, multi, wmm_pin.experiments, multi.team_sim, multi.figures\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_team_log_round_trips_as_one_file(team_run, tmp_path):
    _, log, _ = team_run(robots=2, arm="compact_arm", payload="bar", duration=1.0)
    back = TeamLog.load_npz(log.save_npz(tmp_path / "team.npz"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["team.npz"]
    np.testing.assert_array_equal(back.object.forces, log.object.forces)
    np.testing.assert_array_equal(back.object.pose, log.object.pose)
    np.testing.assert_array_equal(back.coordinator.time_scale, log.coordinator.time_scale)
    for mine, theirs in zip(back.robots, log.robots, strict=True):
        np.testing.assert_array_equal(mine.x, theirs.x)
        np.testing.assert_array_equal(mine.ee_d, theirs.ee_d)
        assert mine.x_d is None  # a team robot tracks its grasp, not a posture
        assert not np.isnan(mine.ee_d).any()  # no NaN padding
    assert back.meta == json.loads(json.dumps(log.meta))  # tuples come back as lists
    assert back.object.forces.shape == (101, 2, 3)
