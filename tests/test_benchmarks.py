"""Every benchmark script still imports (they run by hand, never in the suite, so a broken
import would otherwise go unnoticed), without running its measurements."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
#: Modules only the benchmark extra ``bench`` installs (``pip install -e '.[bench]'``).
EXTRA = {"pink", "quadprog"}


@pytest.mark.parametrize("script", sorted(p.stem for p in BENCHMARKS.glob("*.py")))
def test_the_benchmark_imports_and_has_a_main(script, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))  # as ``python benchmarks/X.py`` runs it
    monkeypatch.delitem(sys.modules, script, raising=False)
    try:
        module = importlib.import_module(script)
    except ModuleNotFoundError as exc:
        if exc.name in EXTRA:
            pytest.skip(f"needs the bench extra ({exc.name})")
        raise
    assert callable(module.main)
