"""A team's plant: every robot's plant and the carried object, as the team loop sees them.

:class:`KinematicTeamPlant` is one :class:`~wmm_pin.plant.KinematicPlant` per robot (each
with its own :class:`~wmm_pin.sim_options.SimOptions`, so every perturbation of a single robot
applies to each member) and the quasi-static object of :class:`~multi.springs.GraspSprings`:
the object sits where the grasp springs balance and the internal forces follow. The physics
team plant (:class:`~multi.mujoco_team_plant.MujocoTeamPlant`: one world with every robot and
the object) slots in the same way.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol, runtime_checkable

from multi.team import Team
from wmm_pin.errors import InvalidTeam
from wmm_pin.kinematics import ee_frame_state
from wmm_pin.plant import KinematicPlant, Plant, seeded
from wmm_pin.sim_options import SimOptions
from wmm_pin.state import Command, State


class ObjectState(NamedTuple):
    """The carried object now.

    Attributes:
        pose: (x, y, z, psi) [m, rad], psi unwrapped.
        forces: Internal force of each grasp on the object (what the grasps exert against each
            other and moves nothing), n rows of (x, y, z) [N].
        stretch: Each internal force's outward component (positive: stretch) [N].
        grasp_distance_deviation: Largest change of a distance between two grasps [m].
        spring_forces: What the grasp springs (:class:`~multi.springs.GraspSprings`) predict
            for the same end-effector positions, n rows [N] (the kinematic plant's ``forces``).
        grasp_forces: Each grasp's whole force on the object, its share of the object's weight
            and inertia included, n rows [N] (the kinematic plant's object is weightless and
            quasi-static: its ``forces``).
    """

    pose: tuple[float, float, float, float]
    forces: list[tuple[float, float, float]]
    stretch: list[float]
    grasp_distance_deviation: float
    spring_forces: list[tuple[float, float, float]]
    grasp_forces: list[tuple[float, float, float]]


@runtime_checkable
class TeamPlant(Protocol):
    """Every robot's body and the object, as the team loop sees them.

    Attributes:
        team: The team.
        robots: Each robot's plant (its ``state``, ``applied``, ``wheel_angles``).
        control_period: The robots' common control period (``None``: every step) [s].
        sensing_delay: The longest of the robots' sensing delays [s].
        seed: The seed of the last :meth:`reset`.
    """

    @property
    def team(self) -> Team:
        """The team."""
        ...

    @property
    def robots(self) -> Sequence[Plant]:
        """Each robot's plant."""
        ...

    @property
    def control_period(self) -> float | None:
        """The robots' common control period [s]."""
        ...

    @property
    def sensing_delay(self) -> float:
        """The longest sensing delay [s]."""
        ...

    @property
    def seed(self) -> int:
        """The seed of the last reset."""
        ...

    def reset(self, states: Sequence[State]) -> None:
        """Place every robot at its state at rest, the object between their grasps."""
        ...

    def step(self, commands: Sequence[Command], dt: float) -> None:
        """Hold each robot's command for ``dt`` seconds."""
        ...

    def measure(self) -> list[State]:
        """What each robot's sensors report now."""
        ...

    def object_state(self) -> ObjectState:
        """The object's pose and the grasp forces now."""
        ...

    def describe(self) -> dict:
        """The plant's kind and parameters, JSON-serialisable."""
        ...


def robot_options(
    options: SimOptions | Sequence[SimOptions] | None, count: int
) -> list[SimOptions]:
    """One :class:`SimOptions` per robot: ``options`` itself for all, or one given per robot.

    Raises:
        InvalidTeam: A list of the wrong length, or different control periods.
    """
    if options is None or isinstance(options, SimOptions):
        each = [options or SimOptions()] * count
    else:
        each = list(options)
        if len(each) != count or not all(isinstance(o, SimOptions) for o in each):
            raise InvalidTeam("options", f"expected one SimOptions or {count} of them")
    periods = {o.control_period for o in each}
    if len(periods) > 1:
        raise InvalidTeam("control_period", f"the robots' control periods differ: {periods}")
    return each


class KinematicTeamPlant:
    """Kinematic robots and a spring-held quasi-static object (see the module docstring).

    Args:
        team: The team.
        options: One :class:`SimOptions` for every robot, or one per robot.
        seed: Seed of the team's random signals, each robot drawing from its own child of it;
            by default the first robot's ``options.seed`` (a fresh seed, recorded, when that is
            ``None``). The other robots' ``seed`` fields are not used.
    """

    def __init__(
        self,
        team: Team,
        options: SimOptions | Sequence[SimOptions] | None = None,
        *,
        seed: int | None = None,
    ) -> None:
        """One kinematic plant per robot."""
        each = robot_options(options, team.size)
        self.team = team
        self.robots = [KinematicPlant(r, o) for r, o in zip(team.robots, each, strict=True)]
        self.control_period = each[0].control_period
        self.sensing_delay = max(o.sensing_delay for o in each)
        self._seed_options = SimOptions(seed=seed if seed is not None else each[0].seed)
        self.seed = 0
        self._psi: float | None = None

    def reset(self, states: Sequence[State]) -> None:
        """Every robot at its state; their random signals from children of the team's seed."""
        if len(states) != self.team.size:
            raise InvalidTeam(
                "initial_states", f"expected {self.team.size} states, got {len(states)}"
            )
        self.seed, generator = seeded(self._seed_options, None)
        for plant, state, child in zip(
            self.robots, states, generator.spawn(self.team.size), strict=True
        ):
            plant.reset(state, child)
        self._psi = None

    def step(self, commands: Sequence[Command], dt: float) -> None:
        """Hold each robot's command for ``dt`` [s]."""
        for plant, command in zip(self.robots, commands, strict=True):
            plant.step(command, dt)

    def measure(self) -> list[State]:
        """Each robot's sensor reading."""
        return [plant.measure() for plant in self.robots]

    def object_state(self) -> ObjectState:
        """The spring equilibrium of the true end effectors and the forces at it."""
        team = self.team
        points = [
            ee_frame_state(plant.robot, plant.state).position.tolist() for plant in self.robots
        ]
        springs = team.springs
        x, y, z, psi = springs.equilibrium(points)
        if self._psi is not None:  # unwrap the heading
            psi = self._psi + math.remainder(psi - self._psi, 2.0 * math.pi)
        self._psi = psi
        pose = (x, y, z, psi)
        forces = springs.forces(points, pose)
        return ObjectState(
            pose,
            forces,
            springs.stretch(forces, pose),
            springs.distances.deviation(points),
            forces,
            forces,
        )

    def describe(self) -> dict:
        """``{"plant": "kinematic", "options": [...], "stiffness_n_per_m": [...]}``."""
        return {
            "plant": "kinematic",
            "options": [plant.options.describe() for plant in self.robots],
            "stiffness_n_per_m": self.team.springs.stiffness.tolist(),
        }
