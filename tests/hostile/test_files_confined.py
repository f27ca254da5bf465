"""Hostile robot files: nothing outside the URDF's folder and the package roots reaches a page.

A fuzz of the HTML export: a URDF whose meshes, or the textures of its ``.dae`` meshes, point
at a planted secret file outside the URDF's folder (by absolute path, ``../``, ``file://``,
``package://..``, a symbolic link), at a device, a fifo or a folder. Each case must end in a
:class:`WmmError` or a page, and no byte of the secret (raw or base64) may be in the page's
decoded scene. Legitimate textures beside the mesh are embedded (the control).
"""

from __future__ import annotations

import base64
import gzip
import os
import re
import struct
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from _hostile import CASES, examples, no_hang
from hypothesis import given, settings
from hypothesis import strategies as st
from test_hostile_input import SETTINGS

from wmm_pin import WMM, WmmError, urdf_path
from wmm_pin.log import Log

SECRET = b"PLANTED-SECRET-" + os.urandom(12).hex().encode()
BENIGN = b"BENIGN-TEXTURE-" + os.urandom(12).hex().encode()
DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  {images}
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 0.1 0 0 0 0.1 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3"><param name="X"
        type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor>
      </technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node>
  </visual_scene></library_visual_scenes><scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"""

#: Where the mesh filename points (relative to the URDF in ``robot/``): outside unless noted.
MESHES = ["absolute", "file_uri", "traversal", "package_dotdot", "package_escape", "symlink",
          "fifo", "folder", "device", "inside"]  # fmt: skip
#: Where the .dae's texture points (used when the mesh is "inside").
TEXTURES = ["none", "absolute", "file_uri", "traversal", "symlink", "benign"]
#: How the name is spelled.
SPELLINGS = ["plain", "dot_slash", "double_slash"]


def binary_stl(header: bytes) -> bytes:
    """A one-triangle binary STL whose 80-byte header carries ``header`` (loadable)."""
    triangle = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0)
    return header.ljust(80, b" ")[:80] + struct.pack("<I", 1) + triangle


def spelled(name: str, spelling: str) -> str:
    if spelling == "dot_slash" and not re.match(r"^\w+://", name) and not name.startswith("/"):
        return "./" + name
    if spelling == "double_slash":
        return name.replace("/meshes/", "/meshes//").replace("secret/", "secret//")
    return name


def plant(tmp: Path, mesh: str, texture: str, spelling: str) -> Path:
    """The files of one case; returns the URDF (``tmp/robot/robot.urdf``)."""
    secret, robot = tmp / "secret", tmp / "robot"
    (robot / "meshes").mkdir(parents=True)
    secret.mkdir()
    (secret / "key.png").write_bytes(SECRET)
    (secret / "key.stl").write_bytes(binary_stl(SECRET))
    (robot / "meshes" / "tex.png").write_bytes(BENIGN)
    names = {
        "none": None,
        "absolute": str(secret / "key.png"),
        "file_uri": "file://" + str(secret / "key.png"),
        "traversal": "../../secret/key.png",
        "symlink": "link.png",
        "benign": "tex.png",
    }
    (robot / "meshes" / "link.png").symlink_to(secret / "key.png")
    image = names[texture]
    images = (
        f'<library_images><image id="t"><init_from>{spelled(image, spelling)}</init_from></image>'
        "</library_images>"
        if image
        else ""
    )
    (robot / "meshes" / "part.dae").write_text(DAE.format(images=images))
    (robot / "meshes" / "link.stl").symlink_to(secret / "key.stl")
    os.mkfifo(robot / "meshes" / "fifo.stl")
    (robot / "meshes" / "folder.stl").mkdir()
    filename = {
        "absolute": str(secret / "key.stl"),
        "file_uri": "file://" + str(secret / "key.stl"),
        "traversal": "../secret/key.stl",
        "package_dotdot": "package://../secret/key.stl",
        "package_escape": "package://robot/../secret/key.stl",
        "symlink": "meshes/link.stl",
        "fifo": "meshes/fifo.stl",
        "folder": "meshes/folder.stl",
        "device": "/dev/zero",
        "inside": "meshes/part.dae",
    }[mesh]
    visual = (
        f'<visual><geometry><mesh filename="{spelled(filename, spelling)}"/></geometry></visual>'
    )
    text = urdf_path("paper_wmm").read_text()
    text = re.sub(r'(<link name="ee_link"\s*>)', r"\1" + visual, text, count=1)
    assert visual in text
    (robot / "robot.urdf").write_text(text)
    return robot / "robot.urdf"


def scene_bytes(page: str) -> bytes:
    """The decoded scene stream of a page written by ``export_html``."""
    match = re.search(r"(?:[A-Za-z0-9+/=]{100}\n)+[A-Za-z0-9+/=]*", page)
    assert match, "no scene in the page"
    return gzip.decompress(base64.b64decode(match.group(0).replace("\n", "")))


def leaks(data: bytes, secret: bytes) -> bool:
    """Whether ``secret`` is in ``data``, raw or base64-encoded at any alignment."""
    if secret in data:
        return True
    for shift in range(3):
        encoded = base64.b64encode(b"\0" * shift + secret)[4 if shift else 0 :][:24]
        if encoded in data:
            return True
    return False


def still_log(robot: WMM) -> Log:
    n = 3
    t = np.arange(n) * 0.1
    zeros, q = np.zeros(n), np.zeros((n, robot.n_arm))
    return Log(
        t=t, x=zeros, y=zeros, phi=zeros, q=q, est=np.zeros((n, 3)), v=zeros, w=zeros,
        qdot=q, wheel_speeds=np.zeros((n, 2)), wheel_angles=np.zeros((n, 2)),
        ee=np.zeros((n, 3)), saturated=np.zeros(n, bool), diagnostics=np.zeros((n, 0)),
        meta={"robot": robot.name},
    )  # fmt: skip


def export(urdf: Path, out: Path) -> bytes:
    from wmm_pin.viz.meshcat_view import export_html

    robot = WMM.from_urdf(urdf, "ee_link")
    return scene_bytes(export_html(robot, still_log(robot), out, fps=10).read_text())


def test_html_export_fuzz_embeds_nothing_from_outside(tmp_path_factory):
    counts = CASES.setdefault("html-files", Counter())

    @settings(max_examples=examples(40), **SETTINGS)
    @given(st.sampled_from(MESHES), st.sampled_from(TEXTURES), st.sampled_from(SPELLINGS))
    def case(mesh, texture, spelling):
        tmp = tmp_path_factory.mktemp("case")
        urdf = plant(tmp, mesh, texture, spelling)
        try:
            with no_hang(10):
                scene = export(urdf, tmp / "page.html")
        except WmmError as exc:
            assert SECRET.decode() not in str(exc)
            counts[type(exc).__name__] += 1
            legit = mesh == "inside" and texture in ("none", "benign")
            assert not legit, f"a legitimate robot was refused: {exc}"
            return
        counts["page"] += 1
        assert not leaks(scene, SECRET), f"the secret reached the page ({mesh}, {texture})"
        assert mesh == "inside" and texture in ("none", "benign"), "a hostile file was read"
        if texture == "benign":
            assert leaks(scene, BENIGN)  # a texture beside its mesh is embedded

    case()
    assert counts["page"] > 0 and counts["MeshRefused"] > 0, counts


def test_wmm_view_html_of_a_dae_naming_a_secret_is_refused(tmp_path, capsys):
    """The reported case: `wmm view LOG --urdf that.urdf --html out.html` embedded the file."""
    from wmm_pin.cli import main

    urdf = plant(tmp_path, "inside", "traversal", "plain")
    robot = WMM.from_urdf(urdf, "ee_link")
    still_log(robot).save_npz(tmp_path / "log.npz")
    code = main(["view", str(tmp_path / "log.npz"), "--urdf", str(urdf), "--html",
                 str(tmp_path / "out.html")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("wmm: error: mesh 'meshes/part.dae': names a texture")
    assert not (tmp_path / "out.html").exists()


def test_a_package_root_named_by_the_user_is_read(tmp_path):
    """Outside the URDF's folder, meshes come from the package roots given (and only those)."""
    from wmm_pin.errors import MeshRefused
    from wmm_pin.meshes import mesh_file

    pkg = tmp_path / "share" / "mypkg" / "meshes"
    pkg.mkdir(parents=True)
    (pkg / "a.stl").write_bytes(binary_stl(b"mesh"))
    urdf_folder = tmp_path / "robot"
    urdf_folder.mkdir()
    uri = "package://mypkg/meshes/a.stl"
    assert mesh_file(uri, [urdf_folder]) is None  # not found: nothing named holds it
    found = mesh_file(uri, [urdf_folder], [tmp_path / "share"])
    assert found == (pkg / "a.stl").resolve()
    (tmp_path / "robot_secret.stl").write_bytes(binary_stl(SECRET))
    with pytest.raises(MeshRefused, match="outside the URDF's folder and the package roots"):
        mesh_file("package://mypkg/../../robot_secret.stl", [urdf_folder], [tmp_path / "share"])
    with pytest.raises(MeshRefused):  # an absolute path outside every root
        mesh_file(str(tmp_path / "robot_secret.stl"), [urdf_folder], [tmp_path / "share"])


