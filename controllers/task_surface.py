r"""The task-space sliding surface and reaching law, integrated into a commanded task velocity.

With the position error e = p - p_d [m] (and, when an orientation is asked for, the rotation
error e_R = log(R R_d^T) in the world frame),

.. math::

    s = \dot e + G e, \qquad \dot s = -P s - Q \operatorname{sat}(s / \Phi)

which gives the end-effector acceleration to command,

.. math::

    a_c = \ddot p_d - G \dot e - P s - Q \operatorname{sat}(s / \Phi).

The inputs are velocities, so, as the paper's tracker integrates v', :class:`TaskSurface`
integrates a_c into the commanded task velocity, x_c <- x_c + dt a_c, and gives its value at the
middle of the step, x_c + dt/2 a_c (the mean of the continuous command over the hold); e' is
measured as J(q) u_{k-1} + dt/2 a_{k-1} - p_d' (the velocity the last command produces here,
carried to the end of its step). The integrator absorbs any constant bias the secondary
objectives and the QP's trade-offs put between x_c and J u (integral action); it is kept within
:attr:`TaskSurface.windup` of J u_{k-1} so that it does not wind up while a limit binds.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from controllers.task_space_gains import TaskSpaceGains
from wmm_pin.reference import EEReference


class TaskSurface:
    """The sliding surface of the end effector and the task velocity x_c it asks for.

    Args:
        gains: G, P, Q and Phi (``surface``, ``proportional``, ``switching``, ``boundary``).

    Attributes:
        windup: Largest gap kept between the integrated task velocity and the velocity the last
            command achieves [m/s or rad/s] (anti-windup when limits bind).
        error: e, shape (6,) [m, rad] (rotation part 0 when unused).
        sliding: s, shape (6,).
        task_velocity: x_c to track over the coming step, shape (6,) [m/s, rad/s].
        error_norm: |e| of the position rows [m].
        sliding_position: (s_x, s_y, s_z) as floats.
    """

    def __init__(self, gains: TaskSpaceGains) -> None:
        """At rest: every signal 0."""
        self.gains = gains
        self.windup = 0.05
        self.error = np.zeros(6)
        self.sliding = np.zeros(6)
        self.task_velocity = np.zeros(6)
        self.error_norm = 0.0
        self.sliding_position = [0.0, 0.0, 0.0]
        self._xc_committed = np.zeros(6)
        self._xc_pending = np.zeros(6)
        self._half_step_pending = np.zeros(6)
        self._half_step_committed = np.zeros(6)
        self._rotation_rows_used = False

    def reset(self) -> None:
        """Forget the integrator: the next step starts from the velocity measured then."""
        self._xc_committed[:] = 0.0
        self._xc_pending[:] = 0.0
        self._half_step_committed[:] = 0.0

    def commit(self) -> None:
        """The step's command was sent: its x_c and half step become the integrator's state."""
        self._xc_committed[:] = self._xc_pending
        self._half_step_committed[:] = self._half_step_pending

    def update(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        jac: np.ndarray,
        u: np.ndarray,
        reference: EEReference,
        dt: float,
        rotate: bool,
        first: bool,
    ) -> None:
        """Error, sliding variable and x_c for the coming step (no state changes until commit).

        Args:
            position: End-effector position, shape (3,) [m].
            rotation: ``ee_to_world``, shape (3, 3).
            jac: The nonholonomic Jacobian, shape (6, n).
            u: The last command, shape (n,).
            reference: The desired end-effector motion.
            dt: Time since the last command [s].
            rotate: Whether the orientation rows are tracked.
            first: Whether this is the first step since :meth:`reset`.
        """
        err, sliding, xc = self.error, self.sliding, self.task_velocity
        if rotate:
            velocity = jac @ u  # what the last command does here
            self._rotation(rotation, velocity, reference, dt, first)
            self._rotation_rows_used = True
        else:
            velocity = jac[:3] @ u
            if self._rotation_rows_used:
                err[3:] = 0.0
                sliding[3:] = 0.0
                xc[3:] = 0.0
                self._xc_pending[3:] = 0.0
                self._rotation_rows_used = False
        self._position(position, velocity, reference, dt, first)

    def _position(
        self,
        position: np.ndarray,
        velocity: np.ndarray,
        reference: EEReference,
        dt: float,
        first: bool,
    ) -> None:
        """The position rows: error, sliding variable, reaching law, integrated x_c (floats)."""
        g = self.gains
        err, sliding, xc = self.error, self.sliding, self.task_velocity
        # in floats: cheaper than numpy calls on 3-vectors
        surface, proportional, switching = g.surface, g.proportional, g.switching
        inv_boundary, windup = 1.0 / g.boundary, self.windup
        pending, half = self._xc_pending, 0.5 * dt
        # the last command was the midpoint velocity of its step: at its end, the velocity is
        # that plus half a step of its acceleration (e' = J u_{k-1} + dt/2 a_{k-1} - p_d')
        achieved = (velocity[:3] + self._half_step_committed[:3]).tolist()
        half_step = self._half_step_pending

        previous = self._xc_committed[:3].tolist()
        errors, slidings, integrated, half_steps, commanded = [], [], [], [], []
        for p, p_d, v_d, a_d, v, last in zip(
            position.tolist(),
            reference.position.tolist(),
            reference.velocity.tolist(),
            reference.acceleration.tolist(),
            achieved,
            previous,
            strict=True,
        ):
            e = p - p_d
            e_dot = v - v_d
            s = e_dot + surface * e
            sat = s * inv_boundary
            sat = 1.0 if sat > 1.0 else (-1.0 if sat < -1.0 else sat)
            acc = a_d - surface * e_dot - proportional * s - switching * sat
            gap = 0.0 if first else last - v
            gap = windup if gap > windup else (-windup if gap < -windup else gap)
            value = v + gap + dt * acc
            errors.append(e)
            slidings.append(s)
            integrated.append(value)
            half_steps.append(half * acc)
            commanded.append(value + half * acc)
        err[:3], sliding[:3], pending[:3] = errors, slidings, integrated
        half_step[:3], xc[:3] = half_steps, commanded
        squared = errors[0] * errors[0] + errors[1] * errors[1] + errors[2] * errors[2]
        sliding_position = slidings
        self.error_norm = math.sqrt(squared)
        self.sliding_position = sliding_position

    def _rotation(
        self,
        rotation: np.ndarray,
        velocity: np.ndarray,
        reference: EEReference,
        dt: float,
        first: bool,
    ) -> None:
        """The orientation rows: e_R = log(R R_d^T), the same surface and reaching law."""
        g = self.gains
        err, sliding, xc = self.error, self.sliding, self.task_velocity
        omega = reference.angular_velocity
        omega_d = 0.0 if omega is None else np.asarray(omega)
        err[3:] = pin.log3(rotation @ np.asarray(reference.rotation).T)
        e_dot = velocity[3:] - omega_d
        sliding[3:] = e_dot + g.surface * err[3:]
        saturated = np.clip(sliding[3:] / g.boundary, -1.0, 1.0)
        acc = -g.surface * e_dot - g.proportional * sliding[3:] - g.switching * saturated
        if first:
            gap = 0.0
        else:
            gap = np.clip(self._xc_committed[3:] - velocity[3:], -self.windup, self.windup)
        self._xc_pending[3:] = velocity[3:] + gap + dt * acc
        xc[3:] = self._xc_pending[3:] + (0.5 * dt) * acc
