"""The plant of an experiment: ``sim.plant`` and its ``[physics]`` table.

The kinematic plant needs nothing beyond the core install; the MuJoCo plant (``sim.plant =
"mujoco"``) needs the optional extra ``physics`` and is refused with
:class:`~wmm_pin.errors.PhysicsNotInstalled` (saying how to install it) when MuJoCo is missing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from wmm_pin.experiments.checks import section_object
from wmm_pin.experiments.experiment import Experiment
from wmm_pin.physics.options import PhysicsOptions
from wmm_pin.plant import KinematicPlant, Plant
from wmm_pin.robot import WMM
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

        return physics.MujocoPlant(robot, physics_options(exp), options)
    return KinematicPlant(robot, options)


def team_plant(exp: Experiment, team: Team, options: Sequence[SimOptions]) -> TeamPlant:
    """The team plant ``sim.plant`` names, with one :class:`SimOptions` per robot.

    Raises:
        PhysicsNotInstalled: ``sim.plant = "mujoco"`` without MuJoCo installed.
    """
    if exp.get("sim.plant") == "mujoco":
        from multi.mujoco_team_plant import MujocoTeamPlant

        return MujocoTeamPlant(team, physics_options(exp), options)
    from multi.team_plant import KinematicTeamPlant

    return KinematicTeamPlant(team, options)


def physics_figures(plant: object) -> dict[str, Any]:
    """What only a physics run measures: ``{"peak_wheel_torque_nm": ...}`` (else nothing)."""
    peak = getattr(plant, "peak_wheel_torque", None)
    return {} if peak is None else {"peak_wheel_torque_nm": float(peak)}
