"""Errors of team input, each naming the offending field (all are ``WmmError``)."""

from __future__ import annotations

from wmm_pin.errors import InvalidParameter, UnreachableTarget


class InvalidTeam(InvalidParameter):
    """A team, payload or grasp assignment that cannot run (``field`` names what is wrong)."""


class EmptyTeam(InvalidTeam):
    """A team without robots."""


class NoGrasps(InvalidTeam):
    """A payload without grasp frames."""


class DuplicateGrasp(InvalidTeam):
    """Two grasps at one place, two grasps with one name, or two robots on one grasp."""


class GraspOutOfReach(InvalidTeam, UnreachableTarget):
    """A grasp that its robot cannot reach at the start."""
