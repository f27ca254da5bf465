"""With collision avoidance, a step makes one kinematics pass per robot (issue 18's rule).

The collision model's pass (every joint's placement and Jacobian) also gives the end effector's
frame, so the tracker's :func:`ee_frame_state` of the same state runs no second pass. The
passes are counted by wrapping Pinocchio's kinematics functions while the steps run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from controllers.distance_limit import CollisionAvoidance
from controllers.task_space import TaskSpaceTracker
from wmm_pin.ee_paths import line
from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.team import build_team
from wmm_pin.kinematics import ee_frame_state, ee_position, joint_pass
from wmm_pin.robot import WMM
from wmm_pin.scene import Obstacle, Scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PASSES = ("forwardKinematics", "framesForwardKinematics", "computeFrameJacobian",
          "computeJointJacobians")  # fmt: skip


@pytest.fixture
def passes(monkeypatch):
    """A counter of Pinocchio's kinematics passes, by function."""
    counted: dict[str, int] = dict.fromkeys(PASSES, 0)
    for name in PASSES:
        original = getattr(pin, name)

        def wrapped(*args, _original=original, _name=name):
            counted[_name] += 1
            return _original(*args)

        monkeypatch.setattr(pin, name, wrapped)
    return counted


def test_the_joint_pass_gives_the_frame_state_of_a_pass_of_its_own():
    robot = WMM.mount("panda")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        state = robot.ready_state().replace(x=rng.normal(), y=rng.normal(), phi=rng.normal(), q=q)
        joint_pass(robot, state)
        kept = ee_frame_state(robot, state)
        robot._frame_cache = None  # a pass of its own: computeFrameJacobian
        fresh = ee_frame_state(robot, state)
        for a, b in zip(kept, fresh, strict=True):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12)


def test_a_tracker_step_near_an_obstacle_makes_one_pass(passes):
    robot = WMM.mount("panda")
    start = robot.ready_state()
    here = ee_position(robot, start)
    post = Scene((Obstacle("cylinder", (0.05, 0.4), (0.45, 0.45, 0.2)),))
    avoidance = CollisionAvoidance(robot, post)
    tracker = TaskSpaceTracker(robot, avoidance=avoidance)
    path = line(here, here + [0.2, 0.0, 0.0], speed=0.1)
    tracker.reset(start, path.at(0.0))
    state, steps = start, 20
    for name in PASSES:
        passes[name] = 0
    for k in range(steps):
        command = tracker.command(k * 0.01, state, path.at(k * 0.01))
        assert avoidance.contacts.count > 0  # the post is within reach: the geometry placed
        state = state.replace(x=state.x + command.v * 0.01, q=state.q + command.qdot * 0.01)
    assert sum(passes.values()) == steps, passes
    assert passes["computeJointJacobians"] == steps


@pytest.mark.parametrize("centralised", [False, True])
def test_a_team_step_with_avoidance_makes_one_pass_per_robot(passes, centralised):
    exp = experiment_from_dict(
        {
            "team": {"robots": 3},
            "payload": {"kind": "plate"},
            "coordinator": {"mode": "centralised" if centralised else "decentralised"},
            "path": {"kind": "s-curve"},
            "sim": {"dt": 0.01, "duration": 1.0},
            "collisions": {"scene": str(EXAMPLES / "team_obstacles.toml"), "avoidance": True},
        },
        "team",
    )
    team, coordinator, starts = build_team(exp)
    states = list(starts) if starts is not None else list(team.start)
    coordinator.reset(states)
    for name in PASSES:
        passes[name] = 0
    steps = 5
    for k in range(steps):
        commands = coordinator.step(k * 0.01, states)
        states = [
            s.replace(x=s.x + c.v * 0.01, q=s.q + c.qdot * 0.01)
            for s, c in zip(states, commands, strict=True)
        ]
    assert sum(passes.values()) == steps * team.size, passes
