r"""The carried object: a rigid body with a pose, a shape to draw, and grasp frames fixed in it.

The object moves in the plane with a constant height: its pose is (x, y, z, psi), position of its
origin [m] and heading about the world z axis [rad]. A grasp is a point fixed in the object,
``r`` in the object frame; in the world it is

.. math::

    g = o + R_z(\psi) \, r .

Each robot's end effector holds one grasp through a spherical joint (a ball grasp: forces, no
torques), so only grasp positions are prescribed; see :mod:`multi.springs` for the forces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from wmm_pin.errors import DuplicateGrasp, InvalidTeam, NoGrasps

#: Shapes a payload is drawn as.
SHAPES = ("bar", "plate", "box")
#: Closest two grasps of one payload may be [m].
MIN_GRASP_SEPARATION = 0.05


@dataclass(frozen=True)
class Grasp:
    """A grasp point fixed in the object.

    Attributes:
        name: Its name (unique within a payload).
        position: ``grasp_in_object``, shape (3,) [m]; read-only.
    """

    name: str
    position: np.ndarray

    def __post_init__(self) -> None:
        """Validate: a non-empty name, three finite coordinates."""
        if not isinstance(self.name, str) or not self.name:
            raise InvalidTeam("grasp.name", f"expected a non-empty string, got {self.name!r}")
        try:
            position = np.array(self.position, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidTeam(f"grasps[{self.name}].position", "expected 3 numbers") from None
        if position.shape != (3,) or not np.all(np.isfinite(position)):
            raise InvalidTeam(
                f"grasps[{self.name}].position", f"expected 3 finite numbers, got {self.position!r}"
            )
        position.flags.writeable = False
        object.__setattr__(self, "position", position)

    def __eq__(self, other: object) -> bool:
        """Equal name and position."""
        if not isinstance(other, Grasp):
            return NotImplemented
        return self.name == other.name and np.array_equal(self.position, other.position)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class Payload:
    """A rigid object carried by a team.

    Attributes:
        shape: ``"bar"``, ``"plate"`` or ``"box"`` (for drawing).
        size: Extent along the object's x, y, z axes [m], centred on its origin.
        grasps: The grasp frames, at least one, pairwise at least
            :data:`MIN_GRASP_SEPARATION` apart, names unique.
        mass: Mass [kg] (the physics plant's object has it; the kinematic plant's
            quasi-static object is weightless).
        inertia: Principal moments of inertia about its x, y, z axes through its origin, its
            centre of mass [kg m^2] (``None``: a uniform box of its size and mass).
    """

    shape: str
    size: tuple[float, float, float]
    grasps: tuple[Grasp, ...] = field(default_factory=tuple)
    mass: float = 5.0
    inertia: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        """Validate the shape, the size and the grasps."""
        if self.shape not in SHAPES:
            raise InvalidTeam("payload.shape", f"{self.shape!r}; valid: {', '.join(SHAPES)}")
        size = tuple(float(v) for v in self.size)
        if len(size) != 3 or not all(math.isfinite(v) and v >= 0 for v in size):
            raise InvalidTeam("payload.size", f"expected 3 finite sizes >= 0, got {self.size!r}")
        object.__setattr__(self, "size", size)
        grasps = tuple(self.grasps)
        if not grasps:
            raise NoGrasps("payload.grasps", "a payload needs at least one grasp")
        for grasp in grasps:
            if not isinstance(grasp, Grasp):
                raise InvalidTeam("payload.grasps", f"expected Grasp objects, got {grasp!r}")
        for i, a in enumerate(grasps):
            for b in grasps[i + 1 :]:
                if a.name == b.name:
                    raise DuplicateGrasp("payload.grasps", f"two grasps are named {a.name!r}")
                gap = float(np.linalg.norm(a.position - b.position))
                if gap < MIN_GRASP_SEPARATION:
                    raise DuplicateGrasp(
                        "payload.grasps",
                        f"grasps {a.name!r} and {b.name!r} are {gap:.3g} m apart (at least "
                        f"{MIN_GRASP_SEPARATION} m)",
                    )
        object.__setattr__(self, "grasps", grasps)
        if not (isinstance(self.mass, int | float) and math.isfinite(self.mass) and self.mass > 0):
            raise InvalidTeam("payload.mass", f"must be positive, got {self.mass!r}")
        if self.inertia is not None:
            moments = tuple(self.inertia)
            if len(moments) != 3 or not all(
                isinstance(v, int | float) and math.isfinite(v) and v > 0 for v in moments
            ):
                raise InvalidTeam("payload.inertia", f"expected 3 positive moments, got {moments}")
            low, middle, high = sorted(float(v) for v in moments)
            if low + middle < high * (1.0 - 1e-9):
                raise InvalidTeam("payload.inertia", "no rigid body has these moments (a + b < c)")
            object.__setattr__(self, "inertia", tuple(float(v) for v in moments))

    @property
    def moments(self) -> tuple[float, float, float]:
        """Principal moments of inertia about the object's axes [kg m^2] (see ``inertia``)."""
        if self.inertia is not None:
            return self.inertia
        x, y, z = self.size
        m = self.mass / 12.0
        return (m * (y * y + z * z), m * (x * x + z * z), m * (x * x + y * y))

    # ------------------------------------------------------------------ shapes
    @classmethod
    def bar(cls, length: float = 1.2, **kwargs: object) -> Payload:
        """A bar along the object's x axis with a grasp near each end (5 cm in)."""
        half = 0.5 * float(length) - 0.05
        grasps = (
            Grasp("back", np.array([-half, 0.0, 0.0])),
            Grasp("front", np.array([half, 0.0, 0.0])),
        )
        return cls("bar", (float(length), 0.04, 0.04), grasps, **kwargs)  # type: ignore[arg-type]

    @classmethod
    def plate(cls, radius: float = 0.6, count: int = 3, **kwargs: object) -> Payload:
        """A square plate with ``count`` grasps evenly spaced on a circle of ``radius`` [m].

        The first grasp is on the object's +x axis (the front); the plate is a square of side
        ``2 * radius``, so every grasp lies on it.
        """
        return cls("plate", (2.0 * radius, 2.0 * radius, 0.02), ring(radius, count), **kwargs)  # type: ignore[arg-type]

    @classmethod
    def table(cls, length: float = 1.6, width: float = 1.0, **kwargs: object) -> Payload:
        """A table top (a box) with a grasp at each corner (5 cm in)."""
        hx, hy = 0.5 * float(length) - 0.05, 0.5 * float(width) - 0.05
        grasps = tuple(
            Grasp(name, np.array([sx * hx, sy * hy, 0.0]))
            for name, sx, sy in (
                ("front_left", 1, 1),
                ("rear_left", -1, 1),
                ("rear_right", -1, -1),
                ("front_right", 1, -1),
            )
        )
        return cls("box", (float(length), float(width), 0.04), grasps, **kwargs)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ geometry
    @property
    def grasp_positions(self) -> np.ndarray:
        """Every grasp's ``grasp_in_object``, shape (n_grasps, 3) [m]."""
        return np.array([g.position for g in self.grasps])

    def index(self, name: str) -> int:
        """Index of the grasp called ``name``.

        Raises:
            InvalidTeam: No such grasp (the message lists them).
        """
        for i, grasp in enumerate(self.grasps):
            if grasp.name == name:
                return i
        names = ", ".join(g.name for g in self.grasps)
        raise InvalidTeam("grasp", f"unknown grasp {name!r}; grasps: {names}")

    def grasp_points(self, pose: npt.ArrayLike) -> np.ndarray:
        """World positions of the grasps for the object pose (x, y, z, psi), shape (n, 3)."""
        x, y, z, psi = (float(v) for v in np.asarray(pose, dtype=float).reshape(4))
        return transform_points(self.grasp_positions, x, y, z, psi)

    def outline(self, pose: npt.ArrayLike) -> np.ndarray:
        """Top-view outline in the world for the pose (x, y, z, psi), shape (k, 2) [m].

        A rectangle for a plate or a box; for a bar, its rectangle too (thin).
        """
        hx, hy = 0.5 * self.size[0], 0.5 * self.size[1]
        corners = np.array([[hx, hy, 0.0], [-hx, hy, 0.0], [-hx, -hy, 0.0], [hx, -hy, 0.0]])
        x, y, z, psi = (float(v) for v in np.asarray(pose, dtype=float).reshape(4))
        return transform_points(corners, x, y, z, psi)[:, :2]


