"""Several wheeled mobile manipulators carrying one object.

:class:`Payload` and :class:`Grasp` (the object), :class:`ObjectTrajectory` (its motion),
:class:`Team` (robots, payload, trajectory, start-up), :class:`Coordinator` (decentralised: one
task-space tracker per robot) and :class:`CentralisedCoordinator` (one QP over all robots),
:class:`GraspSprings` (equilibrium pose and internal forces), :func:`simulate_team` and
:func:`team_metrics`.
"""

from multi.coordinator import CentralGains, CentralisedCoordinator, Coordinator, SlowingLaw
from multi.errors import DuplicateGrasp, EmptyTeam, GraspOutOfReach, InvalidTeam, NoGrasps
from multi.object_path import LinePath2, ObjectReference, ObjectTrajectory, SCurvePath
from multi.payload import Grasp, Payload
from multi.springs import GraspSprings
from multi.team import Team
from multi.team_sim import ObjectLog, TeamLog, simulate_team, team_metrics

__all__ = [
    "CentralGains",
    "CentralisedCoordinator",
    "Coordinator",
    "DuplicateGrasp",
    "EmptyTeam",
    "Grasp",
    "GraspOutOfReach",
    "GraspSprings",
    "InvalidTeam",
    "LinePath2",
    "NoGrasps",
    "ObjectLog",
    "ObjectReference",
    "ObjectTrajectory",
    "Payload",
    "SCurvePath",
    "SlowingLaw",
    "Team",
    "TeamLog",
    "simulate_team",
    "team_metrics",
]
