"""The camera frames the robot, the light meshes keep their shape, the keyframes their motion.

No browser: the pictures' pixels are computed with meshcat's pinhole camera (75 degrees of
vertical field of view) from points placed by Pinocchio's own geometry placements.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from wmm_pin import InvalidParameter, State
from wmm_pin.cli import main
from wmm_pin.viz.animation import ANGLE_TOL, POSITION_TOL, keyframes
from wmm_pin.viz.camera import Camera
from wmm_pin.viz.display_mesh import cluster, vertex_normals

WIDTH, HEIGHT = 960, 540  # the README's pictures


def pixels(camera: tuple[np.ndarray, np.ndarray], points: np.ndarray) -> np.ndarray:
    """(column, row) of world points (K, 3) in a WIDTH x HEIGHT picture."""
    target, position = camera
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(points) - position
    depth = d @ forward
    assert (depth > 0).all()
    half = math.tan(math.radians(75.0) / 2)
    x = (d @ right) / (depth * half * WIDTH / HEIGHT)
    y = (d @ up) / (depth * half)
    return np.column_stack([(x + 1) / 2 * WIDTH, (1 - y) / 2 * HEIGHT])


def visual_points(robot, state: State, wheels=(0.0, 0.0)) -> np.ndarray:
    """Points on every visual of ``robot`` (mesh vertices, shape bounding-box corners) [m]."""
    from wmm_pin.viz.drawn_robot import visual_geometry

    geometry = visual_geometry(robot, [])
    model = robot.full_model
    data, gdata = model.createData(), geometry.createData()
    pin.forwardKinematics(model, data, robot.full_configuration(state, wheels))
    pin.updateGeometryPlacements(model, data, geometry, gdata)
    points = []
    for obj, placement in zip(geometry.geometryObjects, gdata.oMg, strict=True):
        shape = obj.geometry
        if hasattr(shape, "num_tris"):
            local = np.asarray(shape.vertices())[::7]
        else:
            shape.computeLocalAABB()
            lo, hi = shape.aabb_local.min_, shape.aabb_local.max_
            local = np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1])
                              for c in (lo[2], hi[2])])  # fmt: skip
        points.append(local @ placement.rotation.T + placement.translation)
    return np.vstack(points)


# ---------------------------------------------------------------------------- camera words
def test_camera_words_are_parsed_and_bad_ones_name_the_field():
    assert Camera.parse(None) == Camera("follow")
    assert Camera.parse(["overview"]).mode == "overview"
    fixed = Camera.parse("fixed 1 -3 2 0 0 0.5")
    assert fixed.position == (1.0, -3.0, 2.0) and fixed.target == (0.0, 0.0, 0.5)
    for bad in ("sideways", "fixed 1 2 3", "fixed 1 2 3 a 0 0", "fixed 1 1 1 1 1 1",
                "follow 2", "fixed nan 0 0 0 0 0", ""):  # fmt: skip
        with pytest.raises(InvalidParameter, match="^camera: "):
            Camera.parse(bad.split())


def test_the_cli_rejects_a_bad_camera_before_running(capsys):
    assert main(["scenario", "2", "--html", "never.html", "--camera", "fixed", "1", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wmm: error: camera: fixed needs six numbers") and err.count("\n") == 1


# ---------------------------------------------------------------------------- framing
@pytest.fixture(scope="module")
def panda_circle():
    from wmm_pin.experiments import experiment_from_dict, run_experiment

    tables = {"robot": {"arm": "panda"}, "path": {"kind": "circle"}, "sim": {"dt": 0.01}}
    return run_experiment(experiment_from_dict(tables, "track"))


@pytest.mark.parametrize("mode", ["follow", "overview"])
def test_nothing_of_the_panda_is_cut_off(panda_circle, mode):
    from wmm_pin.viz.animation import sample_index
    from wmm_pin.viz.meshcat_view import MeshcatView

    robot, log = panda_circle.robot, panda_circle.log
    view = MeshcatView(robot, log, camera=mode)
    for t in np.linspace(0.0, log.t[-1], 7):
        k = sample_index(log, t)
        state = State(log.x[k], log.y[k], log.phi[k], log.q[k])
        uv = pixels(view.camera_at(t), visual_points(robot, state, tuple(log.wheel_angles[k])))
        assert uv.min(axis=0).min() > 0 and (uv.max(axis=0) < [WIDTH, HEIGHT]).all(), t
        span = uv.max(axis=0) - uv.min(axis=0)
        if mode == "follow":  # and the robot fills a sensible part of the picture
            assert span[1] > 0.3 * HEIGHT, (t, span)


def test_the_default_scenario_2_picture_shows_the_chassis_at_least_60_pixels_wide(
    paper_robot, scenario2_log
):
    from wmm_pin.viz.meshcat_view import MeshcatView

    log = scenario2_log
    view = MeshcatView(paper_robot, log)
    k = int(np.searchsorted(log.t, 6.0, side="right") - 1)
    # the chassis box of paper_wmm.urdf: 0.38 x 0.05 x 0.06 m, 0.12 m ahead of the axle, 0.07 up
    corners = np.array([[x, y, z] for x in (-0.19, 0.19) for y in (-0.025, 0.025)
                        for z in (-0.03, 0.03)]) + [0.12, 0.0, 0.07]  # fmt: skip
    c, s = math.cos(log.phi[k]), math.sin(log.phi[k])
    world = corners @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) + [log.x[k], log.y[k], 0]
    uv = pixels(view.camera_at(6.0), world)
    assert uv[:, 0].max() - uv[:, 0].min() >= 60


def test_the_follow_camera_keeps_its_distance_and_moves_with_the_robot(paper_robot, scenario2_log):
    from wmm_pin.viz.meshcat_view import MeshcatView

    view = MeshcatView(paper_robot, scenario2_log)
    (t0, p0), (t1, p1) = view.camera_at(0.0), view.camera_at(9.0)
    assert np.linalg.norm(p0 - t0) == pytest.approx(np.linalg.norm(p1 - t1))
    k = int(np.searchsorted(scenario2_log.t, 9.0, side="right") - 1)
    base = np.array([scenario2_log.x[k], scenario2_log.y[k]])
    assert np.linalg.norm(t1[:2] - base) < 0.5  # centred on the robot (its arm reaches 0.85 m)
    assert np.linalg.norm(t1 - t0) > 1.0


def test_a_fixed_camera_is_where_it_is_told(paper_robot, scenario2_log):
    from wmm_pin.viz.meshcat_view import MeshcatView

    view = MeshcatView(paper_robot, scenario2_log, camera="fixed 1 -3 2 0.5 0 0")
    for t in (0.0, 7.0):
        target, position = view.camera_at(t)
        np.testing.assert_allclose(position, [1, -3, 2])
        np.testing.assert_allclose(target, [0.5, 0, 0])


# ---------------------------------------------------------------------------- light meshes
def uv_sphere(radius: float, rings: int, segments: int) -> tuple[np.ndarray, np.ndarray]:
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    body = np.column_stack([np.sin(t).ravel() * np.cos(p).ravel(),
                            np.sin(t).ravel() * np.sin(p).ravel(), np.cos(t).ravel()])  # fmt: skip
    vertices = radius * np.vstack([[0, 0, 1], body, [0, 0, -1]])
    faces = []
    index = lambda i, j: 1 + i * segments + j % segments  # noqa: E731
    for j in range(segments):
        faces.append([0, index(0, j), index(0, j + 1)])
        faces.append([len(vertices) - 1, index(rings - 2, j + 1), index(rings - 2, j)])
        for i in range(rings - 2):
            a, b, c, d = index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)
            faces += [[a, b, c], [a, c, d]]
    return vertices, np.array(faces)


def test_clustering_keeps_a_sphere_round_under_the_budget():
    vertices, faces = uv_sphere(0.1, 100, 120)
    assert len(faces) > 20000
    light, light_faces, origin = cluster(vertices, faces, 1500)
    assert 300 < len(light_faces) <= 1500
    radii = np.linalg.norm(light, axis=1)
    cell = 0.2 / (4 * math.sqrt(1500))  # the finest grid tried; coarser ones merge more
    assert np.abs(radii - 0.1).max() < 0.1 * 0.15 and np.abs(radii - 0.1).mean() < 4 * cell
    normals = vertex_normals(light, light_faces)
    outward = np.einsum("ij,ij->i", normals, light / radii[:, None])
    assert np.median(outward) > 0.95  # the faces kept their orientation
    assert cluster(vertices, faces, len(faces))[1] is faces  # light enough: left as it is
    # each kept triangle comes from a triangle of the sphere whose corners merged into its own
    assert np.all(np.linalg.norm(light[light_faces] - vertices[faces[origin]], axis=2) < 0.1 * 0.15)


# ---------------------------------------------------------------------------- keyframes
def test_keyframes_replay_the_motion_within_the_tolerances():
    from scipy.spatial.transform import Rotation, Slerp

    times = np.arange(0, 20.0, 1 / 30)
    positions = np.column_stack([0.3 * times, np.sin(0.7 * times), np.full_like(times, 0.1)])
    angles = np.column_stack([2.0 * times, 0.3 * np.sin(times), np.zeros_like(times)])
    rotations = Rotation.from_euler("zyx", angles)
    kept = keyframes(times, positions, rotations.as_quat())
    assert kept[0] == 0 and kept[-1] == len(times) - 1 and len(kept) < len(times) / 3
    replayed = np.column_stack([np.interp(times, times[kept], positions[kept, k])
                                for k in range(3)])  # fmt: skip
    assert np.linalg.norm(replayed - positions, axis=1).max() <= POSITION_TOL
    slerped = Slerp(times[kept], rotations[kept])(times)
    assert (slerped.inv() * rotations).magnitude().max() <= ANGLE_TOL + 1e-9
    still = keyframes(times, np.zeros_like(positions), np.tile([0, 0, 0, 1.0], (len(times), 1)))
    assert list(still) == [0, len(times) - 1]


def test_the_live_view_follows_the_running_robot(paper_robot):
    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin.scenarios import scenario
    from wmm_pin.sim import simulate
    from wmm_pin.trajectory import PostureTrajectory
    from wmm_pin.viz.live_view import LiveView
    from wmm_pin.viz.meshcat_view import MeshcatView

    scen = scenario("2")
    trajectory = PostureTrajectory(paper_robot, scen.start, scen.goal)
    view = MeshcatView(paper_robot)
    live = LiveView(view, fps=10, speed=None)
    log = simulate(paper_robot, SlidingModeTracker(paper_robot), trajectory, duration=4.0,
                   observers=[live])  # fmt: skip
    import umsgpack

    shifts = [umsgpack.unpackb(c) for c in view.commands()]
    shifts = [c for c in shifts if c["type"] == "set_transform" and c["path"] == "/meshcat"]
    shift = np.frombuffer(shifts[-1]["matrix"].data, dtype="<f4").reshape(4, 4).T
    centre = -shift[:3, 3]
    # the last frame drawn is the last sample of the run: the scene is centred on the robot
    assert np.linalg.norm(centre[:2] - [log.x[-1], log.y[-1]]) < 0.5
    assert np.linalg.norm(centre[:2] - [log.x[0], log.y[0]]) > 0.5