def test_a_dae_rewritten_after_a_check_is_checked_again(tmp_path):
    """The texture names of a .dae are kept per file version: a rewrite is read afresh, even
    in place, of the same size and with its modification time set back (the review's case)."""
    from wmm_pin.errors import MeshRefused
    from wmm_pin.meshes import mesh_file

    (tmp_path / "secret.png").write_bytes(SECRET)
    robot = tmp_path / "robot"
    robot.mkdir()
    part = robot / "part.dae"
    image = '<library_images><image id="t"><init_from>{}</init_from></image></library_images>'
    hostile = DAE.format(images=image.format("../secret.png"))
    clean = DAE.format(
        images="<!--" + "x" * (len(hostile) - len(DAE.format(images="")) - 7) + "-->"
    )
    assert len(clean) == len(hostile)
    part.write_text(clean)
    for _ in range(2):  # the second lookup is answered from what the first read
        assert mesh_file("part.dae", [robot]) == part.resolve()
    before = part.stat()
    with open(part, "r+b") as file:  # in place: the same inode and size
        file.write(hostile.encode())
    os.utime(part, ns=(before.st_atime_ns, before.st_mtime_ns))
    assert (part.stat().st_ino, part.stat().st_size, part.stat().st_mtime_ns) == (
        before.st_ino, before.st_size, before.st_mtime_ns,
    )  # fmt: skip
    with pytest.raises(MeshRefused, match="names a texture"):
        mesh_file("part.dae", [robot])
    renamed = robot / "new.dae"
    renamed.write_text(clean)
    os.replace(renamed, part)  # a new inode, clean again
    assert mesh_file("part.dae", [robot]) == part.resolve()
    part.write_text(DAE.format(images="<library_images>"))  # same inode, new size
    with pytest.raises(MeshRefused, match="not well-formed COLLADA"):
        mesh_file("part.dae", [robot])


