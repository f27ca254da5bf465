"""One osqp solver with a fixed sparsity pattern, set up once and updated every step.

:class:`FixedPatternQP` is what the task-space tracker and the centralised coordinator solve
through: the matrices' patterns are fixed when it is set up (every entry of a dense block is
stored, zeros included), so each step only hands osqp new values.
"""

from __future__ import annotations

import logging
import operator
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import osqp
import scipy.sparse as sparse
from scipy.linalg.lapack import dposv

from wmm_pin.errors import InvalidParameter, NoSolutionFound

logger = logging.getLogger(__name__)

#: What osqp treats as infinite.
OSQP_INFINITY = 1e30
#: Why a QP's data can be unusable.
_OUT_OF_SCALE = "a robot size, limit or gain is out of scale"
#: osqp statuses taken as a solution.
SOLVED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


def exact_solution(
    P: np.ndarray,  # noqa: N803 - the QP's usual name
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    base_rows: Sequence[tuple[float, float]] = (),
    rows: np.ndarray | None = None,
) -> np.ndarray | None:
    """The minimiser of 1/2 x^T P x + q^T x when it meets every constraint, else None.

    For a positive definite P the minimiser without constraints solves P x = -q (a Cholesky
    solve); when it meets every constraint it is the constrained problem's solution too, so an
    iterative solver is only needed when one binds. The constraints, with ``lower`` and
    ``upper`` in this order: the bounds of x (its n first entries), one row c_0 x_0 + c_1 x_1
    for each (c_0, c_1) of ``base_rows`` (checked in floats), then ``rows @ x``; entries of the
    bounds past those rows are not looked at (rows the caller leaves zero and unbounded).

    Args:
        P: Cost Hessian, shape (n, n), symmetric.
        q: Cost gradient, shape (n,).
        lower: Lower bounds, shape (n + len(base_rows) + m,) or longer.
        upper: Upper bounds, the same shape.
        base_rows: Rows of A that only involve x_0 and x_1 (a base's wheel speeds).
        rows: The m rows after them, shape (m, n), or ``None`` for none.

    Returns:
        x, shape (n,) (a new array), or ``None`` when P is not positive definite or a row binds.
    """
    _, x, info = dposv(P, q)  # lower=0 (the upper triangle), its default
    if info != 0:
        return None
    np.negative(x, out=x)
    values = x.tolist()
    x_0, x_1 = values[0], values[1]
    for c_0, c_1 in base_rows:
        values.append(c_0 * x_0 + c_1 * x_1)
    if rows is not None:
        values += np.dot(rows, x).tolist()
    # every row at once, compared in C (map) rather than in a Python loop
    if all(map(operator.le, lower.tolist(), values)) and all(
        map(operator.le, values, upper.tolist())
    ):
        return x
    return None


class SolverResult(NamedTuple):
    """osqp's solution and info, as ``OSQP.solve`` returns them (``x``, ``info``)."""

    x: np.ndarray
    info: object


def dense_csc(matrix: np.ndarray, upper: bool = False) -> sparse.csc_matrix:
    """A CSC matrix storing every entry (zeros included), so its sparsity pattern is fixed.

    With ``upper``, only the upper triangle of the square ``matrix`` is stored (osqp's P).
    """
    rows, cols = matrix.shape
    if upper:
        row_index, col_index = np.triu_indices(rows)
    else:
        row_index, col_index = np.indices((rows, cols)).reshape(2, -1)
    order = np.lexsort((row_index, col_index))  # CSC: column by column, rows ascending
    row_index, col_index = row_index[order], col_index[order]
    indptr = np.concatenate([[0], np.cumsum(np.bincount(col_index, minlength=cols))])
    data = np.asarray(matrix, dtype=float)[row_index, col_index]
    return sparse.csc_matrix((data, row_index, indptr), shape=(rows, cols))


class FixedPatternQP:
    """minimise 1/2 x^T P x + q^T x subject to l <= A x <= u, with fixed patterns of P and A.

    Args:
        P: The cost Hessian's pattern (upper triangle stored), a CSC matrix.
        q: Initial gradient.
        A: The constraints' pattern, a CSC matrix.
        lower, upper: Initial bounds (within +-:data:`OSQP_INFINITY`).
        settings: osqp settings.
    """

    def __init__(
        self,
        P: sparse.csc_matrix,  # noqa: N803 - the QP's usual name
        q: np.ndarray,
        A: sparse.csc_matrix,  # noqa: N803
        lower: np.ndarray,
        upper: np.ndarray,
        settings: dict,
    ) -> None:
        """Set the solver up once.

        Raises:
            InvalidParameter: Non-finite data, or data osqp refuses (field ``qp``): a robot
                size, limit or gain so far out of scale that the entries overflow.
        """
        if not all(np.all(np.isfinite(values)) for values in (P.data, A.data, q)):
            raise InvalidParameter("qp", f"has non-finite entries: {_OUT_OF_SCALE}")
        self.solver = osqp.OSQP()
        try:
            self.solver.setup(P, q, A, lower, upper, **settings)
        except (osqp.OSQPException, ValueError) as exc:
            raise InvalidParameter("qp", f"osqp refuses it ({exc}): {_OUT_OF_SCALE}") from None
        # osqp 1.x: the compiled solver behind osqp.OSQP. Its update and solve are what
        # OSQP.update and OSQP.solve call, without the wrapper's per-call bookkeeping
        # (derivative caches, a namespace of every info field), which costs more than the
        # solve itself at this size.
        self._raw = getattr(self.solver, "_solver", None)

    def warm_start(self, x: np.ndarray | None = None, y: np.ndarray | None = None) -> None:
        """Start the next solve from primal ``x`` and dual ``y`` (either may be left out)."""
        self.solver.warm_start(x=x, y=y)

    def solve(
        self,
        problem: object,
        *,
        P_x: np.ndarray | None = None,  # noqa: N803
        A_x: np.ndarray | None = None,  # noqa: N803
        q: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray:
        """Update the values (``P_x``, ``A_x`` in the patterns' order) and solve.

        Args:
            problem: What to attach to a :class:`~wmm_pin.errors.NoSolutionFound`.
            P_x: New values of P's stored entries, or ``None`` to keep them.
            A_x: New values of A's stored entries, or ``None``.
            q: The gradient.
            lower: Lower bounds.
            upper: Upper bounds.

        Returns:
            The solution (osqp's array: copy it to keep it past the next solve).

        Raises:
            NoSolutionFound: osqp's status is not solved (or solved inaccurately).
        """
        raw = self._raw
        if raw is not None:
            if P_x is not None or A_x is not None:
                raw.update_data_mat(P_x=P_x, P_i=None, A_x=A_x, A_i=None)
            raw.update_data_vec(q=q, l=lower, u=upper)
            raw.solve()
            info = raw.info
            status, x = info.status_val, raw.solution.x
            result: object = SolverResult(x, info)
        else:  # pragma: no cover - another osqp build
            changes = {k: v for k, v in (("Px", P_x), ("Ax", A_x)) if v is not None}
            self.solver.update(q=q, l=lower, u=upper, **changes)
            result = self.solver.solve(raise_error=False)
            info, status, x = result.info, result.info.status_val, result.x  # type: ignore[attr-defined]
        if status not in SOLVED:
            raise NoSolutionFound(problem, result)
        if status == osqp.SolverStatus.OSQP_SOLVED_INACCURATE:
            logger.debug(
                "osqp solved the QP inaccurately (%s iterations)", getattr(info, "iter", "?")
            )
        return x
