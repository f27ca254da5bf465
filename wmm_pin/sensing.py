"""What a robot's sensors report: wheel odometry or the true pose, noise, delay; joints as they are.

Every plant (kinematic or physical) owns one :class:`Sensors` and feeds it the true state and the
wheel angles after each step; the controller sees only :meth:`Sensors.measured`. With an encoder
in the :class:`~wmm_pin.sim_options.SimOptions`, the base pose is the odometric estimate from the
quantised (optionally noisy) wheel angles, so whatever the plant does that the wheels do not
measure (slip, disturbances) shows as odometry drift. Pose noise is added to each reading, and a
sensing delay hands out the reading of that age.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from wmm_pin.odometry import Odometry
from wmm_pin.robot import WMM
from wmm_pin.sim_options import SimOptions
from wmm_pin.state import State

#: Rows of noise drawn at a time.
_BLOCK = 256


class Sensors:
    """Odometry, noise and delay of one robot (see the module docstring).

    Args:
        robot: The robot (its wheel radius and half track for the odometry).
        options: The sensing options (``encoder``, ``encoder_noise``, ``pose_noise``,
            ``sensing_delay``).
    """

    def __init__(self, robot: WMM, options: SimOptions) -> None:
        """Set up; call :meth:`reset` before the first reading."""
        self.robot = robot
        self.options = options
        self._odometry = None if options.encoder is None else Odometry(robot.base, options.encoder)
        self._pose_noise = options.pose_noise if any(v > 0 for v in options.pose_noise) else None
        self._delay = options.sensing_delay
        self._history: deque[tuple[float, State]] = deque()
        self._noise_rng = self._encoder_rng = np.random.default_rng(0)  # replaced by reset()
        self._noise_rows: list[list[float]] = []
        self._encoder_rows: list[list[float]] = []
        self._latest: State | None = None
        #: Whether the readings are the true state (no encoder, noise or delay).
        self.exact = self._odometry is None and self._pose_noise is None and self._delay == 0.0

    def reset(self, state: State, rng: np.random.Generator) -> None:
        """Start from ``state`` with the wheel counters at 0, drawing noise from ``rng``."""
        noise, encoder = rng.spawn(2)
        self._noise_rng, self._encoder_rng = noise, encoder
        self._noise_rows, self._encoder_rows = [], []
        if self._odometry is not None:
            self._odometry.reset(state.pose)
        self._history.clear()
        self._latest = None
        self.sense(0.0, state, (0.0, 0.0))

    def sense(self, t: float, state: State, wheel_angles: tuple[float, float]) -> None:
        """Take a reading of ``state`` at time ``t`` [s] with the wheels at ``wheel_angles``.

        Args:
            t: Time of the reading [s].
            state: The true state.
            wheel_angles: (left, right) wheel angles since the start [rad].
        """
        odometry = self._odometry
        if odometry is None:
            x, y, phi = state.x, state.y, state.phi
        else:
            encoder = odometry.encoder
            left, right = wheel_angles
            if self.options.encoder_noise > 0 and t > 0.0:
                noise_left, noise_right = self._draw(self._encoder_rows, self._encoder_rng, 2)
                left += self.options.encoder_noise * noise_left
                right += self.options.encoder_noise * noise_right
            if t > 0.0:
                odometry.update(encoder.count(left), encoder.count(right))
            x, y, phi = odometry.pose
        if self._pose_noise is not None:
            nx, ny, nphi = self._draw(self._noise_rows, self._noise_rng, 3)
            sx, sy, sphi = self._pose_noise
            x, y, phi = x + sx * nx, y + sy * ny, phi + sphi * nphi
        reading = (
            state
            if (odometry is None and self._pose_noise is None)
            else (State.trusted(x, y, phi, state.q))
        )
        if self._delay > 0.0:
            history = self._history
            history.append((t, reading))
            # keep the newest reading at least `delay` old, and everything after it
            while len(history) > 1 and history[1][0] <= t - self._delay + 1e-9:
                history.popleft()
            reading = history[0][1]
        self._latest = reading

    def measured(self) -> State:
        """What the controller is given: the reading of :attr:`SimOptions.sensing_delay` age."""
        if self._latest is None:
            raise RuntimeError("Sensors.reset() was not called")
        return self._latest

    @staticmethod
    def _draw(rows: list[list[float]], rng: np.random.Generator, size: int) -> list[float]:
        if not rows:
            rows.extend(rng.normal(0.0, 1.0, (_BLOCK, size)).tolist()[::-1])
        return rows.pop()
