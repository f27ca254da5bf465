r"""Distance dampers in the centralised QP: rows over both robots' inputs of each pair.

For robot i, the rows of :mod:`controllers.distance_limit` against the scene (over u_i) and
against each robot j > i (over u_i and u_j, so each pair between robots is one row):

.. math::

    n^T \big(J_j(p_j) u_j - J_i(p_i) u_i\big) \ge -\xi \, \frac{d - d_s}{d_i - d_s}.

Each robot owns a fixed block of ``max_pairs`` rows, dense over every robot's inputs (the QP's
pattern is fixed); rows left unused are zero with infinite bounds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controllers.distance_limit import INFINITY, CollisionAvoidance, point_rows
from wmm_pin.state import State


def pair_row_count(limits: Sequence[CollisionAvoidance] | None) -> int:
    """Rows the dampers of ``limits`` add to the centralised QP (0 without avoidance)."""
    return sum(limit.rows for limit in limits) if limits else 0


def fill_pair_rows(
    limits: Sequence[CollisionAvoidance],
    t: float,
    states: Sequence[State],
    starts: Sequence[int],
    block: np.ndarray,
    lower: np.ndarray,
    gradient: np.ndarray,
) -> None:
    """Write every robot's damper rows into the QP's pair block (views), in place.

    Args:
        limits: One per robot, enabled.
        t: Time, for the error [s].
        states: Each robot's state.
        starts: Where each robot's inputs start in z (and where the last ends).
        block: The pair rows of A over every robot's inputs, shape (sum of max_pairs, n_u).
        lower: Their lower bounds (the upper ones stay infinite).
        gradient: The cost gradient over every robot's inputs (the repulsion is added).

    Raises:
        CollisionError: A pair already overlaps.
    """
    models = [limit.model for limit in limits]
    for model, state in zip(models, states, strict=True):
        model.update(state)
    block[:] = 0.0
    lower[:] = -INFINITY
    row = 0
    for i, limit in enumerate(limits):
        peers = models[i + 1 :]
        contacts = limit.contacts_at(states[i], peers=peers)
        m = len(contacts)
        if m:
            limit.check(t, contacts, peers)
            rows = block[row : row + m]
            normals = contacts.normals
            point_rows(
                limit.model, limit.negated_masks, contacts.own, contacts.points_own, normals,
                out=rows[:, starts[i] : starts[i + 1]],
            )  # fmt: skip
            groups = contacts.peer
            for p in np.unique(groups[groups >= 0]).tolist():  # one product per other robot
                j = i + 1 + p
                mine = np.flatnonzero(groups == p)
                rows[mine, starts[j] : starts[j + 1]] = point_rows(
                    models[j], limits[j].masks, contacts.other[mine],
                    contacts.points_other[mine], normals[mine],
                )  # fmt: skip
            distances = contacts.distances
            lower[row : row + m] = limit.gains.lower(distances)
            gradient -= limit.repulsion(contacts, distances) @ rows
        row += limit.rows
