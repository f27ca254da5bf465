r"""Which quintic path joins two base poses: least bending energy, or least time.

The planner's cruise speed is capped by the path's peak curvature
:math:`\kappa_{max}` (:math:`V \le \omega_{max} / \kappa_{max}`,
:math:`V \le \sqrt{a_{lat} / \kappa_{max}}` and the wheel-speed cap), so a path with a lower
peak can be driven faster; but a flatter path is longer, and lowering the peak curvature alone
is ill-posed (a wide enough detour has any curvature you like).

- ``"least_bending"`` (the default): one tangent length for both ends, straight ends, the
  length minimising :math:`\int \kappa^2 ds` (:class:`~wmm_pin.quintic_path.QuinticPath`).
- ``"least_time"``: the four shape parameters of the quintic (the tangent lengths
  :math:`k_0, k_1` and the end curvatures :math:`\kappa_0, \kappa_1`) chosen to minimise the
  manoeuvre's duration under the limits, which trades length against peak curvature
  (Nelder-Mead from the least-bending path, lengths and curvatures on a 401-point grid; the
  result is kept only if its exact duration is shorter). Where curvature caps the cruise
  speed, the peak falls to the value at which it no longer does; where it does not, the path
  gets shorter and its peak may rise. The ends need not be straight: the robot is at rest
  there, so :math:`\omega_d = \kappa v_d = 0` all the same, and the path stays curvature
  continuous.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from wmm_pin.errors import InfeasibleTrajectory, InvalidParameter
from wmm_pin.quintic_path import HERMITE_BASIS, QuinticPath, control_points

#: The path families :func:`plan_path` knows.
PATH_SHAPES = ("least_bending", "least_time")

_GRID = np.linspace(0.0, 1.0, 401)
# d/du and d2/du2 of the Hermite basis on the grid, (401, 6): P' = _D1 @ data, P'' = _D2 @ data
_D1 = np.stack([np.polyval(np.polyder(h), _GRID) for h in HERMITE_BASIS], axis=1)
_D2 = np.stack([np.polyval(np.polyder(h, 2), _GRID) for h in HERMITE_BASIS], axis=1)
# Simpson weights on the grid: arc length = _SIMPSON @ |P'|
_SIMPSON = np.ones(_GRID.size)
_SIMPSON[1:-1:2], _SIMPSON[2:-1:2] = 4.0, 2.0
_SIMPSON *= (_GRID[1] - _GRID[0]) / 3.0


def plan_path(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    shape: str,
    duration: Callable[[float, float], float] | None = None,
) -> QuinticPath:
    """The path of family ``shape`` (one of :data:`PATH_SHAPES`) from ``start`` to ``goal``.

    Args:
        start: (x, y, heading) of the base at the start [m, m, rad].
        goal: The same at the goal.
        shape: The family.
        duration: ``duration(length, peak_curvature)`` of the motion along a path [s]
            (``"least_time"`` only).

    Raises:
        InvalidParameter: An unknown shape, or ``"least_time"`` without ``duration``.
        InfeasibleTrajectory: Start and goal coincide, or the path has a cusp.
    """
    if shape == "least_bending":
        return QuinticPath(start, goal)
    if shape == "least_time":
        if duration is None:
            raise InvalidParameter("duration", "a least-time path needs the motion's duration")
        return least_time_path(start, goal, duration)
    raise InvalidParameter("path", f"{shape!r} is not one of {', '.join(PATH_SHAPES)}")


def _shape_figures(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    shape: tuple[float, float, float, float],
) -> tuple[float, float, float]:
    """(length, max |kappa|, min |P'|) on the grid for (k_0, k_1, kappa_0, kappa_1)."""
    data = control_points(start, goal, *shape)
    d1, d2 = _D1 @ data, _D2 @ data
    speed2 = d1[:, 0] ** 2 + d1[:, 1] ** 2
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    speed = np.sqrt(speed2)
    return float(_SIMPSON @ speed), float(np.max(np.abs(cross) / (speed2 * speed))), speed.min()


def least_time_path(
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    duration: Callable[[float, float], float],
) -> QuinticPath:
    """The quintic along which the motion is shortest (see the module docstring).

    Args:
        start: (x, y, heading) of the base at the start [m, m, rad].
        goal: The same at the goal.
        duration: ``duration(length [m], peak curvature [1/m])`` [s].

    Raises:
        InfeasibleTrajectory: Start and goal coincide, or the path has a cusp.
    """
    reference = QuinticPath(start, goal)
    chord = math.hypot(goal[0] - start[0], goal[1] - start[1])

    def shape_of(x: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
        # tangent lengths as logarithms (so positive), curvatures scaled by the chord
        return chord * math.exp(x[0]), chord * math.exp(x[1]), x[2] / chord, x[3] / chord

    def cost(x: np.ndarray) -> float:
        if not np.all(np.abs(x) < 50.0):
            return math.inf
        length, kmax, slowest = _shape_figures(start, goal, shape_of(x))
        if not (slowest > 1e-3 * chord and math.isfinite(length + kmax)):
            return math.inf
        return duration(length, max(kmax, 1e-12))

    # imported here: scipy.optimize takes half a second to import, and only this search needs it
    from scipy.optimize import minimize

    k = math.log(reference.tangents[0] / chord)
    result = minimize(
        cost, [k, k, 0.0, 0.0], method="Nelder-Mead",
        options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 1500},
    )  # fmt: skip
    k0, k1, kappa0, kappa1 = shape_of(result.x)
    try:
        candidate = QuinticPath(start, goal, tangents=(k0, k1), end_curvatures=(kappa0, kappa1))
    except InfeasibleTrajectory:  # a cusp between the grid's points
        return reference

    def exact(path: QuinticPath) -> float:
        return duration(path.length, max(path.max_curvature(), 1e-12))

    return candidate if exact(candidate) < exact(reference) else reference
