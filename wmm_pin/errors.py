"""The exception tree of wmm-pin: every error it raises on purpose is a :class:`WmmError`."""

from __future__ import annotations

from collections.abc import Iterable


class WmmError(Exception):
    """Base class of every error raised by wmm-pin on purpose."""


class InvalidParameter(WmmError, ValueError):
    """A value given to the library is out of its domain.

    Attributes:
        field: Name of the offending field (for example ``"wheel_radius"``).
    """

    def __init__(self, field: str, message: str) -> None:
        """Name the field and say what is wrong with it."""
        self.field = field
        super().__init__(f"{field}: {message}")


class InvalidState(InvalidParameter):
    """A robot state is not finite or does not fit the robot."""


class InvalidURDF(WmmError):
    """A URDF file is missing, is not well-formed XML, or does not describe a usable robot."""


class URDFNotFound(InvalidURDF, FileNotFoundError):
    """The URDF file does not exist."""


class NoWheelsFound(InvalidURDF):
    """The base has no pair of wheel joints to drive it."""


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


class ViewerError(WmmError):
    """The Meshcat viewer could not start, lost its server, or cannot draw what it was given."""
