"""Figures of an end-effector tracking run, from its :class:`~wmm_pin.log.Log`.

:func:`tracking_figures` gives the numbers ``wmm track`` reports (keys :data:`FIGURE_KEYS`).
"""

from __future__ import annotations

import math

import numpy as np

from wmm_pin.log import Log
from wmm_pin.metrics import settling_time
from wmm_pin.robot import WMM

#: Keys of :func:`tracking_figures`, in the order ``wmm track`` writes them.
FIGURE_KEYS = (
    "steady_ee_error_m",
    "max_ee_error_m",
    "time_to_1mm_s",
    "max_joint_limit_ratio",
    "max_joint_velocity_ratio",
    "max_wheel_speed_ratio",
    "max_wheel_speed_rad_s",
    "lateral_velocity_residual_max",
    "steps",
    "wall_s",
    "step_us_median",
)


def joint_limit_ratio(robot: WMM, q: np.ndarray) -> np.ndarray:
    """|q - centre| / half-range of each sample's worst joint, shape (k,).

    At most 1 means within limits; joints without limits (continuous) count 0.

    Args:
        robot: The robot (its arm joint limits).
        q: Arm joints, shape (k, n_arm).
    """
    limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
    span = np.where(limited, robot.q_upper - robot.q_lower, 0.0)
    half = np.where(limited & (span > 0), 0.5 * span, np.inf)
    ratios = np.abs(q - robot.q_mid) / half
    return ratios.max(axis=1, initial=0.0)


def tracking_figures(robot: WMM, log: Log, settle_from: float = 5.0) -> dict[str, object]:
    """The figures of an end-effector tracking run, keyed as :data:`FIGURE_KEYS`.

    Args:
        robot: The robot that ran.
        log: Its log (``ee_d`` set at every sample).
        settle_from: Start of the steady part of the run [s]: ``steady_ee_error_m`` is the
            largest error after it.

    Returns:
        ``steady_ee_error_m``, ``max_ee_error_m`` [m]; ``time_to_1mm_s`` (the error stays
        below 1 mm after it; ``None`` if it never does); ``max_joint_limit_ratio`` (largest
        |q - centre| / half-range: at most 1 means within limits), ``max_joint_velocity_ratio``
        and ``max_wheel_speed_ratio`` (commanded over limit) over the applied commands,
        ``max_wheel_speed_rad_s`` the wheel limit it is measured against (both ``None`` for a
        robot without a wheel limit);
        ``lateral_velocity_residual_max`` [m/s] (eq. 7), ``steps``, ``wall_s``,
        ``step_us_median`` (the median controller call, as the simulator timed it) [us].
    """
    error = log.ee_error
    steady = error[log.t >= settle_from]
    applied = slice(0, log.steps)  # the last row's command is never applied
    qdot = log.qdot[applied]
    velocity_ratio = np.abs(qdot) / np.asarray(robot.qdot_max) if qdot.size else np.zeros((0, 0))
    wheels = np.abs(log.wheel_speeds[applied]).max(axis=1, initial=0.0)
    limit = robot.base.max_wheel_speed
    return {
        "steady_ee_error_m": float(steady.max()) if steady.size else None,
        "max_ee_error_m": float(error.max()),
        "time_to_1mm_s": settling_time(log.t, error, 1e-3),
        "max_joint_limit_ratio": float(joint_limit_ratio(robot, log.q).max(initial=0.0)),
        "max_joint_velocity_ratio": float(velocity_ratio.max(initial=0.0)),
        "max_wheel_speed_ratio": float(wheels.max(initial=0.0) / limit)
        if math.isfinite(limit)
        else None,
        "max_wheel_speed_rad_s": limit if math.isfinite(limit) else None,
        "lateral_velocity_residual_max": float(np.abs(log.lateral_residual).max(initial=0.0)),
        "steps": log.steps,
        "wall_s": float(log.meta.get("wall_s", math.nan)),
        "step_us_median": log.meta.get("controller_us_median"),
    }