def ring(radius: float, count: int) -> tuple[Grasp, ...]:
    """``count`` grasps evenly spaced on the horizontal circle of ``radius`` [m], first on +x.

    Raises:
        InvalidTeam: A non-positive radius or count (field ``payload.radius`` / ``.count``).
    """
    if not (isinstance(radius, int | float) and math.isfinite(radius) and radius > 0):
        raise InvalidTeam("payload.radius", f"must be positive, got {radius!r}")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InvalidTeam("payload.count", f"must be a positive integer, got {count!r}")
    return tuple(
        Grasp(
            f"g{i}",
            np.array(
                [
                    radius * math.cos(2.0 * math.pi * i / count),
                    radius * math.sin(2.0 * math.pi * i / count),
                    0.0,
                ]
            ),
        )
        for i in range(count)
    )


def transform_points(points: np.ndarray, x: float, y: float, z: float, psi: float) -> np.ndarray:
    """``points`` (k, 3) in the object frame, expressed in the world for the pose."""
    c, s = math.cos(psi), math.sin(psi)
    out = np.empty_like(points, dtype=float)
    out[:, 0] = x + c * points[:, 0] - s * points[:, 1]
    out[:, 1] = y + s * points[:, 0] + c * points[:, 1]
    out[:, 2] = z + points[:, 2]
    return out
