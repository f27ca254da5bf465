"""The recorder turns what a loop recorded into the log's arrays, whatever the vectors' layout."""

from __future__ import annotations

import numpy as np
import pytest

from wmm_pin import WMM
from wmm_pin.plant import Applied
from wmm_pin.recorder import Recorder
from wmm_pin.state import State, frozen_floats


def _record(robot: WMM, qs: list[np.ndarray], qdots: list[np.ndarray]) -> Recorder:
    recorder = Recorder(robot, ("a", "b"))
    for k, (q, qdot) in enumerate(zip(qs, qdots, strict=True)):
        state = State.trusted(0.1 * k, -0.2 * k, 0.01 * k, q)
        applied = Applied(0.5, -0.1 * k, 1.0 + k, 2.0 - k, k % 2 == 0)
        recorder.add(state, state, applied, qdot, (0.3 * k, -0.4 * k), (float(k), -float(k)))
    return recorder


def test_rows_and_vectors_land_where_they_were_recorded(paper_robot):
    rng = np.random.default_rng(3)
    n, arm = 7, paper_robot.n_arm
    values = rng.normal(size=(2, n, arm))
    frozen = frozen_floats(arm)
    qs = [frozen(*row) for row in values[0].tolist()]  # the plants' read-only vectors
    wide = np.zeros((n, 2 * arm))
    wide[:, ::2] = values[1]
    qdots = [row[::2] for row in wide]  # strided views: no contiguous buffer to join
    log = _record(paper_robot, qs, qdots).finish(1e-3, {})
    np.testing.assert_array_equal(log.q, values[0])
    np.testing.assert_array_equal(log.qdot, values[1])
    log.q[0, 0] = 1.0  # the log's arrays are its own
    assert qs[0][0] == values[0, 0, 0]
    k = np.arange(n)
    np.testing.assert_array_equal(log.x, 0.1 * k)
    np.testing.assert_array_equal(log.phi, 0.01 * k)
    np.testing.assert_array_equal(log.w, -0.1 * k)
    np.testing.assert_array_equal(log.wheel_speeds, np.stack([1.0 + k, 2.0 - k], axis=1))
    np.testing.assert_array_equal(log.saturated, k % 2 == 0)
    np.testing.assert_array_equal(log.wheel_angles, np.stack([0.3 * k, -0.4 * k], axis=1))
    np.testing.assert_array_equal(log.diagnostics, np.stack([k, -k], axis=1).astype(float))


def test_a_run_with_no_sample(paper_robot):
    log = Recorder(paper_robot, ("a",)).finish(1e-3, {})
    assert log.q.shape == (0, paper_robot.n_arm) and log.diagnostics.shape == (0, 1)
    assert log.x.shape == (0,)


def test_flat_buffers_give_the_log_of_rows(paper_robot):
    """The same samples recorded as rows (add) and as flat floats (flat) give the same log."""
    rng = np.random.default_rng(5)
    n, arm = 6, paper_robot.n_arm
    qs, qdots = rng.normal(size=(2, n, arm))
    by_rows = _record(paper_robot, list(qs), list(qdots))
    flat = Recorder(paper_robot, ("a", "b"))
    add_pose, add_applied, add_angles, add_q, add_qdot, add_diagnostics = flat.flat()
    assert flat.is_flat and len(flat) == 0
    for k in range(n):
        add_pose((0.1 * k, -0.2 * k, 0.01 * k) * 2)
        add_applied((0.5, -0.1 * k, 1.0 + k, 2.0 - k, k % 2 == 0))
        add_angles((0.3 * k, -0.4 * k))
        add_q(tuple(qs[k].tolist()))
        add_qdot(tuple(qdots[k].tolist()))
        add_diagnostics((float(k), -float(k)))
    assert len(flat) == n
    a, b = by_rows.finish(1e-3, {}), flat.finish(1e-3, {})
    for name in ("x", "y", "phi", "q", "est", "v", "w", "qdot", "wheel_speeds",
                 "wheel_angles", "ee", "saturated", "diagnostics"):  # fmt: skip
        left, right = getattr(a, name), getattr(b, name)
        assert left.dtype == right.dtype and np.array_equal(left, right), name


def test_flat_buffers_refuse_a_recorder_in_use_and_a_short_series(paper_robot):
    used = _record(paper_robot, [np.zeros(paper_robot.n_arm)], [np.zeros(paper_robot.n_arm)])
    with pytest.raises(ValueError, match="holds samples"):
        used.flat()
    flat = Recorder(paper_robot, ("a", "b"))
    add_pose, add_applied, add_angles, add_q, add_qdot, _ = flat.flat()
    add_pose((0.0,) * 6)
    add_applied((0.0,) * 5)
    add_angles((0.0, 0.0))
    add_q((0.0,) * paper_robot.n_arm)
    add_qdot((0.0,) * paper_robot.n_arm)  # no diagnostics: the series is short
    with pytest.raises(ValueError, match="flat series"):
        flat.finish(1e-3, {})
