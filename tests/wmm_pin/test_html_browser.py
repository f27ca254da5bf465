"""Exported animations opened in headless Chromium: the robots are drawn where they stand, and move.

A single robot (Scenario 2, on each plant) and a team (three Pandas carrying the plate) are
screenshot at two times; the robot's pixels are found where the camera model (meshcat's
perspective camera at the view's :meth:`~wmm_pin.viz.meshcat_view.MeshcatView.camera_at`)
projects it, and the two pictures differ there. Skipped when no Chromium is found, unless
``WMM_REQUIRE_BROWSER=1`` (``.ci/run`` sets it in CI), in which case a missing browser fails.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from wmm_pin.viz.screenshot import find_browser, page_dom, screenshot

SIZE = (800, 600)
FOV_DEG = 75.0  # meshcat's default camera
TIMES = (1.0, 9.0)  # s: near the start, and past the middle of Scenario 2
TEAM_TIMES = (0.5, 5.5)  # s: the team's plate is carried about 1.5 m in between


@pytest.fixture(scope="module")
def browser():
    found = find_browser()
    if found is None:
        if os.environ.get("WMM_REQUIRE_BROWSER") == "1":
            pytest.fail("WMM_REQUIRE_BROWSER=1 but no Chromium found (apt-get install chromium)")
        pytest.skip("no Chromium found (apt-get install chromium, or set WMM_BROWSER)")
    return found


@pytest.fixture(scope="module", params=["kinematic", "mujoco"])
def run_log(request):
    """Scenario 2's log on each plant: a physics run's log is drawn like any other."""
    return request.getfixturevalue(
        "scenario2_log" if request.param == "kinematic" else "scenario2_mujoco_log"
    )


def shoot(browser, html, folder, times):
    import matplotlib.image

    images = {}
    for t in times:
        png = screenshot(html, folder / f"t{t:g}.png", t, size=SIZE, browser=browser, timeout=120)
        images[t] = matplotlib.image.imread(png)[..., :3].astype(float)
    return images


@pytest.fixture(scope="module")
def shots(browser, tmp_path_factory, paper_robot, run_log):
    """The page of ``run_log``, shot at both times (the physics run's at the second only)."""
    from wmm_pin.viz.meshcat_view import MeshcatView

    folder = tmp_path_factory.mktemp("browser")
    view = MeshcatView(paper_robot, run_log)
    html = view.export_html(folder / "s2.html")
    times = TIMES if run_log.meta.get("plant", "kinematic") == "kinematic" else TIMES[1:]
    return view, shoot(browser, html, folder, times), html


@pytest.fixture(scope="module")
def team_shots(browser, tmp_path_factory):
    from wmm_pin.cli._report import draw_payload
    from wmm_pin.experiments import experiment_from_dict, run_experiment
    from wmm_pin.viz.meshcat_view import MeshcatView

    tables = {"team": {"robots": 3}, "payload": {"kind": "plate"}, "path": {"kind": "s-curve"}}
    tables["sim"] = {"duration": 6.0, "dt": 0.01}
    result = run_experiment(experiment_from_dict(tables, "team"))
    folder = tmp_path_factory.mktemp("team")
    view = MeshcatView(result.team.robots, result.log.robots)
    draw_payload(view, result.team, result.log)
    html = view.export_html(folder / "team.html")
    assert html.stat().st_size < 3e6
    return view, shoot(browser, html, folder, TEAM_TIMES), result.log


def project(view, point, t) -> tuple[int, int]:
    """Pixel (column, row) of a world point, with meshcat's camera as the view puts it at t."""
    target, position = view.camera_at(t)
    eye = position - target
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.asarray(point) - target - eye
    depth = d @ forward
    half = math.tan(math.radians(FOV_DEG) / 2)
    ndc_x = (d @ right) / (depth * half * SIZE[0] / SIZE[1])
    ndc_y = (d @ up) / (depth * half)
    return round((ndc_x + 1) / 2 * SIZE[0]), round((1 - ndc_y) / 2 * SIZE[1])


def robot_point(log, t):
    k = int(np.searchsorted(log.t, t, side="right") - 1)
    # the middle of the chassis box: 0.12 m ahead of the axle, 0.07 m up (paper_wmm.urdf)
    return np.array(
        [log.x[k] + 0.12 * math.cos(log.phi[k]), log.y[k] + 0.12 * math.sin(log.phi[k]), 0.07]
    )


def window(image, pixel, half=18):
    col, row = pixel
    assert 0 <= col < SIZE[0] and 0 <= row < SIZE[1], pixel
    return image[max(row - half, 0) : row + half, max(col - half, 0) : col + half]


def drawn_mask(image):
    """Pixels that differ from their row's median colour (meshcat's sky and floor gradient)."""
    background = np.median(image, axis=1, keepdims=True)
    return np.abs(image - background).sum(axis=2) > 0.3


def test_the_robot_is_drawn_where_it_stands_and_moves(shots, run_log):
    view, images, _ = shots
    for t, image in images.items():
        assert image.shape == (SIZE[1], SIZE[0], 3)
        drawn = window(drawn_mask(image), project(view, robot_point(run_log, t), t)).sum()
        assert drawn >= 400, f"t = {t} s: only {drawn} robot pixels at the chassis"
    if len(images) < 2:
        return
    first, later = images[TIMES[0]], images[TIMES[1]]
    # The camera follows, so the robot stays near the middle while the floor and paths move
    # under it: the two frames differ around it.
    changed = np.abs(first - later).max(axis=2) > 0.25
    for t in TIMES:
        pixel = project(view, robot_point(run_log, t), t)
        assert window(changed, pixel).sum() >= 40, f"nothing changed around {pixel} (t = {t} s)"
    far = robot_point(run_log, TIMES[0]) - robot_point(run_log, TIMES[1])
    assert np.linalg.norm(far[:2]) > 1.0  # the two poses are well apart on the floor


def test_each_robot_of_a_team_is_drawn_and_the_team_moves(team_shots):
    view, images, log = team_shots
    for t, image in images.items():
        mask = drawn_mask(image)
        for i, robot_log in enumerate(log.robots):
            k = int(np.searchsorted(robot_log.t, t, side="right") - 1)
            base = [robot_log.x[k], robot_log.y[k], 0.15]  # the mobile base's box
            drawn = window(mask, project(view, base, t)).sum()
            assert drawn >= 150, f"t = {t} s: robot {i} has only {drawn} pixels at its base"
    moved = np.hypot(*(log.object.pose[-1, :2] - log.object.pose[0, :2]))
    assert moved > 0.5
    changed = np.abs(images[TEAM_TIMES[0]] - images[TEAM_TIMES[1]]).max(axis=2) > 0.25
    assert changed.mean() > 0.02  # the floor, paths and arms moved in the picture


def test_the_page_loads_its_scene_and_has_playback_controls(browser, tmp_path, paper_robot):
    from test_meshcat_view import synthetic_log

    from wmm_pin.viz.meshcat_view import export_html

    html = export_html(paper_robot, synthetic_log(paper_robot, 2.0), tmp_path / "short.html")
    dom = page_dom(html, browser=browser)
    assert 'data-wmm-ready="1"' in dom, "the scene did not load (see #wmm-status)"
    for control in ("Animations", "play", "pause", "reset", "timeScale"):
        assert control in dom


def test_a_live_server_serves_the_scene_to_a_browser(browser, tmp_path, paper_robot, scenario2_log):
    import matplotlib.image

    from wmm_pin.viz.meshcat_server import MeshcatServer
    from wmm_pin.viz.meshcat_view import MeshcatView

    with MeshcatServer() as server:
        view = MeshcatView(paper_robot, scenario2_log, server=server, camera="overview")
        view.replay(speed=math.inf, fps=10)  # the server keeps the last poses for new pages
        png = screenshot(server.web_url, tmp_path / "live.png", size=SIZE, browser=browser)
    image = matplotlib.image.imread(png)[..., :3].astype(float)
    differs = drawn_mask(image)
    end = project(view, robot_point(scenario2_log, scenario2_log.t[-1]), 0.0)
    start = project(view, robot_point(scenario2_log, 0.0), 0.0)
    assert window(differs, end).sum() >= 100  # drawn where the run ended
    assert window(differs, start).sum() < window(differs, end).sum() / 2
