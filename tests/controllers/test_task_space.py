"""TaskSpaceTracker: the issue's tracking figures per robot, the QP, limits and errors."""

from __future__ import annotations

import math

import numpy as np
import osqp
import pytest

from controllers.task_space import TaskSpaceTracker
from controllers.task_space_gains import TaskSpaceGains
from tests.conftest import ARM_ROBOTS, start_state
from wmm_pin import InvalidParameter, UnreachableTarget
from wmm_pin.ee_paths import circle, line
from wmm_pin.errors import NoSolutionFound, WrongReference
from wmm_pin.kinematics import arm_reach, ee_jacobian, ee_pose, ee_position, mount_position
from wmm_pin.reference import Controller, EEReference, PostureReference
from wmm_pin.sim import simulate
from wmm_pin.tracking import FIGURE_KEYS, tracking_figures

DT = 0.01


def run(robot, controller, traj, state, duration=None):
    if duration is None:
        duration = traj.duration + 3.0
    return simulate(robot, controller, traj, duration=duration, dt=DT, initial_state=state)


#: Initial end-effector error of the issue: 0.1 m (horizontal, so the paper's planar arm can
#: have it too).
INITIAL_ERROR = np.array([0.06, -0.08, 0.0])


def _path(robot, kind: str, offset=None):
    state = start_state(robot)
    start = ee_position(robot, state) + (np.zeros(3) if offset is None else offset)
    if kind == "line":  # 2 m, at 0.4 rad from the base's heading: the base has to turn
        direction = np.array([math.cos(0.4), math.sin(0.4), 0.0])
        return state, line(start, start + 2.0 * direction, speed=0.2)
    # centre on the far side of the end effector from the mount: the far point is out of reach
    radial = (ee_position(robot, state) - mount_position(robot, state))[:2]
    heading = math.atan2(radial[1], radial[0]) - math.pi / 2
    return state, circle(start, 0.5, heading=heading, speed=0.2)


@pytest.fixture(scope="module")
def runs(mounted_robots):
    """One run per (robot, path, initial error), computed once for all the figure tests."""
    cache = {}

    def get(name, kind, with_error=False):
        key = (name, kind, with_error)
        if key not in cache:
            robot = mounted_robots[name]
            state, traj = _path(robot, kind, INITIAL_ERROR if with_error else np.zeros(3))
            controller = TaskSpaceTracker(robot, period=DT)
            log = run(robot, controller, traj, state)
            cache[key] = (robot, state, traj, log, tracking_figures(robot, log))
        return cache[key]

    return get


@pytest.mark.parametrize("kind", ["line", "circle"])
@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_tracks_beyond_reach_with_steady_error_below_1mm(runs, name, kind):
    robot, state, traj, log, figures = runs(name, kind)
    # the path leaves the arm's reach from the start: the base has to move
    _, outer = arm_reach(robot)
    mount = mount_position(robot, state)
    assert np.linalg.norm(traj.points() - mount, axis=1).max() > outer
    assert figures["steady_ee_error_m"] < 1e-3
    assert figures["max_ee_error_m"] < 5e-3
    assert np.linalg.norm(log.ee[-1] - traj.at(traj.duration).position) < 1e-4
    assert figures["max_joint_limit_ratio"] <= 1.0
    assert figures["max_joint_velocity_ratio"] <= 1.0
    assert figures["max_wheel_speed_ratio"] <= 1.0
    assert figures["lateral_velocity_residual_max"] < 1e-8  # round-off of the log map
    assert np.ptp(log.x) + np.ptp(log.y) > 0.5  # the base did move
    assert not log.saturated.any()  # the plant never had to saturate a wheel


@pytest.mark.parametrize("kind", ["line", "circle"])
@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_initial_error_of_10cm_below_1mm_within_5s(runs, name, kind):
    _, _, _, log, figures = runs(name, kind, with_error=True)
    assert np.linalg.norm(log.ee[0] - log.ee_d[0]) == pytest.approx(0.1, abs=1e-9)
    assert figures["time_to_1mm_s"] <= 5.0
    assert figures["max_joint_limit_ratio"] <= 1.0
    assert figures["max_joint_velocity_ratio"] <= 1.0
    assert figures["max_wheel_speed_ratio"] <= 1.0
    assert figures["lateral_velocity_residual_max"] < 1e-8  # round-off of the log map


