"""The built distributions work outside the checkout (the CI packaging test, marker ``packaging``).

What a packager and a new user do, in a temporary folder outside the checkout:

1. copy the project's files (those git tracks or would track) and build them as
   ``python -m build`` does: the sdist, then the wheel from the sdist; and the wheel straight from
   the tree. The two wheels must hold the same files with the same hashes, and the build must
   print no deprecation.
2. install that wheel alone into a fresh virtual environment (with uv, whose cache makes a repeat
   install take seconds; pip takes minutes for the same set);
3. from an empty folder run ``wmm --version``, ``wmm demo``, ``wmm track``, ``wmm team`` with an
   HTML export, and import the wheel as a zip; any error fails the test.

It takes about a minute on two cores and runs first in a ``make test`` run, beside the rest of
the suite; ``pytest -m "not packaging"`` leaves it out while iterating on other code.
"""

from __future__ import annotations

import json
import math
import os
import resource
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

import wmm_pin
from wmm_pin.cli import main as wmm_main

pytestmark = pytest.mark.packaging

ROOT = Path(__file__).resolve().parents[1]
VERSION = wmm_pin.__version__
WHEEL = f"wmm_pin-{VERSION}-py3-none-any.whl"
TIMEOUT_S = 600
TRACK = ["track", "--arm", "panda", "--path", "line", "--duration", "2"]
TEAM = ["team", "--robots", "2", "--payload", "bar", "--path", "line", "--duration", "2"]


