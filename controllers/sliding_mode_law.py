"""The sliding-mode law of :mod:`controllers.sliding_mode` over plain floats, one step at a time.

Module functions of floats, lists and the integrator state: ``SlidingModeTracker.command`` calls
them on a :class:`~wmm_pin.state.State` and a reference, and the fused loop of
:func:`wmm_pin.sim.simulate` on the floats it keeps, so the law exists once. Each returns the
new integrator state instead of keeping it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from controllers.sliding_mode_solve import damped_inverse, damped_solve, rows_solve
from wmm_pin.geometry import wrap_angle

__all__ = ["advance", "base_law", "joint_rates"]


def _clamp(z: float, low: float, high: float) -> float:
    return low if z < low else (high if z > high else z)


def base_law(
    law: tuple,
    h: float,
    x: float,
    y: float,
    phi: float,
    x_d: float,
    y_d: float,
    phi_d: float,
    v_d: float,
    vd_dot: float,
    w_d: float,
    wd_dot: float,
    dv: float,
    w: float,
) -> tuple[float, float, float, float, float]:
    """The base's (v, v', w - w_d, s1, s2) now, from the pose (x, y, phi) and the reference.

    ``law`` is the tracker's tuple of gains and limits, ``dv`` the integrated feedback part of
    the forward speed, ``w`` the yaw rate now; ``h`` the control period [s].
    """
    (gamma_x, gamma_y, gamma_0, sign_width, band, p_x, q_x, boundary, p_y, q_y, authority,
     damping, accel_max, reverse_max, speed_max, paper_sigma, rows) = law  # fmt: skip
    # the errors in the desired frame (x_e, y_e, phi_e), phi_e wrapped to [-pi, pi)
    cd, sd = math.cos(phi_d), math.sin(phi_d)
    dx, dy = x - x_d, y - y_d
    x_e, y_e = cd * dx + sd * dy, -sd * dx + cd * dy
    phi_e = wrap_angle(phi - phi_d)
    v = v_d + dv  # the speed now
    c, s = math.cos(phi_e), math.sin(phi_e)
    xe_dot = v * c - v_d + w_d * y_e
    ye_dot = v * s - w_d * x_e
    if paper_sigma:
        z = y_e / sign_width
        k0 = gamma_0 * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z))
    else:
        k0 = gamma_0
    if band == math.inf:
        lateral, gy_dot = y_e, gamma_y
    else:
        # gamma_y Y tanh(y_e / Y): gamma_y y_e near the path, bounded far from it; its time
        # derivative is gy_dot * ye_dot, continuous
        th = math.tanh(y_e / band)
        lateral, gy_dot = band * th, gamma_y * (1.0 - th * th)
    s1 = xe_dot + gamma_x * x_e
    s2 = ye_dot + gamma_y * lateral + k0 * phi_e
    z1, z2 = s1 / boundary, s2 / boundary
    a1 = (
        -p_x * s1
        - q_x * (1.0 if z1 > 1.0 else (-1.0 if z1 < -1.0 else z1))
        - gamma_x * xe_dot
        - wd_dot * y_e
        - w_d * ye_dot
        + vd_dot
    )
    a2 = (
        -p_y * s2
        - q_y * (1.0 if z2 > 1.0 else (-1.0 if z2 < -1.0 else z2))
        - gy_dot * ye_dot
        + wd_dot * x_e
        + w_d * xe_dot
    )
    m22 = v * c + k0
    if rows:
        v_dot, dw = rows_solve(c, -v * s, s, m22, a1, a2, w - w_d, authority, damping)
    else:
        v_dot, dw = damped_solve(c, -v * s, s, m22, a1, a2, authority, damping)
    low = (-reverse_max - v) / h
    if low < -accel_max:
        low = -accel_max
    high = (speed_max - v) / h
    if high > accel_max:
        high = accel_max
    if not low <= v_dot <= high:
        # saturation-aware: the lateral row with the v' that will be applied
        v_dot = _clamp(v_dot, low, high)
        dw = (a2 - s * v_dot) * damped_inverse(m22, authority, damping)
    return v, v_dot, dw, s1, s2


def advance(
    limits: tuple,
    wheel_speed_ratio: Callable[[float, float], float],
    h: float,
    v_d: float,
    vd_dot: float,
    w_d: float,
    wd_dot: float,
    v: float,
    v_dot: float,
    dw: float,
    dv: float,
    w: float,
) -> tuple[float, float, float, float, bool, float]:
    """Integrate (v', w') over the period within the limits.

    Returns the midpoint speeds to send (v, w), the
    new integrator state (dv, w), whether the speeds were scaled to the wheel limit, and the
    forward speed at the end of the period.
    """
    yaw_accel_max, half_track, rim_accel, reverse_max, speed_max = limits
    # the yaw rate moves towards the law's w_d + dw (reached at the end of the period)
    w_dot = (w_d + h * wd_dot + dw - w) / h
    if w_dot < -yaw_accel_max:  # (the clamp written out: this runs every step)
        w_dot = -yaw_accel_max
    elif w_dot > yaw_accel_max:
        w_dot = yaw_accel_max
    need = abs(v_dot) + half_track * abs(w_dot)
    if need > rim_accel:  # a wheel would accelerate too fast: scale both down
        scale = rim_accel / need
        v_dot *= scale
        w_dot *= scale
    feedback = v_dot - vd_dot
    # held over [t, t + h], the mean of the continuous command is its value at t + h / 2
    v_new = v + 0.5 * h * v_dot
    if v_new < -reverse_max:
        v_new = -reverse_max
    elif v_new > speed_max:
        v_new = speed_max
    w_new = w + 0.5 * h * w_dot
    dv += feedback * h
    w += h * w_dot
    ratio = wheel_speed_ratio(v_new, w_new)
    saturated = ratio > 1.0
    if saturated:
        # anti-windup: the speeds reached are the ones sent
        v_new, w_new = v_new / ratio, w_new / ratio
        dv = v_new - (v_d + h * vd_dot)
        w = w_new
    return v_new, w_new, dv, w, saturated, v_d + h * vd_dot + dv


def joint_rates(
    gains: tuple[float, float, float, float],
    limits: tuple[list[float], list[float], list[float]],
    h: float,
    arm: tuple[Sequence[float], Sequence[float], Sequence[float], Sequence[float]],
    rates_now: list[float],
    integrals_now: list[float],
    sliding: list[float],
) -> tuple[tuple[float, ...], list[float], list[float]]:
    """The joint rates to send (a tuple), and the new integrator state (rates, integrals).

    ``arm`` is (q, q_d, qdot_d, qddot_d), floats of the arm's size each (not checked here);
    ``gains`` (gamma_theta, p_theta, q_theta, boundary_theta); ``limits`` the joints' (rates,
    lowers, uppers). Each joint's sliding variable is appended to ``sliding``.
    """
    gt, pt, qt, width = gains
    half_h = 0.5 * h
    sent: list[float] = []
    speeds: list[float] = []
    integrals: list[float] = []
    rates_max, lowers, uppers = limits
    q, ref_q, ref_qdot, ref_qddot = arm
    # every size checked by the caller: a plain zip (a keyword, even strict=False, sends the
    # call down CPython's slow path: about 1 us a step here)
    for qi, qref, qdi, qddi, now, dq, vmax, lower, upper in zip(  # noqa: B905
        q, ref_q, ref_qdot, ref_qddot, rates_now, integrals_now, rates_max, lowers, uppers
    ):  # fmt: skip
        e = qi - qref
        e_dot = now - qdi
        s = e_dot + gt * e
        sliding.append(s)
        # feedback part of the joint acceleration (the feed-forward is qdd_d)
        z = s / width
        feedback = -pt * s - qt * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z)) - gt * e_dot
        rate = qdi + half_h * (qddi + feedback) + dq  # the midpoint, as for v
        dq += feedback * h
        # velocity limit, then do not cross a position limit within the next period
        if rate > vmax:
            rate = vmax
        elif rate < -vmax:
            rate = -vmax
        bound = (upper - qi) / h
        if rate > bound:
            rate = bound
        bound = (lower - qi) / h
        if rate < bound:
            rate = bound
        speed = qdi + h * qddi + dq  # the rate at t + h
        if speed > vmax:  # anti-windup
            dq -= speed - vmax
            speed = vmax
        elif speed < -vmax:
            dq -= speed + vmax
            speed = -vmax
        sent.append(rate)
        speeds.append(speed)
        integrals.append(dq)
    return tuple(sent), speeds, integrals
