"""Hostile robot files in physics: mutated URDFs that load are built and stepped in MuJoCo.

The physics model reads the description again (casters, masses below the floor, actuators from
the URDF's limits); every case must end in a running plant or a :class:`WmmError`. The cases
mutate the shipped robots' files and the real fixtures that stand in physics (the LoCoBot on a
Create 3, Stretch 3, the TurtleBot3 + OMX, the Husky): numbers replaced by hostile ones.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import strategies as st
from real_robots import FIXTURES
from test_hostile_input import HOSTILE_NUMBERS, NUMBER, mutated_urdf, run_suite

from wmm_pin import WMM, Command

pytest.importorskip("mujoco")

REAL = [
    (FIXTURES / "locobot" / "locobot_wx250s_create3.urdf").read_text(),
    (FIXTURES / "stretch3" / "stretch_description_SE3_eoa_wrist_dw3_tool_sg3.urdf").read_text(),
    (FIXTURES / "turtlebot3_omx" / "turtlebot3_manipulation.urdf").read_text(),
    (FIXTURES / "husky_ur5" / "husky_ur5.urdf").read_text(),  # skid steer: four wheels tied
]
NUMBERS = [*HOSTILE_NUMBERS, "0.5", "-0.3", "10", "1e3", "-1e-3"]


@st.composite
def mutated_real_urdf(draw):
    """A real robot's file with one to three of its numbers replaced."""
    text = draw(st.sampled_from(REAL))
    for _ in range(draw(st.integers(1, 3))):
        spans = [m.span() for m in NUMBER.finditer(text)]
        a, b = draw(st.sampled_from(spans))
        text = text[:a] + draw(st.sampled_from(NUMBERS)) + text[b:]
    return text, None


def run_in_physics(case) -> None:
    from wmm_pin.physics import MujocoPlant

    text, ee = case
    robot = WMM.from_urdf_string(text, ee)
    plant = MujocoPlant(robot)
    plant.reset(robot.ready_state())
    command = Command(0.1, 0.1, np.zeros(robot.n_arm))
    for _ in range(20):
        plant.step(command, 1e-3)
    assert np.isfinite(plant.state.x + plant.state.y + plant.state.phi)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_mutated_urdfs_in_physics():
    counts = run_suite(
        "physics", st.one_of(mutated_urdf(), mutated_real_urdf()), run_in_physics, 120
    )
    assert counts["valid"] > 0
