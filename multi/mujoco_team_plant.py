r"""A team's physics plant: every robot and the carried object in one MuJoCo world.

:class:`MujocoTeamPlant` is a :class:`~multi.team_plant.TeamPlant`: each robot is its physics
model (:mod:`wmm_pin.physics.model`), all on one floor, and the object is a free rigid body with
the payload's mass and inertia (:attr:`~multi.payload.Payload.moments`). Each grasp is a MuJoCo
``connect`` equality between the robot's end effector and its grasp point: a ball joint, as the
kinematic model's grasps (forces, no torques). At a reset the object is placed where the grasp
springs would hold it (their equilibrium for the end effectors' start positions) and the team
settles with it before t = 0.

The forces come from the constraint solver: ``grasp_forces`` are the grasps' whole forces on the
object (they carry its weight and accelerate it); ``forces``, the internal ones, are their part
that moves nothing, the component in the null space of the grasp map

.. math::

    G = \begin{bmatrix} I & \cdots & I \\ [r_1]_\times & \cdots & [r_n]_\times \end{bmatrix},
    \qquad f_{int} = (I - G^+ G) f,

with r_i the grasp points from the object's centre of mass (the least-norm split of the load
between the grasps, the rest squeezing or stretching the object). Beside them, ``spring_forces``
are what the kinematic plant's grasp springs (:class:`~multi.springs.GraspSprings`) predict for
the same end-effector positions, so both models of the internal forces sit in one log.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from multi.team import Team
from multi.team_plant import ObjectState, robot_options
from wmm_pin.errors import InvalidTeam
from wmm_pin.kinematics import ee_position
from wmm_pin.physics import PhysicsOptions, require_mujoco
from wmm_pin.plant import seeded
from wmm_pin.scene import Scene
from wmm_pin.sim_options import SimOptions
from wmm_pin.state import Command, State


def internal_forces(forces: np.ndarray, points: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """The internal part of grasp forces: their component in the null space of the grasp map.

    Args:
        forces: Each grasp's force on the object, shape (n, 3) [N].
        points: The grasp points, shape (n, 3) [m].
        centre: The object's centre of mass, shape (3,) [m].

    Returns:
        The internal forces, shape (n, 3) [N] (zero sum, zero moment about ``centre``).
    """
    n = forces.shape[0]
    grasp_map = np.zeros((6, 3 * n))
    for i, (rx, ry, rz) in enumerate(points - centre):
        grasp_map[:3, 3 * i : 3 * i + 3] = np.eye(3)
        grasp_map[3:, 3 * i : 3 * i + 3] = ((0.0, -rz, ry), (rz, 0.0, -rx), (-ry, rx, 0.0))
    stacked = forces.reshape(-1)
    load = np.linalg.pinv(grasp_map) @ (grasp_map @ stacked)
    return (stacked - load).reshape(n, 3)


class MujocoTeamPlant:
    """Every robot and the object in MuJoCo (see the module docstring); a ``TeamPlant``.

    Args:
        team: The team (its payload's ``mass`` and ``moments`` make the object).
        physics: Floor, contacts, servos, grasp constraints, physics step.
        options: One :class:`SimOptions` for every robot, or one per robot (sensing and
            limits; the kinematic plant's slip and disturbances are refused).
        seed: Seed of the team's random signals, as for
            :class:`~multi.team_plant.KinematicTeamPlant`.

    Raises:
        PhysicsNotInstalled: MuJoCo is not installed.
        PhysicsModelError: MuJoCo cannot build a robot's model or the world.
        InvalidURDF: With obstacles, a robot's collision geometry (its arm's shapes) cannot
            be loaded.
    """

    def __init__(
        self,
        team: Team,
        physics: PhysicsOptions | None = None,
        options: SimOptions | Sequence[SimOptions] | None = None,
        *,
        seed: int | None = None,
        scene: Scene | None = None,
    ) -> None:
        """Build and compile the team's world (``scene``: obstacles the robots and object touch).

        The robots touch each other too, bases and arms (their collision models' shapes).
        """
        require_mujoco()
        from wmm_pin.physics.member import WorldRobot
        from wmm_pin.physics.model import robot_spec
        from wmm_pin.physics.world import ObjectSpec, World

        physics = physics or PhysicsOptions()
        if not isinstance(physics, PhysicsOptions):
            raise InvalidTeam("physics", f"expected PhysicsOptions, got {physics!r}")
        each = robot_options(options, team.size)
        payload = team.payload
        carried = ObjectSpec(
            size=payload.size,
            mass=payload.mass,
            inertia=payload.moments,
            grasps=tuple(
                (i, (float(x), float(y), float(z))) for i, (x, y, z) in enumerate(team.offsets)
            ),
        )
        self.team = team
        self.physics = physics
        # arm shapes: they touch the obstacles and the other robots
        shapes = team.size > 1 or (isinstance(scene, Scene) and len(scene) > 0)
        specs = [robot_spec(r, physics, shapes) for r in team.robots]
        self.world = World(specs, physics, carried, scene)
        self.robots = [
            WorldRobot(self.world, i, robot, o)
            for i, (robot, o) in enumerate(zip(team.robots, each, strict=True))
        ]
        self.control_period = each[0].control_period
        self.sensing_delay = max(o.sensing_delay for o in each)
        self._seed_options = SimOptions(seed=seed if seed is not None else each[0].seed)
        self._settle = round(physics.settle / physics.timestep)
        self._steps: dict[float, int] = {}
        self.seed = 0
        self._psi = 0.0

    def reset(self, states: Sequence[State]) -> None:
        """Every robot at its state, the object between their grasps; settle; start the clock."""
        team = self.team
        if len(states) != team.size:
            raise InvalidTeam("initial_states", f"expected {team.size} states, got {len(states)}")
        self.seed, generator = seeded(self._seed_options, None)
        world = self.world
        world.reset()
        for robot, state in zip(self.robots, states, strict=True):
            robot.place(state)
        points = [ee_position(r, s).tolist() for r, s in zip(team.robots, states, strict=True)]
        pose = team.springs.equilibrium(points)
        self._psi = pose[3]
        world.place_object(pose)
        world.forward()
        for robot in self.robots:
            robot.check_clear()
        world.advance(self._settle)
        for robot, child in zip(self.robots, generator.spawn(team.size), strict=True):
            seed, robot_generator = seeded(robot.options, child)
            robot.start(seed, robot_generator.spawn(4)[3])

    def step(self, commands: Sequence[Command], dt: float) -> None:
        """Hold each robot's command for ``dt`` [s] (whole physics steps)."""
        from wmm_pin.physics.plant import substeps

        steps = self._steps.get(dt)
        if steps is None:
            steps = self._steps[dt] = substeps(dt, self.physics.timestep)
        for robot, command in zip(self.robots, commands, strict=True):
            robot.command(command, dt)
        self.world.advance(steps)
        for robot in self.robots:
            robot.update(dt)

    def measure(self) -> list[State]:
        """Each robot's sensor reading."""
        return [robot.measure() for robot in self.robots]

    def object_state(self) -> ObjectState:
        """The object's pose, the grasps' internal and whole forces, the springs' prediction."""
        world, team = self.world, self.team
        world.kinematics()
        x, y, z, yaw = world.object_pose()
        self._psi += math.remainder(yaw - self._psi, 2.0 * math.pi)  # unwrapped
        pose = (x, y, z, self._psi)
        ends = np.array([world.ee_position(i) for i in range(team.size)])
        whole = world.grasp_forces()
        internal = internal_forces(whole, world.grasp_points(), np.array((x, y, z)))
        springs = team.springs
        forces = [(fx, fy, fz) for fx, fy, fz in internal.tolist()]
        return ObjectState(
            pose,
            forces,
            springs.stretch(forces, pose),
            springs.distances.deviation(ends.tolist()),
            springs.forces(ends.tolist(), springs.equilibrium(ends.tolist())),
            [(fx, fy, fz) for fx, fy, fz in whole.tolist()],
        )

    def describe(self) -> dict:
        """``{"plant": "mujoco", "options": [...], "physics": ..., "object": ..., ...}``."""
        payload = self.team.payload
        return {
            "plant": "mujoco",
            "options": [robot.options.describe() for robot in self.robots],
            "robots_physics": [robot.parts.describe() for robot in self.robots],
            "physics": self.physics.describe(),
            "object": {"mass_kg": payload.mass, "inertia_kg_m2": list(payload.moments)},
            "stiffness_n_per_m": self.team.springs.stiffness.tolist(),
            "model": self.world.describe(),
        }

    @property
    def peak_wheel_torque(self) -> float:
        """Largest |wheel servo torque| of any robot since the reset [N m]."""
        return max(robot.peak_wheel_torque for robot in self.robots)
