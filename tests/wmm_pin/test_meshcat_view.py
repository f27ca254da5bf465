"""Meshcat scene, animation and HTML export, checked by decoding what the page replays."""

from __future__ import annotations

import base64
import gzip
import json
import math
import re
import struct
import time
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from wmm_pin import WMM, InvalidParameter, urdf_path
from wmm_pin.log import Log
from wmm_pin.viz.meshcat_view import MeshcatView, export_html

FPS = 30.0


def decode_html(path: Path) -> list[dict]:
    """The meshcat commands an exported page replays, in order (blobs put back in place)."""
    text = path.read_text(encoding="utf-8")
    match = re.search(r'<script id="wmm-scene" type="application/octet-stream">(.*?)</script>',
                      text, re.S)  # fmt: skip
    stream = gzip.decompress(base64.b64decode("".join(match.group(1).split())))
    commands, blobs, offset = [], [], 0

    def revive(value):
        if isinstance(value, list):
            return [revive(v) for v in value]
        if isinstance(value, dict):
            if "$blob" in value:
                return blobs[value["$blob"]]
            return {k: revive(v) for k, v in value.items()}
        return value

    while offset < len(stream):
        kind, n = struct.unpack_from("<BI", stream, offset)
        payload = stream[offset + 5 : offset + 5 + n]
        offset += 5 + n
        if kind == 0:
            commands.append(umsgpack.unpackb(payload))
        elif kind == 1:
            commands.append(revive(json.loads(payload)))
        elif kind == 2:
            blobs.append(payload.decode("utf-8"))
        else:
            blobs.append(umsgpack.Ext(payload[0], payload[1:]))
    decode_html.blobs = blobs
    return commands


def floats(ext) -> np.ndarray:
    return np.frombuffer(ext.data, dtype="<f4")


def tracks_by_path(animation: dict) -> dict[str, dict[str, dict]]:
    out: dict[str, dict[str, dict]] = {}
    for entry in animation["animations"]:
        out.setdefault(entry["path"], {}).update(
            {track["name"]: track for track in entry["clip"]["tracks"]}
        )
    return out


def synthetic_log(robot: WMM, duration: float, dt: float = 0.01, y0: float = 0.0) -> Log:
    """A log of the base driving a circle arc while every arm joint swings (no controller)."""
    t = np.arange(round(duration / dt) + 1) * dt
    n = t.shape[0]
    v, w = 0.3, 0.2
    phi = w * t
    x, y = v / w * np.sin(phi), y0 + v / w * (1 - np.cos(phi))
    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -1.0)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, 1.0)
    q = 0.5 * (lo + hi) + 0.3 * (hi - lo) * np.sin(0.5 * t)[:, None]
    b, r = robot.base.half_track, robot.base.wheel_radius
    wheels = np.column_stack([(v - b * w) / r * t, (v + b * w) / r * t])
    zeros = np.zeros(n)
    return Log(
        t=t, x=x, y=y, phi=phi, q=q, est=np.column_stack([x, y, phi]), v=zeros, w=zeros,
        qdot=np.zeros_like(q), wheel_speeds=np.zeros((n, 2)), wheel_angles=wheels,
        ee=np.column_stack([x, y, np.full(n, 0.5)]), saturated=np.zeros(n, bool),
        diagnostics=np.zeros((n, 0)), meta={"robot": robot.name},
        x_d=x, y_d=y, phi_d=phi, v_d=zeros, w_d=zeros, q_d=q,
    )  # fmt: skip


@pytest.fixture(scope="module")
def s2_html(tmp_path_factory, paper_robot, scenario2_log):
    path = tmp_path_factory.mktemp("html") / "s2.html"
    start = time.perf_counter()
    export_html(paper_robot, scenario2_log, path, fps=FPS)
    return path, time.perf_counter() - start


def test_export_is_one_offline_file_under_3_mb(s2_html):
    path, elapsed = s2_html
    text = path.read_text(encoding="utf-8")
    assert path.stat().st_size < 3e6
    assert elapsed < 5.0
    assert "<script src" not in text and "fetch(" not in text.split("wmm-pin:")[-1]
    assert "MeshCat.Viewer" in text and "DecompressionStream" in text


