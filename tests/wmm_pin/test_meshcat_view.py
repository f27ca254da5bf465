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
CHASSIS = "/meshcat/wmm/robots/paper_wmm/root_joint/base_link_0"
LEFT_WHEEL = "/meshcat/wmm/robots/paper_wmm/left_wheel_joint/left_wheel_0"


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


def static_transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    """The last ``set_transform`` of each path, as a 4 x 4 matrix."""
    out = {}
    for c in commands:
        if c["type"] == "set_transform":
            out[c["path"]] = floats(c["matrix"]).reshape(4, 4).T.astype(float)
    return out


def quat_matrix(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def track_pose(track: dict[str, dict], t: float) -> np.ndarray:
    """A body's pose at ``t`` as three.js plays its keyframes (linear positions, scipy's slerp)."""
    from scipy.spatial.transform import Rotation, Slerp

    times = floats(track[".position"]["times"]).astype(float)
    positions = floats(track[".position"]["values"]).reshape(-1, 3)
    quats = floats(track[".quaternion"]["values"]).reshape(-1, 4)
    t = float(np.clip(t, times[0], times[-1]))
    pose = np.eye(4)
    pose[:3, 3] = [np.interp(t, times, positions[:, k]) for k in range(3)]
    if len(times) == 1:
        pose[:3, :3] = quat_matrix(quats[0])
    else:
        pose[:3, :3] = Slerp(times, Rotation.from_quat(quats))([t]).as_matrix()[0]
    return pose


def geometry_pose(commands: list[dict], animation: dict, path: str, t: float) -> np.ndarray:
    """World pose of the geometry node ``path`` at ``t``: its body's track, then its placement."""
    body = path.rsplit("/", 1)[0]
    return track_pose(tracks_by_path(animation)[body], t) @ static_transforms(commands)[path]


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


def test_every_visual_is_embedded_once_and_one_track_per_body(s2_html, paper_robot):
    commands = decode_html(s2_html[0])
    visuals = [c["path"] for c in commands if c["type"] == "set_object" and "/robots/" in c["path"]]
    assert len(visuals) == len(set(visuals)) == 8  # base (2), arm base, 2 links, tool, 2 wheels
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert commands[-1] is animation
    tracks = tracks_by_path(animation)
    bodies = {path.rsplit("/", 1)[0] for path in visuals}
    assert len(bodies) < len(visuals)  # the chassis and the arm base share the base's track
    for body in bodies:
        assert {".position", ".quaternion"} == set(tracks[body])
    animated = {p for p in tracks if p.startswith("/meshcat/wmm/robots/")}
    assert animated == bodies  # no geometry has a track of its own


def test_keyframes_are_frames_of_the_fps_and_only_those_the_motion_needs(s2_html, scenario2_log):
    (animation,) = [c for c in decode_html(s2_html[0]) if c["type"] == "set_animation"]
    track = tracks_by_path(animation)["/meshcat/wmm/robots/paper_wmm/root_joint"]
    times = floats(track[".position"]["times"]).astype(float)
    duration = scenario2_log.t[-1]
    frames = np.arange(math.floor(duration * FPS + 1e-9) + 1) / FPS
    frames = np.append(frames, duration) if frames[-1] < duration - 1e-9 else frames
    assert times[0] == 0 and times[-1] == pytest.approx(duration, abs=1e-4)
    assert np.abs(times[:, None] - frames[None, :]).min(axis=1).max() < 1e-5  # every key a frame
    assert len(times) < 0.5 * len(frames)


def test_chassis_follows_the_logged_base_pose_between_keyframes(s2_html, scenario2_log):
    # The chassis box's origin is 0.12 m ahead of the axle centre and 0.07 m up (paper_wmm.urdf);
    # checked at every frame of the animation, most of them interpolated by the player.
    log = scenario2_log
    commands = decode_html(s2_html[0])
    animation = commands[-1]
    worst = 0.0
    for t in np.arange(0.0, log.t[-1], 1 / FPS):
        k = int(np.searchsorted(log.t, t + 1e-6, side="right") - 1)
        pose = geometry_pose(commands, animation, CHASSIS, t)
        expected = [
            log.x[k] + 0.12 * np.cos(log.phi[k]),
            log.y[k] + 0.12 * np.sin(log.phi[k]),
            0.07,
        ]
        worst = max(worst, float(np.linalg.norm(pose[:3, 3] - expected)))
    assert worst < 1.2e-3  # the keyframe tolerance (1 mm) and float32


def test_wheels_turn_by_the_logged_wheel_angles(s2_html, scenario2_log):
    log = scenario2_log
    commands = decode_html(s2_html[0])
    animation = commands[-1]
    for t in (0.0, 4.0, 8.5, log.t[-1]):
        k = int(np.searchsorted(log.t, t + 1e-6, side="right") - 1)
        rot = geometry_pose(commands, animation, LEFT_WHEEL, t)[:3, :3]
        phi, theta = log.phi[k], log.wheel_angles[k, 0]
        rz = np.array([[np.cos(phi), -np.sin(phi), 0], [np.sin(phi), np.cos(phi), 0], [0, 0, 1]])
        ry = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0],
                       [-np.sin(theta), 0, np.cos(theta)]])  # fmt: skip
        rx = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # the cylinder's rpy = (pi/2, 0, 0)
        assert np.abs(rot - rz @ ry @ rx).max() < 1e-2  # 5 mrad keyframe tolerance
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


