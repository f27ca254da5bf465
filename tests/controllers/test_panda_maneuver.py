"""The paper's posture-to-posture manoeuvre and sliding-mode tracker, unchanged, on a Panda."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin.sim import simulate
from wmm_pin.trajectory import Posture, PostureTrajectory

DT = 5e-3
GOAL_EE = (3.0, 1.5)
GOAL_PHI = 0.6
#: Joint changes from the Panda's ready posture to the goal posture [rad].
GOAL_DQ = np.array([0.4, 0.2, -0.3, 0.3, 0.2, -0.2, 0.5])


@pytest.fixture(scope="module")
def maneuver(mounted_robots):
    robot = mounted_robots["panda"]
    q0 = robot.ready_state().q
    start = Posture((0.0, 0.0), 0.0, tuple(q0))
    goal = Posture(GOAL_EE, GOAL_PHI, tuple(q0 + GOAL_DQ))
    return robot, goal, PostureTrajectory(robot, start, goal)


@pytest.mark.parametrize("initial_error", [(0.0, 0.0), (-0.2, -0.6)])
def test_panda_reaches_the_final_posture(maneuver, initial_error):
    robot, goal, traj = maneuver
    start = traj.start_state
    c, s = math.cos(start.phi), math.sin(start.phi)
    dx, dy = initial_error  # in the desired frame, as in the paper's scenario 2
    initial = start.replace(x=start.x + c * dx - s * dy, y=start.y + s * dx + c * dy)
    log = simulate(robot, SlidingModeTracker(robot, period=DT), traj, dt=DT, initial_state=initial)
    # against the goal posture itself (end-effector position, heading, joints)
    assert np.hypot(log.ee[-1, 0] - GOAL_EE[0], log.ee[-1, 1] - GOAL_EE[1]) < 1e-3
    assert abs(log.phi[-1] - GOAL_PHI) < 2e-3
    assert np.abs(log.q[-1] - np.array(goal.q)).max() < 2e-3
    assert np.abs(log.lateral_residual).max() < 1e-8
    assert np.all(np.abs(log.qdot) <= robot.qdot_max + 1e-12)