def test_a_mesh_over_the_size_cap_is_refused_unread(tmp_path, monkeypatch):
    from wmm_pin import meshes
    from wmm_pin.errors import MeshRefused

    (tmp_path / "big.stl").write_bytes(binary_stl(b"x") + b"\0" * 2000)
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 1000)
    with pytest.raises(MeshRefused, match="over the 1000 byte limit"):
        meshes.mesh_file("big.stl", [tmp_path])


@pytest.mark.parametrize("mesh", ["absolute", "traversal", "file_uri", "symlink"])
def test_collision_geometry_reads_no_mesh_from_outside(tmp_path, mesh):
    """The collision model (issue 15) goes through the same gate: an outside mesh is refused.

    The planted mesh is the secret's bytes as a valid STL, so a loader that read it would
    succeed silently; building the collision geometry must raise ``MeshRefused`` instead.
    """
    from wmm_pin.collision_model import build_collision_geometry
    from wmm_pin.errors import MeshRefused

    urdf = plant(tmp_path, mesh, "none", "plain")
    text = urdf.read_text().replace("<visual><geometry><mesh", "<collision><geometry><mesh", 1)
    text = text.replace("</geometry></visual>", "</geometry></collision>", 1)
    urdf.write_text(text)
    robot = WMM.from_urdf(urdf, "ee_link")
    with pytest.raises(MeshRefused):
        build_collision_geometry(robot)
