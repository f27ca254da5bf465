"""The shipped robot descriptions are found in every install form that can run here.

The checkout (and the editable install, which imports the same folder) is this test run; the
wheel and zipped forms are laid out the way the wheel holds them (``wmm_pin/urdf/``), from the
mapping in pyproject.toml, and imported in a fresh interpreter from another folder. The real
wheel, built and installed, is ``tests/test_packaging.py``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path
from types import SimpleNamespace

import pytest

from wmm_pin import FrameNotFound, URDFNotFound, urdf_dir, urdf_path
from wmm_pin import resources as shipped

ROOT = Path(__file__).resolve().parents[2]
URDFS = sorted(p.name for p in (ROOT / "urdf").glob("*.urdf"))

PROBE = """
import json, wmm_pin
from wmm_pin import WMM, urdf_dir, urdf_path
robot = WMM.paper()
arm = WMM.mount("compact_arm")
print(json.dumps({
    "module": wmm_pin.__file__, "folder": str(urdf_dir()),
    "files": {p.name: p.read_text() for p in sorted(urdf_dir().glob("*.urdf"))},
    "paper": str(urdf_path("paper_wmm")), "arm_ee": arm.ee_frame, "paper_nq": robot.model.nq,
}))
"""


def wheel_layout(target: Path) -> Path:
    """The packages as a wheel lays them out, read off ``[tool.setuptools]`` in pyproject.toml."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = config.get("package-dir", {})
    for package in config["packages"]:
        source = ROOT / folders.get(package, package.replace(".", "/"))
        destination = target / package.replace(".", "/")
        destination.mkdir(parents=True, exist_ok=True)
        patterns = ["*.py", *config.get("package-data", {}).get(package, [])]
        for pattern in patterns:
            for file in source.glob(pattern):
                shutil.copy2(file, destination / file.name)
    return target


def probe(tmp_path: Path, sys_path: Path) -> dict:
    """Import wmm_pin from ``sys_path`` in a fresh interpreter, from an empty folder."""
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    env = {**os.environ, "PYTHONPATH": str(sys_path)}
    done = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=cwd, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


def expected_files() -> dict[str, str]:
    return {name: (ROOT / "urdf" / name).read_text() for name in URDFS}


def test_checkout_finds_the_repository_folder():
    assert urdf_dir() == ROOT / "urdf"
    assert [p.name for p in sorted(urdf_dir().glob("*.urdf"))] == URDFS
    assert urdf_path("paper_wmm") == urdf_path("paper_wmm.urdf") == ROOT / "urdf" / "paper_wmm.urdf"


def test_names_are_names_never_paths():
    with pytest.raises(FrameNotFound) as raised:
        urdf_path("../pyproject.toml")
    assert "paper_wmm.urdf" in str(raised.value)
    with pytest.raises(FrameNotFound):
        urdf_path("README.md")


def test_wheel_layout_finds_the_package_data(tmp_path):
    site = wheel_layout(tmp_path / "site")
    found = probe(tmp_path, site)
    assert found["module"] == str(site / "wmm_pin" / "__init__.py")
    assert found["folder"] == str(site / "wmm_pin" / "urdf")
    assert found["files"] == expected_files()
    assert found["arm_ee"] == "tool" and found["paper_nq"] == 6


def test_zipped_install_extracts_to_a_private_folder_removed_at_exit(tmp_path):
    site = wheel_layout(tmp_path / "site")
    archive = tmp_path / "wmm.zip"
    with zipfile.ZipFile(archive, "w") as zipped:
        for file in sorted(site.rglob("*")):
            if file.is_file():
                zipped.write(file, file.relative_to(site).as_posix())
    shutil.rmtree(site)
    found = probe(tmp_path, archive)
    assert found["module"] == str(archive / "wmm_pin" / "__init__.py")
    assert found["files"] == expected_files()
    assert found["paper"] == str(Path(found["folder"]) / "paper_wmm.urdf")
    assert found["arm_ee"] == "tool" and found["paper_nq"] == 6
    assert not Path(found["folder"]).exists()


def test_a_build_without_the_descriptions_says_so(tmp_path, monkeypatch):
    empty = tmp_path / "wmm_pin"
    empty.mkdir()
    monkeypatch.setattr(shipped, "resources", SimpleNamespace(files=lambda package: empty))
    with pytest.raises(URDFNotFound, match="no robot descriptions"):
        shipped.shipped_folder()