def run(command: list[str], cwd: Path, env=None, build=False, label="") -> str:
    """Run a command, print its time, fail with its output's tail unless it exits 0; its stdout.

    A build must also print no deprecation (setuptools' warning block about the licence table).
    """
    start, cpu = time.perf_counter(), _children_cpu()
    done = subprocess.run(
        command, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, check=False
    )
    shown = label or " ".join(Path(c).name if os.sep in c else c for c in command)
    wall, cpu = time.perf_counter() - start, _children_cpu() - cpu
    print(f"{wall:6.1f} s wall {cpu:6.1f} s cpu  {shown}")
    assert done.returncode == 0, (
        f"{shown} exited {done.returncode}\n"
        f"stdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}"
    )
    if build:
        output = done.stdout + done.stderr
        assert "deprecat" not in output.lower(), f"{shown} printed a deprecation:\n{output}"
    return done.stdout


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def copy_project(target: Path) -> Path:
    """The files git tracks or would track (not ignored), copied to ``target``."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        source = ROOT / name
        if source.is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target / name)
    return target


def record(wheel: Path) -> set[tuple[str, str]]:
    """(path, hash) of every file a wheel lists in its RECORD, RECORD itself left out."""
    with zipfile.ZipFile(wheel) as archive:
        name = next(n for n in archive.namelist() if n.endswith(".dist-info/RECORD"))
        lines = archive.read(name).decode().splitlines()
    return {tuple(line.split(",")[:2]) for line in lines if line and not line.startswith(name)}


def check_wheel(wheel: Path) -> None:
    """The wheel carries the packages, every shipped URDF, the licence and SPDX metadata."""
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        metadata = archive.read(f"wmm_pin-{VERSION}.dist-info/METADATA").decode()
    shipped = {f"wmm_pin/urdf/{p.name}" for p in (ROOT / "urdf").glob("*.urdf")}
    assert shipped and shipped <= names, sorted(shipped - names)
    licence = f"wmm_pin-{VERSION}.dist-info/licenses/LICENSE"
    assert {"wmm_pin/py.typed", "wmm_pin/cli/__init__.py", licence} <= names
    assert not any(n.startswith(("tests/", "examples/")) for n in names)
    assert "License-Expression: BSD-3-Clause" in metadata.splitlines()
    assert f"Version: {VERSION}" in metadata.splitlines()


def build(work: Path) -> Path:
    """Build sdist -> wheel and tree -> wheel; check they agree; the wheel built from the sdist."""
    source = copy_project(work / "source")
    builder = [sys.executable, "-m", "build", "--installer", "uv"]
    run([*builder, "--outdir", str(work / "from_sdist"), "."], cwd=source, build=True)
    run([*builder, "--wheel", "--outdir", str(work / "from_tree"), "."], cwd=source, build=True)
    sdists = list((work / "from_sdist").glob("*.tar.gz"))
    assert [p.name for p in sdists] == [f"wmm_pin-{VERSION}.tar.gz"]
    wheel, direct = work / "from_sdist" / WHEEL, work / "from_tree" / WHEEL
    assert record(wheel) == record(direct), sorted(record(wheel) ^ record(direct))
    check_wheel(wheel)
    return wheel


def install(wheel: Path, venv: Path) -> dict[str, str]:
    """A fresh virtual environment with only the wheel and its dependencies; its environment."""
    uv = [sys.executable, "-m", "uv"]
    run([*uv, "venv", "--quiet", "--python", sys.executable, str(venv)], cwd=venv.parent)
    python = str(venv / "bin" / "python")
    run([*uv, "pip", "install", "--quiet", "--python", python, str(wheel)], cwd=venv.parent)
    run([*uv, "pip", "check", "--python", python], cwd=venv.parent)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["VIRTUAL_ENV"] = str(venv)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return env


INSTALLED = """
import importlib.util, json
import wmm_pin
from wmm_pin import WMM, urdf_dir
WMM.paper(); WMM.mount("compact_arm")
print(json.dumps({
    "module": wmm_pin.__file__, "urdf_dir": str(urdf_dir()),
    "absent": [m for m in ("yourdfpy", "matplotlib", "pytest") if not importlib.util.find_spec(m)],
}))
"""


def check_imports(venv: Path, wheel: Path, env: dict[str, str], cwd: Path) -> None:
    """The installed package and the wheel as a zip on ``sys.path`` both find their robots."""
    python = str(venv / "bin" / "python")
    installed = json.loads(
        run([python, "-c", INSTALLED], cwd, env, label="import the installed package")
    )
    assert Path(installed["module"]).is_relative_to(venv), installed
    assert Path(installed["urdf_dir"]) == Path(installed["module"]).parent / "urdf", installed
    assert installed["absent"] == ["yourdfpy", "matplotlib", "pytest"], installed
    zipped_env = {**env, "PYTHONPATH": str(wheel)}
    zipped = json.loads(
        run([python, "-c", INSTALLED], cwd, zipped_env, label="import the zipped wheel")
    )
    assert zipped["module"] == str(wheel / "wmm_pin" / "__init__.py"), zipped
    assert not Path(zipped["urdf_dir"]).exists(), "the extracted descriptions outlived the process"


def finite(value: object) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def check_commands(venv: Path, env: dict[str, str], cwd: Path) -> None:
    """The commands of a new user, from an empty folder, with their outputs checked."""
    wmm = str(venv / "bin" / "wmm")
    assert run([wmm, "--version"], cwd=cwd, env=env) == f"wmm {VERSION}\n"
    demo = run([wmm, "demo", "--out", "demo"], cwd=cwd, env=env)
    assert "figures skipped" in demo  # no matplotlib in a bare install
    for number in ("1", "2"):
        folder = cwd / "demo" / f"scenario_{number}"
        metrics = json.loads((folder / "metrics.json").read_text())
        assert finite(metrics["final_ee_error_m"]), metrics
        assert (folder / "log.npz").stat().st_size > 0
        page = (cwd / "demo" / f"scenario_{number}.html").read_text()
        assert page.startswith("<!DOCTYPE html>") and len(page) > 100_000
    track = json.loads(run([wmm, *TRACK, "--json", "-"], cwd=cwd, env=env))
    assert finite(track["max_ee_error_m"]) and track["steps"] > 0, track
    wmm_main([*TRACK, "--json", str(cwd / "tree.json")])  # the checkout's code, this process
    tree = json.loads((cwd / "tree.json").read_text())
    assert track.keys() == tree.keys()
    for key in track.keys() - {"wall_s", "step_us_median"}:  # dependency versions may differ
        assert track[key] == tree[key] or track[key] == pytest.approx(tree[key], rel=1e-9), key
    team = json.loads(run([wmm, *TEAM, "--json", "-", "--html", "team.html"], cwd=cwd, env=env))
    assert finite(team["object_max_pos_error_m"]), team
    assert (cwd / "team.html").read_text().startswith("<!DOCTYPE html>")


def test_the_wheel_works_outside_the_checkout(tmp_path):
    start, cpu = time.perf_counter(), _children_cpu()
    wheel = build(tmp_path)
    venv = tmp_path / "venv"
    env = install(wheel, venv)
    empty = tmp_path / "user"
    empty.mkdir()
    assert not empty.is_relative_to(ROOT)
    check_imports(venv, wheel, env, empty)
    check_commands(venv, env, empty)
    print(f"{time.perf_counter() - start:6.1f} s wall {_children_cpu() - cpu:6.1f} s cpu  in all")
