"""Slips of the paper's print that docs/equations.md corrects, checked independently."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.conftest import PAPER_L1, PAPER_L2
from wmm_pin import State
from wmm_pin.kinematics import arc_step, ee_position, mount_position


def test_reach_premise_is_the_law_of_cosines_in_theta_2(paper_robot, rng):
    """Ineq. (6): |E - M|^2 = L1^2 + L2^2 + 2 L1 L2 cos(theta_2), whatever phi_R and theta_1, so
    the premise of the printed bound is |cos(theta_2)| <= 1 and it gives both radii."""
    for _ in range(200):
        phi, theta1, theta2 = rng.uniform(-math.pi, math.pi, 3)
        state = State(rng.uniform(-3, 3), rng.uniform(-3, 3), phi, [theta1, theta2])
        arm = ee_position(paper_robot, state) - mount_position(paper_robot, state)
        reach2 = float(np.sum(arm[:2] ** 2))
        expected = PAPER_L1**2 + PAPER_L2**2 + 2 * PAPER_L1 * PAPER_L2 * math.cos(theta2)
        assert reach2 == pytest.approx(expected, abs=1e-12)
        assert (PAPER_L1 - PAPER_L2) ** 2 - 1e-12 <= reach2 <= (PAPER_L1 + PAPER_L2) ** 2 + 1e-12


def test_error_dynamics_of_eq_10():
    """x_e', y_e' and their derivatives (docs/equations.md) against finite differences.

    A unicycle driven by smooth v(t), w(t) against a reference unicycle with its own v_d, w_d: the
    acceleration in y_e'' is the base's own v' (the print's "v_r'" in eq. 14 is v_R').
    """
    h, n = 1e-4, 40000

    def v(t):
        return 0.3 + 0.2 * math.sin(1.3 * t)

    def w(t):
        return 0.5 * math.cos(0.7 * t)

    def vd(t):
        return 0.4 + 0.1 * math.cos(0.9 * t)

    def wd(t):
        return 0.3 * math.sin(1.1 * t)

    times = np.arange(n + 1) * h
    real, ref = [(0.1, -0.2, 0.3)], [(0.0, 0.0, 0.0)]
    for t in times[:-1]:
        for poses, speed, rate in ((real, v, w), (ref, vd, wd)):
            x, y, phi = poses[-1]
            # midpoint speeds: second-order accurate integration of the smooth inputs
            ds, dphi = speed(t + h / 2) * h, rate(t + h / 2) * h
            poses.append((*arc_step(x, y, phi, ds, dphi), phi + dphi))
    real_a, ref_a = np.array(real), np.array(ref)
    c, s = np.cos(ref_a[:, 2]), np.sin(ref_a[:, 2])
    dx, dy = real_a[:, 0] - ref_a[:, 0], real_a[:, 1] - ref_a[:, 1]
    xe, ye = c * dx + s * dy, -s * dx + c * dy
    pe = real_a[:, 2] - ref_a[:, 2]
    vs, ws = np.vectorize(v)(times), np.vectorize(w)(times)
    vds, wds = np.vectorize(vd)(times), np.vectorize(wd)(times)
    xe_dot = vs * np.cos(pe) - vds + wds * ye
    ye_dot = vs * np.sin(pe) - wds * xe

    def d(a):
        return (a[2:] - a[:-2]) / (2 * h)

    inner = slice(1, -1)
    np.testing.assert_allclose(d(xe), xe_dot[inner], atol=1e-6)
    np.testing.assert_allclose(d(ye), ye_dot[inner], atol=1e-6)
    v_dot, vd_dot, wd_dot = d(vs), d(vds), d(wds)
    xe_ddot = (v_dot * np.cos(pe[inner]) - (vs * np.sin(pe) * (ws - wds))[inner] - vd_dot
               + wd_dot * ye[inner] + wds[inner] * ye_dot[inner])  # fmt: skip
    ye_ddot = (v_dot * np.sin(pe[inner]) + (vs * np.cos(pe) * (ws - wds))[inner]
               - wd_dot * xe[inner] - wds[inner] * xe_dot[inner])  # fmt: skip
    np.testing.assert_allclose(d(xe_dot), xe_ddot, atol=1e-5)
    np.testing.assert_allclose(d(ye_dot), ye_ddot, atol=1e-5)
