r"""Perturbation signals of the simulator, drawn for a whole run before it starts.

Every signal is an array with one row per simulation step, drawn from a generator the simulator
spawns from its one seeded generator, so a run is reproducible from its seed and the hot loop
only reads rows. The kinds of bounded additive disturbance :math:`d(t)` of amplitude :math:`a`:

- ``"uniform"``: piecewise constant, uniform in :math:`[-a, a]`, drawn anew every period T;
- ``"constant"``: :math:`d = a`;
- ``"sine"``: :math:`d = a \sin(2\pi f t + \varphi)` with a random phase :math:`\varphi`;
- ``"random_walk"``: a random walk of standard deviation :math:`a` after one period T
  (increments :math:`\mathcal N(0, a^2\,\delta t / T)`), reflected at :math:`\pm a`, so it stays
  bounded.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

#: Kinds of additive disturbance.
DISTURBANCE_KINDS = ("uniform", "constant", "sine", "random_walk")


def reflect(values: np.ndarray, bound: float) -> np.ndarray:
    """Fold ``values`` into [-bound, bound] by reflection at both ends (a triangle wave).

    A random walk folded this way is the same walk reflected at each bound it reaches.
    """
    if bound <= 0.0:
        return np.zeros_like(values)
    period = 4.0 * bound
    y = np.mod(values + bound, period)
    return np.where(y > 2.0 * bound, period - y, y) - bound


def disturbance(
    kind: str,
    amplitudes: npt.ArrayLike,
    steps: int,
    dt: float,
    period: float,
    frequency: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """A bounded additive disturbance for each channel, shape (steps, channels).

    Args:
        kind: One of :data:`DISTURBANCE_KINDS`.
        amplitudes: Bound a of each channel, shape (channels,).
        steps: Number of simulation steps.
        dt: Step length [s].
        period: Hold time of a ``"uniform"`` draw; time scale of a ``"random_walk"`` [s].
        frequency: Frequency of a ``"sine"`` [Hz].
        rng: Where the draws come from.

    Returns:
        Row k holds the disturbance over step k; every entry lies in [-a, a].
    """
    amp = np.asarray(amplitudes, dtype=float).reshape(-1)
    channels = amp.shape[0]
    if kind == "uniform":
        hold = max(1, round(period / dt))
        draws = rng.uniform(-1.0, 1.0, (math.ceil(steps / hold), channels)) * amp
        return np.repeat(draws, hold, axis=0)[:steps]
    if kind == "constant":
        return np.broadcast_to(amp, (steps, channels)).copy()
    if kind == "sine":
        phase = rng.uniform(0.0, 2.0 * math.pi, channels)
        t = np.arange(steps)[:, None] * dt
        return amp * np.sin(2.0 * math.pi * frequency * t + phase)
    if kind == "random_walk":
        increments = rng.normal(0.0, 1.0, (steps, channels)) * (amp * math.sqrt(dt / period))
        walk = np.cumsum(increments, axis=0)
        return np.column_stack([reflect(walk[:, i], amp[i]) for i in range(channels)])
    raise ValueError(f"unknown disturbance kind {kind!r}")


def slip_factors(
    slip: float, spread: float, steps: int, dt: float, period: float, rng: np.random.Generator
) -> np.ndarray:
    """Share of each wheel's speed that reaches the ground, shape (steps, 2) (right, left).

    Each wheel loses ``slip`` plus a random share uniform in [0, ``spread``], drawn anew every
    ``period`` [s].
    """
    hold = max(1, round(period / dt))
    lost = slip + spread * rng.uniform(0.0, 1.0, (math.ceil(steps / hold), 2))
    return 1.0 - np.repeat(lost, hold, axis=0)[:steps]