def test_figures_have_the_issue_keys(runs, mounted_robots):
    robot, state, traj, log, figures = runs("panda", "circle")
    assert tuple(figures) == FIGURE_KEYS
    assert figures["steps"] == log.steps
    short = run(robot, TaskSpaceTracker(robot, period=DT), traj, state, duration=0.5)
    assert short.meta["controller"] == "TaskSpaceTracker"  # no wrapper in between
    assert tracking_figures(robot, short)["step_us_median"] > 0  # the loop timed each call


def test_is_a_controller_and_keeps_one_solver(mounted_robots):
    robot = mounted_robots["panda"]
    state, traj = _path(robot, "line")
    tracker = TaskSpaceTracker(robot)
    assert isinstance(tracker, Controller)
    solver = tracker._solver  # set up once, when the tracker is made
    tracker.reset(state, traj.at(0.0))
    for k in range(5):
        tracker.command(k * DT, state, traj.at(k * DT))
    tracker.reset(state, traj.at(0.0))
    tracker.command(0.0, state, traj.at(0.0))
    assert tracker._solver is solver


def test_qp_is_inspectable_and_solved_exactly_when_no_bound_binds(mounted_robots):
    robot = mounted_robots["panda"]
    state, traj = _path(robot, "line", offset=np.array([0.01, 0.0, 0.0]))
    tracker = TaskSpaceTracker(robot, period=DT)
    tracker.reset(state, traj.at(0.0))
    tracker.command(0.0, state, traj.at(0.0))
    problem = tracker.build_qp(DT, state, traj.at(DT))
    n = robot.n_inputs
    assert problem.P.shape == (n, n) and problem.A.shape == (n + 2, n)
    np.testing.assert_allclose(problem.P, problem.P.T, atol=1e-12)
    assert np.linalg.eigvalsh(problem.P).min() > 0
    b, r = robot.base.half_track, robot.base.wheel_radius
    np.testing.assert_allclose(problem.A[n, :2], [1 / r, -b / r])  # left wheel (eq. 15)
    np.testing.assert_allclose(problem.A[n + 1, :2], [1 / r, b / r])  # right wheel
    # the cost's first term is |J u - x_c|^2 with the Jacobian of the kinematics module
    jac = ee_jacobian(robot, state)
    np.testing.assert_allclose(
        problem.P - np.diag(np.diag(problem.P)),
        (jac[:3].T @ jac[:3]) - np.diag(np.diag(jac[:3].T @ jac[:3])),
        atol=1e-12,
    )
    u = tracker.solve(problem)
    unconstrained = np.linalg.solve(problem.P, -problem.q)
    assert np.all(problem.lower[:n] < unconstrained) and np.all(unconstrained < problem.upper[:n])
    np.testing.assert_allclose(u, unconstrained, atol=1e-5)
    # sliding variable: s = e' + G e with e' from the last command
    g = tracker.gains
    assert np.linalg.norm(problem.sliding[:3] - g.surface * problem.error[:3]) < 1.0


def test_failed_solve_raises_no_solution_found_with_status(mounted_robots):
    robot = mounted_robots["panda"]
    state, traj = _path(robot, "line", offset=np.array([0.05, 0.0, 0.0]))
    tracker = TaskSpaceTracker(
        robot, osqp_settings={"max_iter": 1, "warm_starting": False, "check_termination": 1}
    )
    tracker.reset(state, traj.at(0.0))
    problem = tracker.build_qp(0.5, state, traj.at(0.5))
    exact = tracker.solve(problem)  # no bound binds: solved exactly, osqp is not called
    assert tracker.solved_exactly
    np.testing.assert_allclose(problem.P @ exact, -problem.q, atol=1e-9)
    n = robot.n_inputs
    problem.upper[:n] = np.abs(exact) * 0.5  # now every bound binds: osqp must solve it
    problem.lower[:n] = -np.abs(exact) * 0.5
    with pytest.raises(NoSolutionFound) as info:
        tracker.solve(problem)
    assert not tracker.solved_exactly
    assert info.value.problem is problem
    assert info.value.result.info.status_val == osqp.SolverStatus.OSQP_MAX_ITER_REACHED
    assert "status" in str(info.value)


def test_joint_limit_bounds_slow_down_near_the_limit(mounted_robots):
    robot = mounted_robots["compact"]
    g = TaskSpaceGains()
    q = robot.ready_state().q.copy()
    hi = robot.q_upper[1]
    tracker = TaskSpaceTracker(robot, g)
    for distance, expected in (
        (0.5, robot.qdot_max[1]),
        (0.1, g.limit_gain * (0.1 - g.limit_margin)),
    ):
        q[1] = hi - distance
        state = robot.ready_state().replace(q=q)
        ref = EEReference(0.0, ee_position(robot, state), np.zeros(3), np.zeros(3))
        tracker.reset(state, ref)
        problem = tracker.build_qp(0.0, state, ref)
        assert problem.upper[2 + 1] == pytest.approx(min(expected, robot.qdot_max[1]))


