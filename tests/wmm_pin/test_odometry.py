"""Odometry from simulated encoder counts against the exact arc."""

from __future__ import annotations

import math

import pytest

from wmm_pin import DiffDriveBase, InvalidParameter, Odometry, WheelEncoder


def drive_arc(ticks_per_rev: int, v=0.3, w=0.4, duration=10.0, dt=0.01):
    base = DiffDriveBase(0.04, 0.04)
    enc = WheelEncoder(ticks_per_rev)
    odo = Odometry(base, enc, (0.5, -0.2, 0.1))
    left_rate, right_rate = base.wheel_speeds(v, w)
    worst_pos = worst_phi = 0.0
    steps = round(duration / dt)
    for k in range(1, steps + 1):
        t = k * dt
        x, y, phi = odo.update(enc.count(left_rate * t), enc.count(right_rate * t))
        # the exact arc of constant (v, w) from the same start
        ex = 0.5 + v / w * (math.sin(0.1 + w * t) - math.sin(0.1))
        ey = -0.2 - v / w * (math.cos(0.1 + w * t) - math.cos(0.1))
        worst_pos = max(worst_pos, math.hypot(x - ex, y - ey))
        worst_phi = max(worst_phi, abs(phi - (0.1 + w * t)))
    return odo, worst_pos, worst_phi, v * duration


@pytest.mark.parametrize("ticks", [500, 4096, 100000])
def test_odometry_tracks_a_known_arc_within_the_resolution_bound(ticks):
    odo, worst_pos, worst_phi, length = drive_arc(ticks)
    assert worst_phi <= odo.heading_bound() + 1e-12
    # distance error of at most one tick per wheel, heading error integrated along the path
    assert worst_pos <= 2 * odo.distance_bound() + length * odo.heading_bound()


def test_finer_encoders_track_better():
    errors = [drive_arc(ticks)[1] for ticks in (256, 2560, 25600)]
    assert errors[0] > 5 * errors[1] > 25 * errors[2]


def test_encoder_validation():
    with pytest.raises(InvalidParameter, match="ticks_per_rev"):
        WheelEncoder(0)
    with pytest.raises(InvalidParameter, match="ticks_per_rev"):
        WheelEncoder(12.5)  # type: ignore[arg-type]
