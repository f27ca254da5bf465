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
        # e, s and x_c as the rows of one buffer (the rotation rows are cleared in one call)
        self._signals = np.zeros((3, 6))
        self.error, self.sliding, self.task_velocity = self._signals
        self.error_norm = 0.0
        self.sliding_position = [0.0, 0.0, 0.0]
        # the integrator's position rows as floats (the rotation rows in arrays)
        self._xc_committed = [0.0, 0.0, 0.0]
        self._xc_pending = [0.0, 0.0, 0.0]
        self._half_step_committed = [0.0, 0.0, 0.0]
        self._half_step_pending = [0.0, 0.0, 0.0]
        self._xc_rotation_committed = np.zeros(3)
        self._xc_rotation_pending = np.zeros(3)
        self._rotation_rows_used = False

    def reset(self) -> None:
        """Forget the integrator: the next step starts from the velocity measured then."""
        self._xc_committed = self._xc_pending = [0.0, 0.0, 0.0]
        self._half_step_committed = [0.0, 0.0, 0.0]
        self._xc_rotation_committed[:] = 0.0
        self._xc_rotation_pending[:] = 0.0

    def commit(self) -> None:
        """The step's command was sent: its x_c and half step become the integrator's state."""
        self._xc_committed = self._xc_pending  # new lists each step: nothing is copied
        self._half_step_committed = self._half_step_pending
        if self._rotation_rows_used:
            self._xc_rotation_committed[:] = self._xc_rotation_pending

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
        velocity = np.dot(jac, u)  # what the last command does here (all six rows: one call)
        if rotate:
            self._rotation(rotation, velocity, reference, dt, first)
            self._rotation_rows_used = True
        elif self._rotation_rows_used:
            self._signals[:, 3:] = 0.0
            self._xc_rotation_pending[:] = 0.0
            self._xc_rotation_committed[:] = 0.0  # read again only once the rows come back
            self._rotation_rows_used = False
        # the position rows in floats: cheaper than numpy calls on 3-vectors
        g = self.gains
        surface, proportional, switching = g.surface, g.proportional, g.switching
        inv_boundary, windup = 1.0 / g.boundary, self.windup
        half = 0.5 * dt
        errors, slidings, integrated, half_steps, commanded = [], [], [], [], []
        # the velocity has six rows, the rest three (no keyword: zip's slow call path)
        for p, p_d, v_d, a_d, v_now, v_half, last in zip(  # noqa: B905
            position.tolist(),
            reference.position.tolist(),
            reference.velocity.tolist(),
            reference.acceleration.tolist(),
            velocity.tolist(),
            self._half_step_committed,
            self._xc_committed,
        ):
            # the last command was the midpoint velocity of its step: at its end, the velocity
            # is that plus half a step of its acceleration (e' = J u_{k-1} + dt/2 a_{k-1} - p_d')
            v = v_now + v_half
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
        err, sliding, xc = self.error, self.sliding, self.task_velocity
        err[0], err[1], err[2] = errors  # entry by entry: cheaper than converting lists
        sliding[0], sliding[1], sliding[2] = slidings
        xc[0], xc[1], xc[2] = commanded
        self._xc_pending, self._half_step_pending = integrated, half_steps
        e_x, e_y, e_z = errors
        self.error_norm = math.sqrt(e_x * e_x + e_y * e_y + e_z * e_z)
        self.sliding_position = slidings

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
            gap = np.clip(self._xc_rotation_committed - velocity[3:], -self.windup, self.windup)
        pending = self._xc_rotation_pending
        pending[:] = velocity[3:] + gap + dt * acc
        xc[3:] = pending + (0.5 * dt) * acc
