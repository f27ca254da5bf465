"""The physics plant of one robot: the robot in MuJoCo on a floor, a :class:`~wmm_pin.plant.Plant`.

:class:`MujocoPlant` builds the robot's physics model from the URDF it was loaded from
(:mod:`wmm_pin.physics.model`: free base, wheel and caster contacts, torque-limited servos),
places it on a floor (:mod:`wmm_pin.physics.world`) and steps it: each call to :meth:`step`
holds the command's servo setpoints (:mod:`wmm_pin.physics.member`) over as many physics steps
as the control step holds. A reset puts the robot at the state given, at rest, and lets it settle
on its wheels for :attr:`~wmm_pin.physics.PhysicsOptions.settle` seconds before t = 0. The same
seed gives the same run bit for bit (MuJoCo is deterministic for one version on one machine).
"""

from __future__ import annotations

import mujoco
import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.physics.member import WorldRobot
from wmm_pin.physics.model import robot_spec
from wmm_pin.physics.options import PhysicsOptions
from wmm_pin.physics.world import World
from wmm_pin.plant import Applied, seeded
from wmm_pin.robot import WMM
from wmm_pin.scene import Scene
from wmm_pin.sim_options import SimOptions, whole_steps
from wmm_pin.state import Command, State


def substeps(dt: float, timestep: float) -> int:
    """Physics steps in a control step ``dt`` [s].

    Raises:
        InvalidParameter: ``dt`` is not a whole number (at least 1) of physics steps.
    """
    count = whole_steps(dt, timestep, "dt", step="physics.timestep")
    if count < 1:
        raise InvalidParameter("dt", f"{dt} s is shorter than the physics step {timestep} s")
    return count


class MujocoPlant:
    """One robot in MuJoCo (see the module docstring); a :class:`~wmm_pin.plant.Plant`.

    Args:
        robot: The robot.
        physics: Floor, contacts, servos and physics step (defaults: :class:`PhysicsOptions`).
        options: Sensing and the wheel and joint-rate limits (the kinematic plant's slip and
            disturbances are refused: the floor and the servos make them).
        scene: Obstacles in the world (:class:`~wmm_pin.physics.world.World`): the base and
            the arm touch them.

    Raises:
        PhysicsModelError: MuJoCo cannot build the robot's model.
        InvalidParameter: Options the physics plant does not take.
        InvalidURDF: With obstacles, the robot's collision geometry (the arm's shapes) cannot
            be loaded, as :class:`~wmm_pin.collision_model.CollisionModel` raises it.
    """

    def __init__(
        self,
        robot: WMM,
        physics: PhysicsOptions | None = None,
        options: SimOptions | None = None,
        scene: Scene | None = None,
    ) -> None:
        """Build and compile the robot's physics model."""
        physics = physics or PhysicsOptions()
        options = options or SimOptions()
        for name, value, kind in (
            ("physics", physics, PhysicsOptions),
            ("options", options, SimOptions),
        ):
            if not isinstance(value, kind):
                raise InvalidParameter(name, f"expected {kind.__name__}, got {value!r}")
        self.physics = physics
        shapes = isinstance(scene, Scene) and len(scene) > 0  # arm shapes: they touch obstacles
        self.world = World([robot_spec(robot, physics, shapes)], physics, scene=scene)
        self.member = WorldRobot(self.world, 0, robot, options)
        self._settle = round(physics.settle / physics.timestep)
        self._steps: dict[float, int] = {}

    # ------------------------------------------------------------------ the Plant protocol
    @property
    def robot(self) -> WMM:
        """The robot."""
        return self.member.robot

    @property
    def options(self) -> SimOptions:
        """Sensing and limit options."""
        return self.member.options

    @property
    def seed(self) -> int:
        """The seed of the last reset."""
        return self.member.seed

    @property
    def state(self) -> State:
        """The true state now."""
        return self.member.state

    @property
    def applied(self) -> Applied:
        """The wheel setpoints of the last step (after saturation)."""
        return self.member.applied

    @property
    def wheel_angles(self) -> tuple[float, float]:
        """(left, right) wheel angles since the reset [rad], positive forward."""
        return self.member.wheel_angles

    def reset(self, state: State, rng: np.random.Generator | None = None) -> None:
        """Place the robot at ``state`` at rest, let it settle, start the clock and the sensors.

        The sensors draw from the same child of the run's generator as the kinematic plant's,
        so one seed gives both plants the same sensor noise.
        """
        seed, generator = seeded(self.options, rng)
        world = self.world
        world.reset()
        self.member.place(state)
        world.forward()
        self.member.check_clear()
        world.advance(self._settle)
        self.member.start(seed, generator.spawn(4)[3])

    def step(self, command: Command, dt: float) -> State:
        """Hold ``command`` for ``dt`` [s] (whole physics steps) and return the true state.

        Raises:
            InvalidParameter: ``dt`` is not a whole number of physics steps.
            InvalidState: A command of the wrong size.
            PhysicsModelError: The simulation became non-finite.
        """
        steps = self._steps.get(dt)
        if steps is None:
            steps = self._steps[dt] = substeps(dt, self.physics.timestep)
        self.member.command(command, dt)
        self.world.advance(steps)
        return self.member.update(dt)

    def measure(self) -> State:
        """What the sensors report now (odometry from the wheel joints, noise, delay)."""
        return self.member.measure()

    def describe(self) -> dict:
        """``{"plant": "mujoco", "options": ..., "physics": ..., gains, limits, model size}``."""
        return {
            "plant": "mujoco",
            **self.member.describe(),
            "physics": self.physics.describe(),
            "model": self.world.describe(),
            "mujoco": mujoco.__version__,
        }

    # ------------------------------------------------------------------ what physics adds
    @property
    def peak_wheel_torque(self) -> float:
        """Largest |wheel servo torque| at the end of a step since the reset [N m]."""
        return self.member.peak_wheel_torque

    def tilt(self) -> float:
        """Angle between the base's z axis and the vertical now [rad]."""
        return self.world.tilt(0)
