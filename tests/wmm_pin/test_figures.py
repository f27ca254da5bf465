"""The paper figures: one unit per axes, both starts marked, the added panels named."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from controllers.sliding_mode import SlidingModeTracker  # noqa: E402
from wmm_pin.scenarios import SCENARIOS, displaced_start  # noqa: E402
from wmm_pin.sim import simulate  # noqa: E402
from wmm_pin.trajectory import PostureTrajectory  # noqa: E402
from wmm_pin.viz.figures import (  # noqa: E402
    error_figure,
    figure_subjects,
    path_figure,
    pyplot,
    write_figures,
)


@pytest.fixture(scope="module")
def short_run(paper_robot):
    table = SCENARIOS["2"]
    traj = PostureTrajectory(paper_robot, table.start, table.goal)
    start = displaced_start(traj.at(0.0), table.initial_error)
    tracker = SlidingModeTracker(paper_robot, period=0.02)
    return simulate(paper_robot, tracker, traj, dt=0.02, initial_state=start, duration=2.0)


def test_error_axes_carry_one_unit_each(paper_robot, short_run):
    fig = error_figure(paper_robot, short_run, "errors")
    try:
        labels = [ax.get_ylabel() for ax in fig.axes]
        assert labels == [
            "position error [m]",
            "heading error [rad]",
            "joint errors [rad]",
            "error norm [m]",
        ]
        first = fig.axes[0].get_lines()
        np.testing.assert_array_equal(first[0].get_ydata(), short_run.x_e)
        np.testing.assert_array_equal(first[1].get_ydata(), short_run.y_e)
        assert [line.get_label() for line in fig.axes[1].get_lines()] == ["phi_e"]
    finally:
        pyplot().close(fig)


def test_path_marks_the_desired_and_the_real_starts(paper_robot, short_run):
    fig = path_figure(paper_robot, short_run, "path")
    try:
        marks = {line.get_label(): line.get_xydata()[0] for line in fig.axes[0].get_lines()}
        # Table 2: the desired end effector starts at (0, 0); the real one is displaced with
        # the base by (x_e, y_e) = (-0.2, -0.6) in the desired frame (phi_d = 0 at t = 0)
        np.testing.assert_allclose(marks["end-effector start, desired"], (0.0, 0.0), atol=1e-12)
        np.testing.assert_allclose(marks["end-effector start, real"], (-0.2, -0.6), atol=1e-12)
        np.testing.assert_allclose(
            marks["base start, real"] - marks["base start, desired"], (-0.2, -0.6), atol=1e-12
        )
    finally:
        pyplot().close(fig)


def test_titles_name_the_panels_beyond_the_paper(paper_robot, short_run, tmp_path):
    assert "added: joint angles" in figure_subjects((9, 10, 11))[1]
    assert "added" not in figure_subjects((6, 7, 8))[1]  # the paper's Fig. 7 has the joints
    assert "added: joint errors; error norms" in figure_subjects((9, 10, 11))[2]
    written = write_figures(paper_robot, short_run, tmp_path, (9, 10, 11), "Scenario 2")
    assert [p.name for p in written] == ["path.png", "velocities.png", "errors.png"]
