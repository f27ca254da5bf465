"""The plant of an experiment: ``sim.plant`` and its ``[physics]`` table.

The kinematic plant needs nothing beyond the core install; the MuJoCo plant (``sim.plant =
"mujoco"``) needs the optional extra ``physics`` and is refused with
:class:`~wmm_pin.errors.PhysicsNotInstalled` (saying how to install it) when MuJoCo is missing.
Its world holds the scene's obstacles (``collisions.scene``): the bases touch them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from wmm_pin.experiments.checks import section_object
from wmm_pin.experiments.collisions import scene_of
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.physics.options import PhysicsOptions
from wmm_pin.plant import KinematicPlant, Plant
from wmm_pin.robot import WMM
from wmm_pin.scene import Scene
from wmm_pin.sim_options import SimOptions

if TYPE_CHECKING:
    from multi.team import Team
    from multi.team_plant import TeamPlant


def physics_options(exp: Experiment) -> PhysicsOptions:
    """The ``[physics]`` table as :class:`~wmm_pin.physics.PhysicsOptions`."""
    return section_object(exp, "physics", PhysicsOptions)


def robot_plant(exp: Experiment, robot: WMM, options: SimOptions) -> Plant:
    """The plant ``sim.plant`` names, for one robot with ``options``.

    Raises:
        PhysicsNotInstalled: ``sim.plant = "mujoco"`` without MuJoCo installed.
    """
    if exp.get("sim.plant") == "mujoco":
        from wmm_pin import physics

        return physics.MujocoPlant(robot, physics_options(exp), options, scene=_scene(exp))
    return KinematicPlant(robot, options)


def team_plant(exp: Experiment, team: Team, options: Sequence[SimOptions]) -> TeamPlant:
    """The team plant ``sim.plant`` names, with one :class:`SimOptions` per robot.

    Raises:
        PhysicsNotInstalled: ``sim.plant = "mujoco"`` without MuJoCo installed.
    """
    if exp.get("sim.plant") == "mujoco":
        from multi.mujoco_team_plant import MujocoTeamPlant

        return MujocoTeamPlant(team, physics_options(exp), options, scene=_scene(exp))
    from multi.team_plant import KinematicTeamPlant

    return KinematicTeamPlant(team, options)


def _scene(exp: Experiment) -> Scene | None:
    """The experiment's obstacles (a scenario has none)."""
    return scene_of(exp) if "collisions" in exp.schema.names else None


def physics_figures(plant: object) -> dict[str, Any]:
    """What only a physics run measures: ``{"peak_wheel_torque_nm": ...}`` (else nothing)."""
    peak = getattr(plant, "peak_wheel_torque", None)
    return {} if peak is None else {"peak_wheel_torque_nm": float(peak)}
