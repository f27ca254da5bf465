"""The 2 x 2 solves of the sliding-mode base law M u = A (see :mod:`controllers.sliding_mode`).

Plain floats throughout: the tracker calls one of them every control step.
"""

from __future__ import annotations

import math

__all__ = ["damped_inverse", "damped_solve", "rows_solve"]


def damped_inverse(d: float, threshold: float, damping: float) -> float:
    """1 / d, damped when |d| < ``threshold``: d / (d^2 + lambda^2).

    lambda^2 = damping^2 (1 - (d / threshold)^2) grows smoothly from 0 at |d| = threshold, so
    the result is continuous in d and bounded by 1 / (2 damping) for small |d|.
    """
    if abs(d) >= threshold:
        return 1.0 / d
    lam2 = damping * damping * (1.0 - (d / threshold) ** 2)
    return d / (d * d + lam2)


def damped_solve(
    m11: float,
    m12: float,
    m21: float,
    m22: float,
    a1: float,
    a2: float,
    threshold: float,
    damping: float,
) -> tuple[float, float]:
    """Selective damped least-squares solution of the 2 x 2 system M u = A.

    With M = sum_i sigma_i U_i V_i^T, u = sum_i sigma_i / (sigma_i^2 + lambda_i^2) (U_i . A) V_i
    and lambda_i^2 = damping^2 (1 - (sigma_i / threshold)^2)_+: only a direction whose singular
    value is below ``threshold`` is damped, and elsewhere the solve is exact.
    """
    det = m11 * m22 - m12 * m21
    p = m11 * m11 + m21 * m21
    r = m12 * m12 + m22 * m22
    # sigma_min = |det| / sigma_max >= |det| / |M|_F: when that bound clears the threshold, no
    # direction is damped and the exact solve is the answer (no eigenvalues needed)
    if det * det > threshold * threshold * (p + r):
        return (m22 * a1 - m12 * a2) / det, (m11 * a2 - m21 * a1) / det
    # eigen-decomposition of M^T M (symmetric 2 x 2) gives sigma_i^2 and V_i
    off = m11 * m12 + m21 * m22
    half_tr = 0.5 * (p + r)
    disc = math.sqrt(max(0.25 * (p - r) ** 2 + off * off, 0.0))
    big, small = half_tr + disc, max(half_tr - disc, 0.0)
    threshold2 = threshold * threshold
    if small >= threshold2:
        return (m22 * a1 - m12 * a2) / det, (m11 * a2 - m21 * a1) / det
    # eigenvector of the small eigenvalue, and its orthogonal
    if abs(off) > 1e-300:
        vx, vy = off, small - p
    elif p <= r:
        vx, vy = 1.0, 0.0
    else:
        vx, vy = 0.0, 1.0
    norm = math.hypot(vx, vy)
    vx, vy = vx / norm, vy / norm
    u1 = u2 = 0.0
    lam_max2 = damping * damping
    for sigma2, ex, ey in ((small, vx, vy), (big, -vy, vx)):
        lam2 = lam_max2 * (1.0 - sigma2 / threshold2) if sigma2 < threshold2 else 0.0
        if sigma2 + lam2 <= 0.0:
            continue
        # (M V_i) . A / (sigma_i^2 + lambda_i^2)
        coeff = ((m11 * ex + m12 * ey) * a1 + (m21 * ex + m22 * ey) * a2) / (sigma2 + lam2)
        u1 += coeff * ex
        u2 += coeff * ey
    return u1, u2


def rows_solve(
    m11: float,
    m12: float,
    m21: float,
    m22: float,
    a1: float,
    a2: float,
    dw_now: float,
    threshold: float,
    damping: float,
) -> tuple[float, float]:
    """The paper's eq. (14) as printed: row 1 of M u = A for u1, then row 2 for u2.

    Row 1 needs u2 (the yaw rate error) before row 2 gives it: an algebraic loop, closed here
    with ``dw_now``, the yaw-rate error the base has now. Each division is damped as in
    :func:`damped_inverse`. When ``dw_now`` is the joint solution, so is the result.
    """
    u1 = (a1 - m12 * dw_now) * damped_inverse(m11, threshold, damping)
    return u1, (a2 - m21 * u1) * damped_inverse(m22, threshold, damping)