def test_wheel_speed_limit_holds_when_the_path_is_too_fast(mounted_robots):
    robot = mounted_robots["panda"]
    state = start_state(robot)
    start = ee_position(robot, state)
    too_fast = robot.base.max_wheel_speed * robot.base.wheel_radius * 1.5
    traj = line(start, start + np.array([4.0, 0.0, 0.0]), speed=too_fast, accel=2.0, jerk=10.0)
    log = run(robot, TaskSpaceTracker(robot, period=DT), traj, state, duration=4.0)
    figures = tracking_figures(robot, log)
    assert figures["max_wheel_speed_ratio"] == pytest.approx(1.0, abs=1e-9)
    assert figures["max_joint_limit_ratio"] <= 1.0
    assert figures["max_joint_velocity_ratio"] <= 1.0


def test_acceleration_limits(mounted_robots):
    robot = mounted_robots["ur5"]
    state, traj = _path(robot, "line", offset=INITIAL_ERROR)
    limits = np.full(robot.n_inputs, 0.8)
    log = run(robot, TaskSpaceTracker(robot, accel_max=limits, period=DT), traj, state)
    commands = np.column_stack([log.v, log.w, log.qdot])
    accel = np.abs(np.diff(commands, axis=0)) / DT
    assert accel.max() <= 0.8 + 1e-9
    assert tracking_figures(robot, log)["steady_ee_error_m"] < 1e-3


def test_orientation_is_held_when_weighted(mounted_robots):
    robot = mounted_robots["panda"]
    state = start_state(robot)
    pose = ee_pose(robot, state)
    start = pose[:3, 3]
    traj = line(start, start + np.array([1.0, 0.3, 0.0]), speed=0.2, ee_rot=pose[:3, :3])
    tracker = TaskSpaceTracker(robot, TaskSpaceGains(rotation_weight=1.0), period=DT)
    log = run(robot, tracker, traj, state)
    assert tracking_figures(robot, log)["steady_ee_error_m"] < 1e-3
    final = state.replace(x=log.x[-1], y=log.y[-1], phi=log.phi[-1], q=log.q[-1])
    rotation = ee_pose(robot, final)[:3, :3]
    angle = math.acos(np.clip((np.trace(rotation @ pose[:3, :3].T) - 1) / 2, -1, 1))
    assert angle < 1e-3


def test_unreachable_height_and_bad_references_raise(mounted_robots):
    robot = mounted_robots["panda"]
    state = start_state(robot)
    high = ee_position(robot, state) + np.array([0.0, 0.0, 3.0])
    tracker = TaskSpaceTracker(robot)
    ref = EEReference(0.0, high, np.zeros(3), np.zeros(3))
    with pytest.raises(UnreachableTarget, match="height"):
        tracker.reset(state, ref)
    posture = PostureReference(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, state.q, state.q, state.q)
    for call in (tracker.reset, lambda s, r: tracker.command(0.0, s, r)):
        with pytest.raises(WrongReference, match="TaskSpaceTracker tracks an EEReference"):
            call(state, posture)
    with pytest.raises(InvalidParameter, match="surface"):
        TaskSpaceGains(surface=-1.0)
    with pytest.raises(InvalidParameter, match="posture"):
        TaskSpaceTracker(robot, posture=[0.0])
    with pytest.raises(InvalidParameter, match="limit_gain"):
        TaskSpaceTracker(robot, TaskSpaceGains(limit_gain=200.0), period=0.01)


def test_joint_limit_damper_holds_a_joint_pulled_past_its_limit(mounted_robots):
    """A posture term that pulls the wrist past its limit: it stops at the limit less the margin."""
    robot = mounted_robots["compact"]
    state = start_state(robot)
    start = ee_position(robot, state)
    traj = line(start, start + np.array([1.0, 0.0, 0.0]), speed=0.2)
    posture = state.q.copy()
    posture[3] = robot.q_upper[3] + 0.7
    gains = TaskSpaceGains(posture_weight=1.0, posture_gain=2.0)
    tracker = TaskSpaceTracker(robot, gains, posture=posture, period=DT)
    log = run(robot, tracker, traj, state)
    figures = tracking_figures(robot, log)
    assert log.q[:, 3].max() == pytest.approx(robot.q_upper[3] - gains.limit_margin, abs=1e-6)
    assert figures["max_joint_limit_ratio"] < 1.0
    assert figures["max_joint_velocity_ratio"] <= 1.0