def test_every_visual_is_embedded_once_and_animated(s2_html, paper_robot):
    commands = decode_html(s2_html[0])
    visuals = [c["path"] for c in commands if c["type"] == "set_object" and "/robots/" in c["path"]]
    assert len(visuals) == len(set(visuals)) == 8  # base (2), arm base, 2 links, tool, 2 wheels
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert commands[-1] is animation
    tracks = tracks_by_path(animation)
    for path in visuals:
        assert {".position", ".quaternion"} <= set(tracks[path])


def test_animation_is_decimated_to_the_fps(s2_html, scenario2_log):
    (animation,) = [c for c in decode_html(s2_html[0]) if c["type"] == "set_animation"]
    track = tracks_by_path(animation)["/meshcat/wmm/robots/paper_wmm/visuals/base_link_0"]
    times = floats(track[".position"]["times"])
    duration = scenario2_log.t[-1]
    assert len(times) == math.floor(duration * FPS + 1e-9) + 1 + (duration * FPS % 1 > 1e-6)
    assert np.allclose(np.diff(times)[:-1], 1 / FPS, atol=1e-5)
    assert times[0] == 0 and times[-1] == pytest.approx(duration, abs=1e-4)


def test_chassis_follows_the_logged_base_pose(s2_html, scenario2_log):
    # The chassis box's origin is 0.12 m ahead of the axle centre and 0.07 m up (paper_wmm.urdf).
    log = scenario2_log
    (animation,) = [c for c in decode_html(s2_html[0]) if c["type"] == "set_animation"]
    track = tracks_by_path(animation)["/meshcat/wmm/robots/paper_wmm/visuals/base_link_0"]
    times = floats(track[".position"]["times"])
    positions = floats(track[".position"]["values"]).reshape(-1, 3)
    k = np.clip(np.searchsorted(log.t, times + 1e-6, side="right") - 1, 0, log.steps)
    expected = np.column_stack(
        [log.x[k] + 0.12 * np.cos(log.phi[k]), log.y[k] + 0.12 * np.sin(log.phi[k]),
         np.full(len(k), 0.07)]
    )  # fmt: skip
    assert np.abs(positions - expected).max() < 1e-5


def test_wheels_turn_by_the_logged_wheel_angles(s2_html, scenario2_log):
    log = scenario2_log
    (animation,) = [c for c in decode_html(s2_html[0]) if c["type"] == "set_animation"]
    track = tracks_by_path(animation)["/meshcat/wmm/robots/paper_wmm/visuals/left_wheel_0"]
    times = floats(track[".quaternion"]["times"])
    quats = floats(track[".quaternion"]["values"]).reshape(-1, 4)  # x, y, z, w
    for j in (0, len(times) // 3, len(times) - 1):
        k = int(np.searchsorted(log.t, times[j] + 1e-6, side="right") - 1)
        x, y, z, w = quats[j]
        rot = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])  # fmt: skip
        phi, theta = log.phi[k], log.wheel_angles[k, 0]
        rz = np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]])
        ry = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0],
                       [-np.sin(theta), 0, np.cos(theta)]])  # fmt: skip
        rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # the cylinder's rpy = (pi/2, 0, 0)
        assert np.abs(rot - rz @ ry @ rx).max() < 1e-4
    assert abs(log.wheel_angles[-1, 0]) > 10  # it did turn


def test_trail_grows_and_paths_are_drawn(s2_html, scenario2_log):
    commands = decode_html(s2_html[0])
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    assert "/meshcat/wmm/paths/paper_wmm/base_desired" in objects
    assert "/meshcat/wmm/paths/paper_wmm/ee_desired" in objects
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    starts = [
        track[".visible"]["times"][1]
        for path, track in tracks_by_path(animation).items()
        if "/ee_trail/" in path
    ]
    assert len(starts) > 10 and starts == sorted(starts)
    assert starts[-1] == pytest.approx(scenario2_log.t[-1], abs=1e-3)


