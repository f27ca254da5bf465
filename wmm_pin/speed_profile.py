r"""The comfort speed profile: rest to rest along a path, speed, acceleration and jerk continuous.

Along the arc length s, the profile

.. math::

    \dot s(t) = V \sigma(t / T_a), \quad \sigma(x) = 35x^4 - 84x^5 + 70x^6 - 20x^7

accelerates to the cruise speed V, cruises and decelerates symmetrically: speed, acceleration and
jerk are continuous, acceleration and jerk vanish at both ends.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import InfeasibleTrajectory

# sigma and its derivatives (septic smooth step): sigma(0) = 0, sigma(1) = 1, the first three
# derivatives zero at both ends.
_SIGMA_PEAK_RATE = 140.0 / 64.0  # max sigma' = 140 x^3 (1 - x)^3, at x = 1/2
_SIGMA_PEAK_CURV = float(  # max |sigma''| = max |420 x^2 (1 - x)^2 (1 - 2x)|
    np.abs(
        420.0 * (g := np.linspace(0.0, 1.0, 200001)) ** 2 * (1.0 - g) ** 2 * (1.0 - 2.0 * g)
    ).max()
)


#: A float or an array of floats (the polynomials below take either).
_X = TypeVar("_X", float, np.ndarray)


@dataclass(frozen=True)
class SpeedProfile:
    """Rest-to-rest speed along a path: accelerate over T_a, cruise at V, decelerate over T_a.

    Attributes:
        length: Path length S [m].
        cruise: Cruise speed V [m/s].
        ramp: Acceleration (and deceleration) time T_a [s].
    """

    length: float
    cruise: float
    ramp: float

    @property
    def duration(self) -> float:
        """Total time [s]."""
        if self.length == 0.0:
            return 0.0
        return 2.0 * self.ramp + (self.length - self.cruise * self.ramp) / self.cruise

    @staticmethod
    def ramp_time(cruise: float, a_max: float, j_max: float) -> float:
        """Shortest T_a that reaches ``cruise`` within the acceleration and jerk limits."""
        return max(_SIGMA_PEAK_RATE * cruise / a_max, math.sqrt(_SIGMA_PEAK_CURV * cruise / j_max))

    @classmethod
    def fit(cls, length: float, v_max: float, a_max: float, j_max: float) -> SpeedProfile:
        """The fastest profile over ``length`` within the limits (slower cruise on short paths)."""
        if length <= 0.0:
            return cls(0.0, v_max, 0.0)
        cruise = v_max
        if cruise * cls.ramp_time(cruise, a_max, j_max) > length:
            lo, hi = 0.0, v_max  # distance of the two ramps, v * T_a(v), grows with v
            for _ in range(100):
                mid = 0.5 * (lo + hi)
                if mid * cls.ramp_time(mid, a_max, j_max) > length:
                    hi = mid
                else:
                    lo = mid
            cruise = lo
        if not cruise > 0.0:
            raise InfeasibleTrajectory(
                f"no positive speed covers {length} m within a_max = {a_max}, j_max = {j_max}"
            )
        return cls(length, cruise, cls.ramp_time(cruise, a_max, j_max))

    def evaluate(self, times: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s, speed and acceleration at times ``t`` (clamped to [0, duration])."""
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        if self.length == 0.0:
            zero = np.zeros_like(t)
            return zero, zero.copy(), zero.copy()
        V, Ta, T = self.cruise, self.ramp, self.duration
        s = np.empty_like(t)
        v = np.empty_like(t)
        a = np.empty_like(t)
        up = t < Ta
        down = t > T - Ta
        mid = ~(up | down)
        x = t[up] / Ta
        s[up] = V * Ta * _sigma_integral(x)
        v[up] = V * _sigma(x)
        a[up] = V * _sigma_rate(x) / Ta
        s[mid] = V * Ta / 2.0 + V * (t[mid] - Ta)
        v[mid] = V
        a[mid] = 0.0
        x = (T - t[down]) / Ta
        s[down] = self.length - V * Ta * _sigma_integral(x)
        v[down] = V * _sigma(x)
        a[down] = -V * _sigma_rate(x) / Ta
        return s, v, a

    def at(self, time: float) -> tuple[float, float, float]:
        """:meth:`evaluate` at one time, in floats (for loops that ask one time per step)."""
        t = min(max(float(time), 0.0), self.duration)
        if self.length == 0.0:
            return 0.0, 0.0, 0.0
        V, Ta, T = self.cruise, self.ramp, self.duration
        if t > T - Ta:  # (checked first, as evaluate writes it last)
            x = (T - t) / Ta
            return (
                self.length - V * Ta * _sigma_integral(x),
                V * _sigma(x),
                -V * _sigma_rate(x) / Ta,
            )
        if t < Ta:
            x = t / Ta
            return V * Ta * _sigma_integral(x), V * _sigma(x), V * _sigma_rate(x) / Ta
        return V * Ta / 2.0 + V * (t - Ta), V, 0.0


def _sigma(x: _X) -> _X:
    return x**4 * (35.0 - 84.0 * x + 70.0 * x**2 - 20.0 * x**3)


def _sigma_rate(x: _X) -> _X:
    return 140.0 * x**3 * (1.0 - x) ** 3


def _sigma_integral(x: _X) -> _X:
    return x**5 * (7.0 - 14.0 * x + 10.0 * x**2 - 2.5 * x**3)
