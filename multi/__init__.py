"""Several wheeled mobile manipulators carrying one object.

:class:`Payload` and :class:`Grasp` (the object), :class:`ObjectTrajectory` (its motion),
:class:`Team` (robots, payload, trajectory, start-up), the :class:`Coordinator` protocol with
:class:`DecentralisedCoordinator` (one task-space tracker per robot) and
:class:`CentralisedCoordinator` (one QP over all robots), :class:`GraspSprings` (equilibrium pose
and internal forces), :class:`KinematicTeamPlant`, :func:`simulate_team` and :func:`team_metrics`.
"""

from multi.centralised import CentralGains, CentralisedCoordinator
from multi.coordination import Coordinator, CoordinatorSignals, SlowingLaw
from multi.decentralised import DecentralisedCoordinator
from multi.object_path import LinePath2, ObjectReference, ObjectTrajectory, SCurvePath
from multi.payload import Grasp, Payload
from multi.springs import GraspSprings
from multi.team import Team
from multi.team_log import CoordinatorLog, ObjectLog, TeamLog, team_metrics
from multi.team_plant import KinematicTeamPlant, ObjectState, TeamPlant
from multi.team_sim import TeamStepRecord, simulate_team
from wmm_pin.errors import DuplicateGrasp, EmptyTeam, GraspOutOfReach, InvalidTeam, NoGrasps

__all__ = [
    "CentralGains",
    "CentralisedCoordinator",
    "Coordinator",
    "CoordinatorLog",
    "CoordinatorSignals",
    "DecentralisedCoordinator",
    "DuplicateGrasp",
    "EmptyTeam",
    "Grasp",
    "GraspOutOfReach",
    "GraspSprings",
    "InvalidTeam",
    "KinematicTeamPlant",
    "LinePath2",
    "NoGrasps",
    "ObjectLog",
    "ObjectReference",
    "ObjectState",
    "ObjectTrajectory",
    "Payload",
    "SCurvePath",
    "SlowingLaw",
    "Team",
    "TeamLog",
    "TeamPlant",
    "TeamStepRecord",
    "simulate_team",
    "team_metrics",
]
