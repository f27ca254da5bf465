"""Every example runs headless, as a newcomer runs it (``--no-viz --duration``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: Examples that take no --no-viz/--duration flags, with the arguments they run with instead.
OTHER_ARGS = {
    "heading_term_ablation.py": ["--starts", "1", "--dt", "0.02", "--starts-dt", "0.02"],
    "physics_vs_kinematic.py": ["--no-viz", "--duration", "1"],  # twelve runs, six in MuJoCo
}


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_example_runs(script, tmp_path):
    args = OTHER_ARGS.get(script, ["--no-viz", "--duration", "5"])
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip(), "an example should say what it did"
