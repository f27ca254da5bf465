"""Frame positions for many configurations at once agree with Pinocchio called once per sample.

The reference is ``pin.forwardKinematics`` + ``pin.updateFramePlacement`` on each row: the
shipped robots, the makers' descriptions of the real-robot fixtures (prismatic lifts, continuous
wheels, fixed-joint chains), and arms with joint axes drawn at random, aligned or not.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.real_robots import REAL_ROBOTS
from wmm_pin import WMM
from wmm_pin.batch_kinematics import FramePositions


def per_sample(model: pin.Model, frame: int, configs: np.ndarray) -> np.ndarray:
    data = model.createData()
    out = np.empty((len(configs), 3))
    for k, config in enumerate(configs):
        pin.forwardKinematics(model, data, config)
        out[k] = pin.updateFramePlacement(model, data, frame).translation
    return out


def random_configs(model: pin.Model, count: int, seed: int) -> np.ndarray:
    pin.seed(seed)
    low = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -3.0)
    high = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, 3.0)
    low, high = np.maximum(low, -10.0), np.minimum(high, 10.0)
    return np.array([pin.randomConfiguration(model, low, high) for _ in range(count)])


ROBOTS = {
    "paper": lambda: WMM.paper(),
    "panda": lambda: WMM.mount("panda"),
    "compact_arm": lambda: WMM.mount("compact_arm"),
    **{r.key: (lambda r=r: WMM.from_urdf(r.file, r.ee_frame)) for r in REAL_ROBOTS},
}


@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_frame_of_the_shipped_and_real_robots(name):
    robot = ROBOTS[name]()
    model = robot.model
    configs = random_configs(model, 40, seed=len(name))
    frames = sorted({robot.ee_frame_id, *range(0, model.nframes, max(1, model.nframes // 12))})
    for frame in frames:
        positions = FramePositions(model, frame)
        assert positions.vectorised, model.frames[frame].name
        np.testing.assert_allclose(
            positions(configs), per_sample(model, frame, configs), atol=1e-12, rtol=0
        )


AXES = st.sampled_from(
    [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1), (-1, 0, 0), (0.3, -0.5, 0.8), (0.0, 0.6, 0.8)]
)
KINDS = st.sampled_from(["revolute", "continuous", "prismatic"])


def chain_urdf(joints: list[tuple[str, tuple, tuple, tuple]]) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(len(joints) + 1))
    body = "".join(
        f'<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/>'
        f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>'
        f'<axis xyz="{" ".join(map(str, axis))}"/>'
        + ('<limit lower="-2" upper="2" effort="1" velocity="1"/>' if kind != "continuous" else "")
        + "</joint>"
        for i, (kind, axis, xyz, rpy) in enumerate(joints)
    )
    return f'<robot name="chain">{links}{body}</robot>'


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(
            KINDS,
            AXES,
            st.tuples(*[st.floats(-0.5, 0.5)] * 3),
            st.tuples(*[st.floats(-3.1, 3.1)] * 3),
        ),
        min_size=1,
        max_size=6,
    )
)
def test_chains_of_random_joints_on_a_planar_root(joints):
    model = pin.buildModelFromXML(chain_urdf(joints), pin.JointModelPlanar())
    configs = random_configs(model, 16, seed=len(joints))
    frame = model.getFrameId(f"l{len(joints)}")
    positions = FramePositions(model, frame)
    assert positions.vectorised
    np.testing.assert_allclose(positions(configs), per_sample(model, frame, configs), atol=1e-12)


def test_a_kind_it_does_not_map_falls_back_to_pinocchio():
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Random(), "ball")
    frame = model.addFrame(pin.Frame("tip", joint, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    positions = FramePositions(model, frame)
    assert not positions.vectorised
    configs = np.array([pin.randomConfiguration(model) for _ in range(5)])
    np.testing.assert_allclose(positions(configs), per_sample(model, frame, configs), atol=1e-12)
