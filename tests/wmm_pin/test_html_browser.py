"""An exported animation opened in headless Chromium: the robot is drawn where it stands, and moves.

Skipped when no Chromium is found, unless ``WMM_REQUIRE_BROWSER=1`` (``.ci/run`` sets it in CI),
in which case a missing browser fails the test.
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


@pytest.fixture(scope="module")
def shots(browser, tmp_path_factory, paper_robot, run_log):
    import matplotlib.image

    from wmm_pin.viz.meshcat_view import MeshcatView

    folder = tmp_path_factory.mktemp("browser")
    view = MeshcatView(paper_robot, run_log)
    html = view.export_html(folder / "s2.html")
    images = {}
    for t in TIMES:
        png = screenshot(html, folder / f"t{t:g}.png", t, size=SIZE, browser=browser)
        images[t] = matplotlib.image.imread(png)[..., :3].astype(float)
    return view, images, html


def project(view, point) -> tuple[int, int]:
    """Pixel (column, row) of a world point, with meshcat's camera looking at view.camera."""
    target, position = view.camera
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
    return image[max(row - half, 0) : row + half, max(col - half, 0) : col + half]


def test_the_robot_is_drawn_where_it_stands_and_moves(shots, run_log):
    view, images, _ = shots
    first, later = images[TIMES[0]], images[TIMES[1]]
    assert first.shape == later.shape == (SIZE[1], SIZE[0], 3)
    # Background: each row's median colour (meshcat's gradient sky and floor; the grid is thin).
    for t, image in images.items():
        pixel = project(view, robot_point(run_log, t))
        assert 0 <= pixel[0] < SIZE[0] and 0 <= pixel[1] < SIZE[1], pixel
        background = np.median(image, axis=1, keepdims=True)
        differs = np.abs(image - background).max(axis=2) > 0.25
        drawn = window(differs, pixel).sum()
        assert drawn >= 40, f"t = {t} s: only {drawn} robot pixels around {pixel}"
    # The animation plays: the two frames differ where the robot was and where it went.
    changed = np.abs(first - later).max(axis=2) > 0.25
    for t in TIMES:
        pixel = project(view, robot_point(run_log, t))
        assert window(changed, pixel).sum() >= 40, f"nothing changed around {pixel} (t = {t} s)"
    far = robot_point(run_log, TIMES[0]) - robot_point(run_log, TIMES[1])
    assert np.linalg.norm(far[:2]) > 1.0  # the two poses are well apart on the floor


def test_the_page_loads_its_scene_and_has_playback_controls(shots, browser):
    _, _, html = shots
    dom = page_dom(html, browser=browser)
    assert 'data-wmm-ready="1"' in dom, "the scene did not load (see #wmm-status)"
    for control in ("Animations", "play", "pause", "reset", "timeScale"):
        assert control in dom


def test_a_live_server_serves_the_scene_to_a_browser(browser, tmp_path, paper_robot, scenario2_log):
    import matplotlib.image

    from wmm_pin.viz.meshcat_server import MeshcatServer
    from wmm_pin.viz.meshcat_view import MeshcatView

    with MeshcatServer() as server:
        view = MeshcatView(paper_robot, scenario2_log, server=server)
        view.replay(speed=math.inf, fps=10)  # the server keeps the last poses for new pages
        png = screenshot(server.web_url, tmp_path / "live.png", size=SIZE, browser=browser)
    image = matplotlib.image.imread(png)[..., :3].astype(float)
    background = np.median(image, axis=1, keepdims=True)
    differs = np.abs(image - background).max(axis=2) > 0.25
    end = project(view, robot_point(scenario2_log, scenario2_log.t[-1]))
    start = project(view, robot_point(scenario2_log, 0.0))
    assert window(differs, end).sum() >= 40  # drawn where the run ended
    assert window(differs, start).sum() < window(differs, end).sum() / 2
