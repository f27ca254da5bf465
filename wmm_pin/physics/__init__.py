"""Physics in the loop: the robot (or a team and its object) in MuJoCo, behind the same protocols.

:class:`MujocoPlant` is a :class:`~wmm_pin.plant.Plant` like the kinematic one: ``simulate(...,
plant=MujocoPlant(robot))`` runs any controller on the robot's physics model (free base on a
floor, wheel contacts with friction, casters, torque-limited servos; see
:mod:`wmm_pin.physics.model`). :class:`PhysicsOptions` holds its settings. MuJoCo is the optional
extra ``physics`` (``pip install 'wmm-pin[physics]'``); this package imports it only when a
physics plant is built, and :func:`require_mujoco` turns its absence into
:class:`~wmm_pin.errors.PhysicsNotInstalled`.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import TYPE_CHECKING, Any

from wmm_pin.errors import PhysicsNotInstalled
from wmm_pin.physics.options import PhysicsOptions

if TYPE_CHECKING:
    from wmm_pin.physics.plant import MujocoPlant

__all__ = ["MujocoPlant", "PhysicsOptions", "require_mujoco"]


def require_mujoco() -> ModuleType:
    """The ``mujoco`` module.

    Raises:
        PhysicsNotInstalled: MuJoCo is not installed (the message says how to install it).
    """
    try:
        return importlib.import_module("mujoco")
    except ImportError:
        raise PhysicsNotInstalled() from None


def __getattr__(name: str) -> Any:
    """``MujocoPlant``, imported on first use (it needs MuJoCo)."""
    if name == "MujocoPlant":
        require_mujoco()
        from wmm_pin.physics.plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
