r"""Perturbation signals of the kinematic plant, drawn as the run goes.

Each signal is sampled once per plant step with the step's start time t and length dt, in the
order of the steps, and returns a tuple of floats (one per channel). Random signals draw from
the generator they are given, in blocks, so a run is reproducible from its seed whatever the
step. The kinds of bounded additive disturbance :math:`d(t)` of amplitude :math:`a`:

- ``"uniform"``: piecewise constant, uniform in :math:`[-a, a]`, drawn anew every period T;
- ``"constant"``: :math:`d = a`;
- ``"sine"``: :math:`d = a \sin(2\pi f t + \varphi)` with a random phase :math:`\varphi`;
- ``"random_walk"``: a random walk of standard deviation :math:`a` after one period T
  (increments :math:`\mathcal N(0, a^2\,\delta t / T)`), reflected at :math:`\pm a`, so it stays
  bounded.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from wmm_pin.errors import InvalidParameter

#: Kinds of additive disturbance.
DISTURBANCE_KINDS = ("uniform", "constant", "sine", "random_walk")

#: Rows drawn at a time by the random signals.
BLOCK = 256
#: Most held draws a signal may step through (a guard against a period far below the step).
MAX_DRAWS = 20_000_000


class Signal(Protocol):
    """A perturbation sampled step by step."""

    def sample(self, t: float, dt: float) -> tuple[float, ...]:
        """The value over the step [t, t + dt] (steps come in order)."""
        ...


def reflect(value: float, bound: float) -> float:
    """Fold ``value`` into [-bound, bound] by reflection at both ends (a triangle wave).

    A random walk folded this way is the same walk reflected at each bound it reaches.
    """
    if bound <= 0.0:
        return 0.0
    period = 4.0 * bound
    y = (value + bound) % period
    return (period - y if y > 2.0 * bound else y) - bound


class _Held:
    """Uniform draws in [low, high] per channel, each held for ``period`` seconds.

    Only the block of :data:`BLOCK` draws the current step falls in is kept (steps come in
    order): a period much shorter than the step skips draws without storing them, and one that
    would skip more than :data:`MAX_DRAWS` is refused.
    """

    def __init__(
        self, low: np.ndarray, high: np.ndarray, period: float, rng: np.random.Generator
    ) -> None:
        self._low, self._span = low, high - low
        self._period = period
        self._rng = rng
        self._first = 0  # the index of self._rows[0]
        self._rows: list[tuple[float, ...]] = []

    def sample(self, t: float, dt: float) -> tuple[float, ...]:
        index = int(math.floor(t / self._period + 1e-9))
        offset = index - self._first
        if offset >= len(self._rows):
            self._skip_to(index, t)
            offset = index - self._first
        return self._rows[offset]

    def _skip_to(self, index: int, t: float) -> None:
        """Draw the blocks up to the one holding ``index``; keep that one."""
        if index >= MAX_DRAWS:
            raise InvalidParameter(
                "disturbance_period",
                f"{self._period:g} s is too short: more than {MAX_DRAWS} draws by t = {t:g} s",
            )
        channels = self._low.shape[0]
        drawn = self._first + len(self._rows)  # draws taken from the generator so far
        skipped = (index // BLOCK) * BLOCK - drawn
        while skipped > 0:  # the same draws as block by block, in chunks of bounded size
            chunk = min(skipped, 1024 * BLOCK)
            self._rng.uniform(0.0, 1.0, (chunk, channels))
            skipped -= chunk
        draws = self._rng.uniform(0.0, 1.0, (BLOCK, channels))
        self._first = (index // BLOCK) * BLOCK
        self._rows = list(map(tuple, (self._low + draws * self._span).tolist()))


class _Constant:
    def __init__(self, values: np.ndarray) -> None:
        self._values = tuple(values.tolist())

    def sample(self, t: float, dt: float) -> tuple[float, ...]:
        return self._values


class _Sine:
    def __init__(self, amplitudes: np.ndarray, frequency: float, rng: np.random.Generator):
        self._amp = amplitudes.tolist()
        self._omega = 2.0 * math.pi * frequency
        self._phase = list(rng.uniform(0.0, 2.0 * math.pi, (amplitudes.shape[0],)).tolist())

    def sample(self, t: float, dt: float) -> tuple[float, ...]:
        wt = self._omega * t
        return tuple(a * math.sin(wt + p) for a, p in zip(self._amp, self._phase, strict=True))


class _RandomWalk:
    def __init__(self, amplitudes: np.ndarray, period: float, rng: np.random.Generator):
        self._amp = amplitudes.tolist()
        self._period = period
        self._rng = rng
        self._walk = [0.0] * amplitudes.shape[0]
        self._draws: list[list[float]] = []

    def sample(self, t: float, dt: float) -> tuple[float, ...]:
        if not self._draws:
            self._draws = self._rng.normal(0.0, 1.0, (BLOCK, len(self._amp))).tolist()[::-1]
        draw = self._draws.pop()
        scale = math.sqrt(dt / self._period)
        self._walk = [
            w + d * a * scale for w, d, a in zip(self._walk, draw, self._amp, strict=True)
        ]
        return tuple(reflect(w, a) for w, a in zip(self._walk, self._amp, strict=True))


def disturbance(
    kind: str,
    amplitudes: Sequence[float] | np.ndarray,
    period: float,
    frequency: float,
    rng: np.random.Generator,
) -> Signal:
    """A bounded additive disturbance of each channel (see the module docstring).

    Args:
        kind: One of :data:`DISTURBANCE_KINDS`.
        amplitudes: Bound a of each channel, shape (channels,).
        period: Hold time of a ``"uniform"`` draw; time scale of a ``"random_walk"`` [s].
        frequency: Frequency of a ``"sine"`` [Hz].
        rng: Where the draws come from.

    Returns:
        A signal whose every sample lies in [-a, a].
    """
    amp = np.asarray(amplitudes, dtype=float).reshape(-1)
    if kind == "uniform":
        return _Held(-amp, amp, period, rng)
    if kind == "constant":
        return _Constant(amp)
    if kind == "sine":
        return _Sine(amp, frequency, rng)
    if kind == "random_walk":
        return _RandomWalk(amp, period, rng)
    raise ValueError(f"unknown disturbance kind {kind!r}")


def slip_factors(slip: float, spread: float, period: float, rng: np.random.Generator) -> Signal:
    """Share of each wheel's speed that reaches the ground, (left, right).

    Each wheel loses ``slip`` plus a random share uniform in [0, ``spread``], drawn anew every
    ``period`` [s].
    """
    keep = np.full(2, 1.0 - slip)
    return _Held(keep - spread, keep, period, rng)
