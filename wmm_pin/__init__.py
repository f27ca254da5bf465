"""wmm-pin: wheeled mobile manipulators in Pinocchio.

The robot (:class:`WMM`), its state and inputs (:class:`State`, :class:`Command`), the
differential-drive base (:class:`DiffDriveBase`) and the exception tree rooted at
:class:`WmmError`. Kinematics live in :mod:`wmm_pin.kinematics`.
"""

from wmm_pin.base import DiffDriveBase
from wmm_pin.errors import (
    FrameNotFound,
    InfeasibleTrajectory,
    InvalidParameter,
    InvalidState,
    InvalidURDF,
    NoWheelsFound,
    UnreachableTarget,
    URDFNotFound,
    WmmError,
)
from wmm_pin.odometry import Odometry, WheelEncoder
from wmm_pin.resources import urdf_dir, urdf_path
from wmm_pin.robot import WMM
from wmm_pin.state import Command, State

__version__ = "0.1.0"

__all__ = [
    "WMM",
    "Command",
    "DiffDriveBase",
    "FrameNotFound",
    "InfeasibleTrajectory",
    "InvalidParameter",
    "InvalidState",
    "InvalidURDF",
    "NoWheelsFound",
    "Odometry",
    "State",
    "URDFNotFound",
    "UnreachableTarget",
    "WheelEncoder",
    "WmmError",
    "urdf_dir",
    "urdf_path",
]
