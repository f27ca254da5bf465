"""A Meshcat view that follows a simulation as it runs: an observer of the simulation loop.

Pass ``LiveView(view)`` in ``observers=`` of :func:`wmm_pin.sim.simulate` (or
:func:`multi.team_sim.simulate_team`): every ``1 / fps`` of simulated time it draws the robots at
their true state, with their wheels at their real angles and the end-effector trail so far, the
camera framed as the view's :class:`~wmm_pin.viz.camera.Camera` asks (``follow`` keeps the robots
centred), and with ``speed`` set it waits so that the run goes no faster than ``speed`` times
real time. The controller and the log are untouched.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import meshcat.geometry as mg
import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.state import State
from wmm_pin.viz.animation import check_fps
from wmm_pin.viz.meshcat_view import MeshcatView
from wmm_pin.viz.scene_parts import EE_TRAIL_COLOR


class LiveView:
    """Draws the running simulation in ``view`` (see the module docstring).

    Args:
        view: The view (its robots are the simulated ones, in order).
        fps: Frames per second of simulated time.
        speed: Largest ratio of simulated to real time (``None``: as fast as it runs).
        sleep: The function used to wait (for tests).
        clock: The wall clock [s] (for tests).

    Attributes:
        frames: Number of frames drawn.
    """

    def __init__(
        self,
        view: MeshcatView,
        *,
        fps: float = 30.0,
        speed: float | None = 1.0,
        sleep: Callable[[float], None] = time.sleep,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        """Follow the runs of ``view``'s robots."""
        if speed is not None and not speed > 0:
            raise InvalidParameter("speed", f"must be positive or None, got {speed}")
        self.view = view
        self.frames = 0
        self._period = 1.0 / check_fps(fps)
        self._speed = speed
        self._sleep = sleep
        self._clock = clock
        self._next = 0.0
        self._wall0 = 0.0
        self._trails: list[list[np.ndarray]] = [[] for _ in view.robots]

    def __call__(self, record: object) -> None:
        """Draw the sample's robots when a frame is due (a ``StepRecord`` or team record)."""
        t = float(record.t)  # type: ignore[attr-defined]
        if record.k == 0:  # type: ignore[attr-defined]
            self._next, self._wall0 = 0.0, self._clock()
            self._trails = [[] for _ in self.view.robots]
        if t < self._next - 1e-9:
            return
        states: list[State] = list(getattr(record, "states", None) or [record.state])  # type: ignore[attr-defined]
        angles = record.wheel_angles  # type: ignore[attr-defined]
        wheels = angles if isinstance(angles, list) else [angles]
        if len(states) != len(self.view.robots):
            raise InvalidParameter(
                "view", f"draws {len(self.view.robots)} robots, the run has {len(states)}"
            )
        for index, (state, wheel_angles, trail) in enumerate(
            zip(states, wheels, self._trails, strict=True)
        ):
            commands, ee = self.view.robot_commands(index, state, wheel_angles)
            for command in commands:
                self.view.send(command)
            trail.append(ee)
            if len(trail) >= 2:
                line = mg.Line(
                    mg.PointsGeometry(np.array(trail).T), mg.LineBasicMaterial(color=EE_TRAIL_COLOR)
                )
                self.view.set_object(f"wmm/live/{self.view.node_name(index)}/ee_trail", line)
        self.view.frame_live()
        self.frames += 1
        while self._next <= t + 1e-9:
            self._next += self._period
        if self._speed is not None:
            delay = self._wall0 + t / self._speed - self._clock()
            if delay > 0:
                self._sleep(delay)
