"""The exception tree of wmm-pin: every error it raises on purpose is a :class:`WmmError`.

Team input gets :class:`InvalidTeam` and its kinds. Messages name the field at fault and never
quote the content of a file they reject.
"""

from __future__ import annotations

from collections.abc import Iterable


class WmmError(Exception):
    """Base class of every error raised by wmm-pin on purpose."""


def pass_option(*names: str) -> str:
    """How to give robot options, in the words of every entry point.

    ``pass_option("wheel_radius")`` is ``"pass wheel_radius (--wheel-radius, [robot]
    wheel_radius)"``: the Python keyword, the command-line flag and the experiment file key
    share the name.
    """
    parts = [f"{n} (--{n.replace('_', '-')}, [robot] {n})" for n in names]
    return "pass " + " or ".join(parts)


class InvalidParameter(WmmError, ValueError):
    """A value given to the library is out of its domain.

    Attributes:
        field: Name of the offending field (for example ``"wheel_radius"``, ``"sim.dt"``).
        reason: What is wrong with it (the message without the field).
    """

    def __init__(self, field: str, reason: str) -> None:
        """Name the field and say what is wrong with it."""
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")

    def renamed(self, field: str) -> InvalidParameter:
        """The same error (same class, same reason) for another field name."""
        error = type(self).__new__(type(self))
        InvalidParameter.__init__(error, field, self.reason)
        return error


class InvalidState(InvalidParameter):
    """A robot state is not finite or does not fit the robot."""


class InvalidURDF(WmmError):
    """A URDF file is missing, is not well-formed XML, or does not describe a usable robot."""


class URDFNotFound(InvalidURDF, FileNotFoundError):
    """The URDF file does not exist."""


class MeshRefused(InvalidURDF):
    """A mesh or texture a URDF names may not be read (see :mod:`wmm_pin.meshes`).

    It lies outside the URDF's folder and the package roots, is no regular file, is too large,
    or has an unknown format; nothing has opened it.
    """


class NoWheelsFound(InvalidURDF):
    """The base has no pair of wheel joints to drive it."""


class WheelsOffAxle(InvalidURDF):
    """The wheels chosen are no differential drive.

    Their axes are not along the base's y axis, the two wheels do not share one axle line
    (a diagonal pair), or the wheels of a skid-steer base do not pair up across the base on
    shared axle lines.
    """


class WheelRadiusUnknown(InvalidURDF):
    """No wheel radius can be read off the URDF, or the wheels' radii disagree; give one."""


class FrameNotFound(WmmError, LookupError):
    """A frame name that the model does not have.

    Attributes:
        name: The name asked for.
        valid: The frame names the model has.
    """

    def __init__(self, name: str, valid: Iterable[str], what: str = "frame") -> None:
        """Say which name is unknown and list the valid ones."""
        self.name = name
        self.valid = sorted(set(valid))
        super().__init__(f"unknown {what} {name!r}; valid {what}s: {', '.join(self.valid)}")

    def __str__(self) -> str:  # LookupError would quote the message otherwise
        """The message, unquoted."""
        return str(self.args[0])


class UnreachableTarget(WmmError):
    """A target lies outside what the robot can reach."""


class InfeasibleTrajectory(WmmError):
    """A trajectory request whose limits or end postures cannot be met."""


class WrongReference(InvalidParameter):
    """A controller was given a kind of reference it cannot track (field ``reference``)."""


class NoSolutionFound(WmmError):
    """A QP solver did not return a solution.

    Attributes:
        problem: The problem it was given (a ``TaskSpaceQP`` or a ``CentralQP``).
        result: The solver's result (``result.info.status`` says why).
    """

    def __init__(self, problem: object, result: object) -> None:
        """Keep the problem and the result; the message gives the solver's status."""
        self.problem = problem
        self.result = result
        info = getattr(result, "info", None)
        status = getattr(info, "status", "unknown")
        super().__init__(f"the QP has no solution: osqp status {status!r}")


class SimulationError(WmmError):
    """A run could not go on (a non-finite command or state); ``log`` holds it up to there."""

    def __init__(self, message: str, log: object) -> None:
        """Keep the partial log (a ``Log``, or a ``TeamLog`` for a team run)."""
        super().__init__(message)
        self.log = log


class SweepInterrupted(WmmError):
    """The executor stopped running runs (a worker died, a future was cancelled).

    The runs recorded so far are kept; starting the sweep again resumes it.
    """


class PhysicsNotInstalled(WmmError):
    """The MuJoCo plant was asked for, and MuJoCo (the optional extra ``physics``) is missing."""

    def __init__(self) -> None:
        """Say how to install it."""
        super().__init__(
            "the MuJoCo plant needs the optional extra 'physics': "
            "pip install 'wmm-pin[physics]' (or pip install mujoco)"
        )


class PhysicsModelError(InvalidURDF):
    """MuJoCo cannot build, or cannot run, the physics model of a robot or a team."""


class ViewerError(WmmError):
    """The Meshcat viewer could not start, lost its server, or cannot draw what it was given."""


class CollisionError(WmmError):
    """Two shapes overlap although collision avoidance was on: the pair could not be kept apart.

    Attributes:
        pair: The two shapes, ``robot/object - obstacle or robot/object``.
        t: When [s].
        distance: Their signed distance [m] (negative: the depth of the overlap).
    """

    def __init__(self, pair: str, t: float, distance: float) -> None:
        """Name the pair, the time and the distance."""
        self.pair = pair
        self.t = t
        self.distance = distance
        super().__init__(
            f"collision at t = {t:.3f} s: {pair} overlap by {-distance * 1e3:.1f} mm "
            "although avoidance is on"
        )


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