def test_lower_fps_gives_keyframes_on_a_coarser_grid(tmp_path, paper_robot, scenario2_log):
    path = export_html(paper_robot, scenario2_log, tmp_path / "s2_10.html", fps=10)
    (animation,) = [c for c in decode_html(path) if c["type"] == "set_animation"]
    track = tracks_by_path(animation)["/meshcat/wmm/robots/paper_wmm/root_joint"]
    times = floats(track[".position"]["times"]).astype(float)
    on_grid = np.abs(times * 10 - np.round(times * 10)) < 1e-3
    assert on_grid[:-1].all() and len(times) <= scenario2_log.t[-1] * 10 + 2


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


def test_panda_on_a_base_for_20_s_is_under_3_mb_with_light_meshes(tmp_path, panda_robot):
    from wmm_pin.viz.display_mesh import DISPLAY_TRIANGLES

    log = synthetic_log(panda_robot, 20.0)
    path = export_html(panda_robot, log, tmp_path / "panda.html")
    assert path.stat().st_size < 3e6
    commands = decode_html(path)
    meshes = {
        c["path"].rsplit("/", 1)[-1]: c["object"]
        for c in commands
        if c["type"] == "set_object" and "/panda_" in c["path"]
    }
    assert len(meshes) == 11  # link0..7, hand, two fingers
    for name, obj in meshes.items():
        if name.startswith(("panda_leftfinger", "panda_rightfinger")):  # 624 triangles: as is
            assert obj["object"]["format"] == "dae"
            continue
        (geometry,) = obj["geometries"]
        triangles = len(geometry["data"]["index"]["array"].data) // 12
        assert 100 < triangles <= DISPLAY_TRIANGLES
        assert len(geometry["data"]["attributes"]["normal"]["array"].data) == len(
            geometry["data"]["attributes"]["position"]["array"].data
        )
    # Each mesh is in the page once: the two fingers share finger.dae.
    assert len(decode_html.blobs) == len({repr(b) for b in decode_html.blobs})
    assert sum(isinstance(b, str) for b in decode_html.blobs) == 1


def test_package_uris_resolve_from_example_robot_data_and_missing_meshes_are_named(tmp_path):
    from wmm_pin.errors import ViewerError

    robot = WMM.from_urdf_string(panda_on_base_urdf(resolve=False), "panda_hand_tcp")
    view = MeshcatView(robot, synthetic_log(robot, 0.5))
    assert sum("/panda_link" in c.decode("latin-1") for c in view.commands()) >= 9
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
    beside = Log.load_npz(target.with_suffix(".npz"))  # the full-rate log, not in the page
    assert f"wrote {target.with_suffix('.npz')}" in result.stdout
    assert beside.dt == pytest.approx(1e-3) and beside.t[-1] > 12.0