def test_lower_fps_gives_fewer_frames_and_a_smaller_file(tmp_path, paper_robot, scenario2_log):
    path = export_html(paper_robot, scenario2_log, tmp_path / "s2_10.html", fps=10)
    (animation,) = [c for c in decode_html(path) if c["type"] == "set_animation"]
    track = tracks_by_path(animation)["/meshcat/wmm/robots/paper_wmm/visuals/base_link_0"]
    assert len(floats(track[".position"]["times"])) == pytest.approx(
        scenario2_log.t[-1] * 10, abs=2
    )


def test_a_team_is_drawn_with_distinct_names(tmp_path, paper_robot):
    logs = [synthetic_log(paper_robot, 3.0), synthetic_log(paper_robot, 3.0, y0=1.0)]
    view = MeshcatView([paper_robot, paper_robot], logs)
    moving = np.tile(np.eye(4), (len(logs[0].t), 1, 1))
    view.add_box("payload", (0.4, 0.1, 0.05), moving)
    view.add_frames("grasps", np.stack([moving, moving]))
    path = view.export_html(tmp_path / "team.html")
    commands = decode_html(path)
    roots = {c["path"].split("/")[4] for c in commands if "/wmm/robots/" in c.get("path", "")}
    assert roots == {"paper_wmm", "paper_wmm_1"}
    tracks = tracks_by_path(commands[-1])
    assert ".position" in tracks["/meshcat/wmm/objects/payload"]
    assert {"/meshcat/wmm/objects/grasps/0", "/meshcat/wmm/objects/grasps/1"} <= {
        c["path"] for c in commands if c["type"] == "set_object"
    }


def test_bad_inputs_name_the_field(tmp_path, paper_robot, spatial_robot, scenario2_log):
    with pytest.raises(InvalidParameter, match="^logs: got 2 logs for 1 robots"):
        export_html(paper_robot, [scenario2_log, scenario2_log], tmp_path / "x.html")
    with pytest.raises(InvalidParameter, match=r"^logs\[0\]: .*arm joint columns"):
        export_html(spatial_robot, scenario2_log, tmp_path / "x.html")
    with pytest.raises(InvalidParameter, match="^fps"):
        export_html(paper_robot, scenario2_log, tmp_path / "x.html", fps=0)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(InvalidParameter, match="^path: cannot write"):
        export_html(paper_robot, scenario2_log, blocker / "x.html")
    with pytest.raises(InvalidParameter, match="^size"):
        MeshcatView(paper_robot, scenario2_log).add_box("b", (1, -1, 1), np.eye(4))


def test_live_view_draws_a_running_simulation_without_changing_it(paper_robot):
    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin.scenarios import scenario
    from wmm_pin.sim import simulate
    from wmm_pin.trajectory import PostureTrajectory
    from wmm_pin.viz.live_view import LiveView

    scen = scenario("1")
    trajectory = PostureTrajectory(paper_robot, scen.start, scen.goal)
    plain = simulate(paper_robot, SlidingModeTracker(paper_robot), trajectory, duration=1.0)
    view = MeshcatView(paper_robot)
    waits: list[float] = []
    live = LiveView(view, fps=30, speed=0.5, sleep=waits.append, clock=lambda: 0.0)
    followed = simulate(
        paper_robot, SlidingModeTracker(paper_robot), trajectory, duration=1.0, observers=[live]
    )
    assert np.array_equal(plain.x, followed.x) and np.array_equal(plain.q, followed.q)
    assert followed.meta["controller"] == "SlidingModeTracker"  # the real controller
    assert live.frames == 31
    # at half speed, with a clock that stands still, the frame drawn at t waits until 2 t; frames
    # are drawn at the first sample at or after each 1/30 s
    drawn = np.ceil(np.arange(1, 31) / 30.0 / 1e-3 - 1e-6) * 1e-3
    np.testing.assert_allclose(waits, 2.0 * drawn, rtol=1e-9)
    trail = [c for c in view.commands() if "/wmm/live/" in c.decode("latin-1", "replace")]
    assert trail  # the live end-effector trail was drawn


