"""The task-space tracker's QP of one step, as it hands it to the solver, and its settings."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: osqp settings of the tracker (``osqp_settings=`` overrides them).
OSQP_SETTINGS = {
    "verbose": False,
    "polishing": False,
    "warm_starting": True,
    "eps_abs": 1e-5,
    "eps_rel": 1e-5,
    "max_iter": 4000,
    "adaptive_rho": True,
    # small and well scaled already: equilibration costs more than it saves here
    "scaling": 0,
    "check_termination": 5,
}


class TaskSpaceQP(NamedTuple):
    """One step's QP: minimise 1/2 u^T P u + q^T u subject to l <= A u <= u_bounds.

    The arrays are the tracker's buffers: copy them to keep them past the next step.

    Attributes:
        P: Cost Hessian, shape (n, n), symmetric.
        q: Cost gradient, shape (n,).
        A: Constraint matrix, shape (n + 2 + m, n): identity rows (input bounds), the two wheel
            rows (v +- b w) / r, then m distance-damper rows (none without avoidance).
        lower: Constraint lower bounds, shape (n + 2 + m,).
        upper: Constraint upper bounds, shape (n + 2 + m,).
        task_velocity: The commanded task velocity x_c, shape (6,) [m/s, rad/s].
        sliding: The sliding variable s, shape (6,) (rotation part 0 when unused).
        error: The task error e, shape (6,) [m, rad].
    """

    P: np.ndarray
    q: np.ndarray
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    task_velocity: np.ndarray
    sliding: np.ndarray
    error: np.ndarray

    @property
    def variables(self) -> int:
        """n, the number of inputs."""
        return self.P.shape[0]
