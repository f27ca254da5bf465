"""Figures of merit of a run, computed from its :class:`~wmm_pin.log.Log` alone."""

from __future__ import annotations

import math

import numpy as np

from wmm_pin.log import Log


def settling_time(t: np.ndarray, error: np.ndarray, threshold: float) -> float | None:
    """First time after which ``error`` stays below ``threshold`` to the end of the run.

    Returns:
        That time [s], 0 when it is below from the start, ``None`` when it ends above.
    """
    above = np.nonzero(~(error < threshold))[0]
    if above.size == 0:
        return 0.0
    last = int(above[-1])
    if last == len(t) - 1:
        return None
    return float(t[last + 1])


def total_variation(signal: np.ndarray) -> float:
    """Sum of |x[k+1] - x[k]|."""
    return float(np.abs(np.diff(signal)).sum())


def metrics(log: Log) -> dict:
    """The figures the paper's scenarios are judged by.

    Keys: ``final_ee_error_m`` (|ee - ee_d| at the end), ``final_posture_error_rad`` (|phi_e|,
    |theta_e,i| at the end), ``max_pos_error_m`` and ``max_heading_error_rad`` (over the run),
    ``time_to_1cm_s`` and ``time_to_1mm_s`` (base position error staying below; ``None`` if
    never), ``peak_v``, ``peak_w``, ``peak_wheel_speed`` (commanded), ``peak_w_time_s`` (the first
    time the commanded |w| reaches its peak), ``tv_w_over_tv_wd`` (total
    variation of w over that of w_d: chattering shows as a large ratio),
    ``lateral_velocity_residual_max``, ``saturation_steps``, ``motion_end_s``, ``steps``,
    ``wall_s``.
    """
    pos_error = log.position_error
    final_ee = log.ee_error[-1]
    tv_wd = total_variation(log.w_d) if log.w_d is not None else 0.0
    phi_e = log.phi_e
    posture = [abs(float(phi_e[-1]))] + [abs(float(e)) for e in log.theta_e[-1]]
    result = {
        "final_ee_error_m": float(final_ee),
        "final_posture_error_rad": posture,
        "max_pos_error_m": float(pos_error.max()),
        "max_heading_error_rad": float(np.abs(phi_e).max()),
        "time_to_1cm_s": settling_time(log.t, pos_error, 0.01),
        "time_to_1mm_s": settling_time(log.t, pos_error, 0.001),
        "peak_v": float(np.abs(log.v).max()),
        "peak_w": float(np.abs(log.w).max()),
        "peak_w_time_s": float(log.t[int(np.argmax(np.abs(log.w)))]),
        "peak_wheel_speed": float(np.abs(log.wheel_speeds).max()),
        "tv_w_over_tv_wd": total_variation(log.w) / tv_wd if tv_wd > 0 else math.inf,
        "lateral_velocity_residual_max": float(np.abs(log.lateral_residual).max(initial=0.0)),
        "saturation_steps": int(log.saturated.sum()),
        "motion_end_s": float(log.meta.get("trajectory_duration_s", math.nan)),
        "steps": log.steps,
        "wall_s": float(log.meta.get("wall_s", math.nan)),
    }
    return result