def test_replay_paces_frames_at_the_requested_speed(paper_robot, scenario2_log):
    view = MeshcatView(paper_robot, scenario2_log)
    waits: list[float] = []
    frames = view.replay(speed=1e6, fps=10, sleep=waits.append)
    assert frames == pytest.approx(scenario2_log.t[-1] * 10, abs=2)
    assert view.replay(speed=math.inf, fps=5) == pytest.approx(scenario2_log.t[-1] * 5, abs=2)
    with pytest.raises(InvalidParameter, match="^speed"):
        view.replay(speed=0)


def panda_on_base_urdf(resolve: bool = True) -> str:
    """The shipped diff-drive base with example-robot-data's Panda fixed on its arm_mount."""
    import example_robot_data

    robots = Path(example_robot_data.getModelPath("panda_description/urdf/panda.urdf")).resolve()
    panda = (robots / "panda_description/urdf/panda.urdf").read_text()
    if resolve:
        panda = panda.replace("package://example-robot-data/robots", str(robots))
    body = panda[panda.index(">", panda.index("<robot")) + 1 : panda.rindex("</robot>")]
    base = urdf_path("diff_drive_base").read_text()
    mount = (
        '<joint name="panda_mount" type="fixed"><parent link="arm_mount"/>'
        '<child link="panda_link0"/><origin xyz="0 0 0"/></joint>'
    )
    return base.replace("</robot>", body + mount + "</robot>")


@pytest.fixture(scope="module")
def panda_robot():
    robot = WMM.from_urdf_string(panda_on_base_urdf(), "panda_hand_tcp")
    assert robot.n_arm == 7
    return robot


def test_panda_on_a_base_for_20_s_is_under_20_mb(tmp_path, panda_robot):
    log = synthetic_log(panda_robot, 20.0)
    start = time.perf_counter()
    path = export_html(panda_robot, log, tmp_path / "panda.html")
    elapsed = time.perf_counter() - start
    size = path.stat().st_size
    print(f"panda on base, 20 s: {size / 1e6:.2f} MB in {elapsed:.2f} s")
    assert size < 20e6
    commands = decode_html(path)
    meshes = [
        c
        for c in commands
        if c["type"] == "set_object" and c["object"]["object"].get("format") == "dae"
    ]
    assert len(meshes) == 11  # link0..7, hand, two fingers
    # Each mesh file is in the page once: the two fingers share finger.dae.
    texts = [b for b in decode_html.blobs if isinstance(b, str)]
    assert len(texts) == len(set(texts)) == 10


def test_package_uris_resolve_from_example_robot_data_and_missing_meshes_are_named(tmp_path):
    from wmm_pin.errors import ViewerError

    robot = WMM.from_urdf_string(panda_on_base_urdf(resolve=False), "panda_hand_tcp")
    view = MeshcatView(robot, synthetic_log(robot, 0.5))
    assert sum("/visuals/panda_" in c.decode("latin-1") for c in view.commands()) >= 11
    broken = WMM.from_urdf_string(
        panda_on_base_urdf(resolve=False).replace("package://example-robot-data", "package://nope"),
        "panda_hand_tcp",
    )
    with pytest.raises(ViewerError, match="20 mesh file.s. not found .the first: 'package://nope"):
        MeshcatView(broken)
    with pytest.raises(ViewerError, match="no log to show"):
        MeshcatView(robot).show(0.0)


def test_a_team_carries_each_mesh_once(tmp_path, panda_robot):
    logs = [synthetic_log(panda_robot, 2.0), synthetic_log(panda_robot, 2.0, y0=1.5)]
    one = export_html(panda_robot, logs[0], tmp_path / "one.html").stat().st_size
    two = export_html([panda_robot, panda_robot], logs, tmp_path / "two.html").stat().st_size
    assert two < 1.05 * one


def test_wmm_scenario_2_html_writes_the_animation(tmp_path):
    import subprocess
    import sys

    target = tmp_path / "out" / "s2.html"
    result = subprocess.run(
        [sys.executable, "-m", "wmm_pin.cli", "scenario", "2", "--html", str(target)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f"wrote {target}" in result.stdout
    commands = decode_html(target)
    assert commands[-1]["type"] == "set_animation"
