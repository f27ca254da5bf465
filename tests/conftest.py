"""Shared fixtures: one robot per shipped URDF, loaded once per test run."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_pin import WMM, urdf_path

#: The paper's parameters (section 4), used as the independent closed form in tests.
PAPER_D, PAPER_L1, PAPER_L2, PAPER_B, PAPER_R = 0.25, 0.20, 0.40, 0.04, 0.04


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Start the packaging test first: with ``-n 2`` it then runs beside the rest, not after it."""
    items.sort(key=lambda item: item.get_closest_marker("packaging") is None)


@pytest.fixture(scope="session")
def paper_robot() -> WMM:
    return WMM.paper()


@pytest.fixture(scope="session")
def spatial_robot() -> WMM:
    return WMM.from_urdf(urdf_path("spatial_wmm"), "tool")


@pytest.fixture(scope="session", params=["paper", "spatial"])
def any_robot(request, paper_robot, spatial_robot) -> WMM:
    return {"paper": paper_robot, "spatial": spatial_robot}[request.param]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


def random_state(robot: WMM, rng: np.random.Generator):
    from wmm_pin import State

    lo = np.where(np.isfinite(robot.q_lower), robot.q_lower, -np.pi)
    hi = np.where(np.isfinite(robot.q_upper), robot.q_upper, np.pi)
    return State(
        rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi), rng.uniform(lo, hi)
    )


@pytest.fixture(scope="session")
def scenario2_log(paper_robot):
    """The paper's Scenario 2 run by the sliding-mode tracker (about 12.7 s simulated)."""
    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin.scenarios import scenario
    from wmm_pin.sim import simulate
    from wmm_pin.trajectory import PostureTrajectory

    scen = scenario("2")
    trajectory = PostureTrajectory(paper_robot, scen.start, scen.goal)
    return simulate(paper_robot, SlidingModeTracker(paper_robot), trajectory)


@pytest.fixture(scope="session")
def scenario2_mujoco_log(paper_robot):
    """Scenario 2 as ``scenario2_log``, on the MuJoCo plant (the physics extra)."""
    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin.physics import MujocoPlant
    from wmm_pin.scenarios import scenario
    from wmm_pin.sim import simulate
    from wmm_pin.trajectory import PostureTrajectory

    scen = scenario("2")
    trajectory = PostureTrajectory(paper_robot, scen.start, scen.goal)
    plant = MujocoPlant(paper_robot)
    return simulate(paper_robot, SlidingModeTracker(paper_robot), trajectory, plant=plant)


# ---------------------------------------------------------------- mounted arms (issue 4)
#: Robots the arm tests run over: the paper's, three example-robot-data arms on the shipped
#: base, and the project's compact arm.
ARM_ROBOTS = ("paper", "panda", "ur5", "kinova", "compact")


@pytest.fixture(scope="session")
def mounted_robots() -> dict[str, WMM]:
    """Each robot of ``ARM_ROBOTS``, loaded once per test run."""
    robots = {name: WMM.mount(name) for name in ("panda", "ur5", "kinova")}
    robots["compact"] = WMM.mount(urdf_path("compact_arm"))
    robots["paper"] = WMM.paper()
    return robots


def start_state(robot: WMM):
    """A comfortable start: the ready posture (the paper robot: theta = (pi/4, -1.2))."""
    if robot.name == "paper_wmm":
        return robot.neutral_state().replace(q=[np.pi / 4, -1.2])
    return robot.ready_state()