def test_joint_centring_moves_limited_joints_towards_mid_range(mounted_robots):
    robot = mounted_robots["ur5"]
    state, traj = _path(robot, "line")
    gains = TaskSpaceGains(posture_weight=0.0, centring_weight=0.05)
    log = run(robot, TaskSpaceTracker(robot, gains, period=DT), traj, state)
    mid = 0.5 * (robot.q_lower + robot.q_upper)
    assert np.linalg.norm(log.q[-1] - mid) < 0.8 * np.linalg.norm(log.q[0] - mid)
    assert tracking_figures(robot, log)["steady_ee_error_m"] < 1e-3


def test_diagnostics_are_logged_each_step(runs):
    robot, state, traj, log, figures = runs("panda", "line", with_error=True)
    assert log.diagnostic_names == ("s_x", "s_y", "s_z", "ee_error")
    error = log.ee_error
    np.testing.assert_allclose(log.diagnostics[:, 3], error, atol=1e-12)
    # the sliding variable decreases in norm once the robot is moving
    s = np.linalg.norm(log.diagnostics[:, :3], axis=1)
    late = log.t > 3.0
    assert s[late].max() < 0.1 * s[(log.t > 0.1) & (log.t < 0.5)].max()


def test_posture_of_continuous_joints_is_taken_the_short_way(mounted_robots):
    robot = mounted_robots["kinova"]  # joints 1, 4 and 6 are continuous
    state = start_state(robot)
    ref = EEReference(0.0, ee_position(robot, state), np.zeros(3), np.zeros(3))
    turned = state.q.copy()
    turned[0] += 2.0 * math.pi
    gradients = []
    for posture in (state.q, turned):
        tracker = TaskSpaceTracker(robot, posture=posture)
        tracker.reset(state, ref)
        gradients.append(tracker.build_qp(0.0, state, ref).q.copy())
    np.testing.assert_allclose(gradients[0], gradients[1], atol=1e-12)


def test_a_joint_starting_inside_its_margin_leaves_it_within_its_velocity_limit(mounted_robots):
    robot = mounted_robots["compact"]
    state = start_state(robot)
    q = state.q.copy()
    q[1] = robot.q_lower[1]  # shoulder on its lower limit, inside the margin
    state = state.replace(q=q)
    gains = TaskSpaceGains(limit_margin=0.5)  # the damper asks 5 x 0.5 = 2.5 rad/s: too fast
    start = ee_position(robot, state)
    traj = line(start, start + np.array([1.0, 0.0, 0.0]), speed=0.2)
    tracker = TaskSpaceTracker(robot, gains, period=DT)
    tracker.reset(state, traj.at(0.0))
    problem = tracker.build_qp(0.0, state, traj.at(0.0))
    n = robot.n_inputs
    assert np.all(problem.lower[2:n] >= -robot.qdot_max - 1e-12)
    assert np.all(problem.upper[2:n] <= robot.qdot_max + 1e-12)
    assert problem.lower[3] == pytest.approx(robot.qdot_max[1])  # out at full speed
    log = run(robot, TaskSpaceTracker(robot, gains, period=DT), traj, state)
    figures = tracking_figures(robot, log)
    assert figures["max_joint_velocity_ratio"] <= 1.0
    assert figures["max_joint_limit_ratio"] <= 1.0


def test_posture_term_makes_the_base_carry_the_arm(mounted_robots):
    """Without it the arm stretches towards its reach boundary; with it the base does the work."""
    robot = mounted_robots["panda"]
    state = start_state(robot)
    start = ee_position(robot, state)
    direction = np.array([math.cos(1.2), math.sin(1.2), 0.0])  # mostly sideways: hard for a base
    traj = line(start, start + 2.0 * direction, speed=0.2)

    def stretch(gains):
        log = run(robot, TaskSpaceTracker(robot, gains, period=DT), traj, state)
        assert tracking_figures(robot, log)["steady_ee_error_m"] < 1e-3
        rows = zip(log.x[::25], log.y[::25], log.phi[::25], log.q[::25], strict=True)
        states = [state.replace(x=x, y=y, phi=phi, q=q) for x, y, phi, q in rows]
        return max(np.linalg.norm(ee_position(robot, s) - mount_position(robot, s)) for s in states)

    reach0 = np.linalg.norm(ee_position(robot, state) - mount_position(robot, state))
    assert stretch(TaskSpaceGains()) < reach0 + 0.01
    assert stretch(TaskSpaceGains(posture_weight=0.0)) > reach0 + 0.1
