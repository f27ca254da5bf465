"""The recorder turns what a loop recorded into the log's arrays, whatever the vectors' layout."""

from __future__ import annotations

import numpy as np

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
