"""Payload and grasps: validation, and grasp points as a rigid transform of the object."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from multi import DuplicateGrasp, Grasp, InvalidTeam, NoGrasps, Payload
from wmm_pin import WmmError


def test_grasp_is_frozen_and_validated():
    grasp = Grasp("a", [0.1, 0.2, 0.3])
    assert grasp.position.tolist() == [0.1, 0.2, 0.3]
    with pytest.raises(ValueError):
        grasp.position[0] = 1.0
    with pytest.raises(InvalidTeam, match=r"grasps\[b\].position"):
        Grasp("b", [0.0, math.nan, 0.0])
    with pytest.raises(InvalidTeam, match="grasp.name"):
        Grasp("", [0.0, 0.0, 0.0])


def test_payload_without_grasps_names_the_field():
    with pytest.raises(NoGrasps, match="payload.grasps") as info:
        Payload("plate", (1.0, 1.0, 0.02), ())
    assert isinstance(info.value, WmmError)
    assert info.value.field == "payload.grasps"


def test_grasps_must_be_distinct():
    with pytest.raises(DuplicateGrasp, match="named 'a'"):
        Payload("bar", (1, 0.1, 0.1), (Grasp("a", (0, 0, 0)), Grasp("a", (1, 0, 0))))
    with pytest.raises(DuplicateGrasp, match="apart"):
        Payload("bar", (1, 0.1, 0.1), (Grasp("a", (0, 0, 0)), Grasp("b", (0.01, 0, 0))))
    with pytest.raises(InvalidTeam, match="payload.shape"):
        Payload("sphere", (1, 1, 1), (Grasp("a", (0, 0, 0)),))


@pytest.mark.parametrize(
    "payload", [Payload.bar(1.2), Payload.plate(0.6, 3), Payload.table(), Payload.plate(2.0, 16)]
)
def test_grasp_points_are_the_object_pose_composed_with_the_grasp_frames(payload, rng):
    pose = (rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0, 1), rng.uniform(-4, 4))
    object_to_world = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, pose[3]), np.array(pose[:3]))
    expected = np.array([object_to_world.act(g.position) for g in payload.grasps])
    points = payload.grasp_points(pose)
    np.testing.assert_allclose(points, expected, atol=1e-12)
    # rigid: every pairwise distance is the one in the object frame
    r = payload.grasp_positions
    for i in range(len(r)):
        for j in range(len(r)):
            assert np.linalg.norm(points[i] - points[j]) == pytest.approx(
                np.linalg.norm(r[i] - r[j]), abs=1e-12
            )
    outline = payload.outline(pose)
    assert outline.shape == (4, 2)
    centre = outline.mean(axis=0)
    np.testing.assert_allclose(centre, pose[:2], atol=1e-12)


def test_plate_ring_and_index():
    plate = Payload.plate(0.6, 4)
    np.testing.assert_allclose(np.linalg.norm(plate.grasp_positions, axis=1), 0.6)
    assert plate.index("g2") == 2
    with pytest.raises(InvalidTeam, match="unknown grasp 'x'; grasps: g0, g1, g2, g3"):
        plate.index("x")
    with pytest.raises(InvalidTeam, match="payload.count"):
        Payload.plate(0.6, 0)
