"""State, Command and DiffDriveBase: validation and eq. (15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm_pin import Command, DiffDriveBase, InvalidParameter, InvalidState, State


def test_state_is_immutable_and_copies_its_input():
    q = np.array([0.1, 0.2])
    s = State(1, 2, 3, q)
    q[0] = 9.0
    assert s.q[0] == 0.1
    with pytest.raises(ValueError):
        s.q[0] = 1.0
    with pytest.raises(AttributeError):
        s.x = 5.0  # type: ignore[misc]
    assert s.replace(x=4.0).x == 4.0 and s.x == 1.0


@pytest.mark.parametrize(
    ("field", "kwargs"),
    [
        ("x", {"x": math.nan}),
        ("phi", {"phi": math.inf}),
        ("q", {"q": [0.0, math.nan]}),
        ("y", {"y": "north"}),
    ],
)
def test_state_rejects_non_finite_values(field, kwargs):
    values = {"x": 0.0, "y": 0.0, "phi": 0.0, "q": [0.0, 0.0]} | kwargs
    with pytest.raises(InvalidState) as info:
        State(**values)
    assert info.value.field == field


def test_state_of_wrong_size_for_the_robot(paper_robot):
    with pytest.raises(InvalidState, match="arm joints"):
        paper_robot.configuration(State(0, 0, 0, [0.0, 0.0, 0.0]))


def test_command_rejects_nan():
    with pytest.raises(InvalidState, match="w"):
        Command(0.1, math.nan)


def test_wheel_speeds_follow_eq15():
    base = DiffDriveBase(wheel_radius=0.04, half_track=0.04)
    v, w = 0.5, 1.5
    left, right = base.wheel_speeds(v, w)
    assert right == pytest.approx((v + 0.04 * w) / 0.04)
    assert left == pytest.approx((v - 0.04 * w) / 0.04)
    assert base.body_velocity(left, right) == pytest.approx((v, w))
    assert Command(v, w).wheel_speeds(base) == (left, right)


def test_saturation_keeps_curvature_and_respects_the_limit():
    base = DiffDriveBase(0.1, 0.2, max_wheel_speed=5.0)
    v, w = base.saturate(1.0, 3.0)
    assert max(abs(s) for s in base.wheel_speeds(v, w)) == pytest.approx(5.0)
    assert w / v == pytest.approx(3.0)
    assert base.saturate(0.1, 0.1) == (0.1, 0.1)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"wheel_radius": 0.0, "half_track": 0.1}, "wheel_radius"),
        ({"wheel_radius": 0.1, "half_track": -0.1}, "half_track"),
        ({"wheel_radius": math.nan, "half_track": 0.1}, "wheel_radius"),
        ({"wheel_radius": 0.1, "half_track": 0.1, "max_wheel_speed": 0.0}, "max_wheel_speed"),
    ],
)
def test_base_validation(kwargs, field):
    with pytest.raises(InvalidParameter) as info:
        DiffDriveBase(**kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("size", [0, 1, 7])
def test_frozen_floats_gives_new_read_only_float_arrays(size):
    from wmm_pin.state import frozen_floats

    frozen = frozen_floats(size)
    values = [0.1 * k - 0.3 for k in range(size)]
    first, second = frozen(*values), frozen(*values)
    assert first.dtype == np.float64 and first.shape == (size,)
    assert first.tolist() == values and first is not second
    with pytest.raises(ValueError):
        first[...] = 1.0
