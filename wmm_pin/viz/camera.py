"""Where the camera of a Meshcat scene looks from, and the commands that put it there.

Three kinds of camera (:class:`Camera`):

- ``follow`` (the default): the camera keeps the robots (and what they carry) centred as they
  move, from one distance chosen so that they fit in the view at every time of the run: the
  whole robot is in the picture, the paths around it in context.
- ``overview``: one camera that sees every robot at every time and every path of the run.
- ``fixed``: a position and a target given in world coordinates [m].

The framing works on spheres that bound each geometry object of each robot (their centres at
the logged poses) and the extra objects; the view direction is :data:`VIEW_DIRECTION` and the
whole bounding sphere of what is framed fits in meshcat's vertical field of view
(:data:`FOV_DEG`), so nothing is cut off in a landscape window.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wmm_pin.errors import InvalidParameter
from wmm_pin.viz.meshcat_scene import set_property_command, set_transform_command

#: Camera kinds :class:`Camera` accepts.
CAMERA_MODES = ("follow", "overview", "fixed")
#: meshcat's default perspective camera: vertical field of view [deg].
FOV_DEG = 75.0
#: From the target towards the camera (world frame): from the front right, 35 degrees up.
VIEW_DIRECTION = np.array([0.35, -0.95, 0.8]) / np.linalg.norm([0.35, -0.95, 0.8])
#: The framed sphere's diameter is this fraction of the view's height.
FILL = 0.6
#: Smallest radius [m] framed (a small robot keeps some floor and path around it).
MIN_RADIUS = 0.45
#: Scene nodes that the camera shift moves (meshcat's orbit controls turn about the origin).
SHIFTED = ("/meshcat", "/Grid", "/Axes")


@dataclass(frozen=True)
class Camera:
    """How a view is framed: ``follow``, ``overview`` or ``fixed`` (see the module docstring).

    Args:
        mode: One of :data:`CAMERA_MODES`.
        position: Camera position [m], for ``fixed``.
        target: The point looked at [m], for ``fixed``.

    Raises:
        InvalidParameter: An unknown mode, or ``fixed`` without two finite, distinct points.
    """

    mode: str = "follow"
    position: tuple[float, float, float] | None = None
    target: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        """Check the mode and, for ``fixed``, the two points."""
        if self.mode not in CAMERA_MODES:
            raise InvalidParameter(
                "camera", f"expected one of {', '.join(CAMERA_MODES)}, got {self.mode!r}"
            )
        if self.mode != "fixed":
            if self.position is not None or self.target is not None:
                raise InvalidParameter("camera", f"{self.mode} takes no position or target")
            return
        points = [self.position, self.target]
        if any(p is None or len(p) != 3 or not np.all(np.isfinite(p)) for p in points):
            raise InvalidParameter("camera", "fixed needs a position and a target: X Y Z TX TY TZ")
        if np.abs(np.asarray(points, dtype=float)).max() > 1e6:  # float32 in the viewers
            raise InvalidParameter("camera", "fixed: X Y Z TX TY TZ must be within 1e+06 m")
        if np.allclose(self.position, self.target):  # type: ignore[arg-type]
            raise InvalidParameter("camera", "fixed: the position and the target coincide")

    @classmethod
    def parse(cls, words: str | Sequence[str] | None) -> Camera:
        """``follow``, ``overview`` or ``fixed X Y Z TX TY TZ`` (words or one string) [m].

        Raises:
            InvalidParameter: Anything else, naming ``camera``.
        """
        if words is None:
            return cls()
        items = words.split() if isinstance(words, str) else [str(w) for w in words]
        if not items:
            raise InvalidParameter("camera", "expected follow, overview or fixed X Y Z TX TY TZ")
        mode, numbers = items[0], items[1:]
        if mode != "fixed":
            if numbers:
                raise InvalidParameter("camera", f"{mode} takes no numbers, got {len(numbers)}")
            return cls(mode)
        if len(numbers) != 6:
            raise InvalidParameter(
                "camera", f"fixed needs six numbers X Y Z TX TY TZ [m], got {len(numbers)}"
            )
        try:
            values = [float(v) for v in numbers]
        except ValueError:
            raise InvalidParameter("camera", "fixed: X Y Z TX TY TZ must be numbers") from None
        return cls("fixed", tuple(values[:3]), tuple(values[3:]))  # type: ignore[arg-type]


def bounding_sphere(centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, float]:
    """A sphere (centre [m], radius [m]) holding every sphere (``centres`` (K, 3), ``radii``)."""
    lo = (centres - radii[:, None]).min(axis=0)
    hi = (centres + radii[:, None]).max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = float(np.max(np.linalg.norm(centres - centre, axis=1) + radii))
    return centre, radius


def distance_for(radius: float) -> float:
    """Camera distance [m] at which a sphere of ``radius`` [m] fills :data:`FILL` of the height."""
    return max(radius, MIN_RADIUS) / (FILL * math.tan(math.radians(FOV_DEG) / 2))


def framing(
    spheres: Sequence[tuple[np.ndarray, np.ndarray]],
) -> tuple[np.ndarray, np.ndarray]:
    """Targets (T, 3) [m] at each time and one distance [m] that fits every time's spheres.

    Args:
        spheres: Per time, (centres (K, 3), radii (K,)) of what is framed.
    """
    targets, radius = [], 0.0
    for centres, radii in spheres:
        centre, r = bounding_sphere(centres, radii)
        targets.append(centre)
        radius = max(radius, r)
    return np.array(targets), np.array(distance_for(radius))


def overview(
    spheres: Sequence[tuple[np.ndarray, np.ndarray]], path_points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(target, position) [m] of one camera that sees every time's spheres and the paths."""
    centres = np.vstack([c for c, _ in spheres] + [path_points.reshape(-1, 3)])
    radii = np.concatenate([r for _, r in spheres] + [np.zeros(len(path_points))])
    centre, radius = bounding_sphere(centres, radii)
    return centre, centre + distance_for(radius) * VIEW_DIRECTION


def camera_commands(target: np.ndarray, position: np.ndarray) -> list[dict]:
    """The meshcat commands that point the camera at ``target`` from ``position`` [m].

    meshcat 0.3.2's orbit controls always turn about the page's origin, so the scene (the
    ``/meshcat`` tree with the grid and axes) is shifted by ``-target`` instead.
    """
    return shift_commands(target) + [offset_command(np.asarray(position) - target)]


def shift_commands(target: np.ndarray) -> list[dict]:
    """The transforms that bring ``target`` [m] to the page's origin."""
    shift = np.eye(4)
    shift[:3, 3] = -np.asarray(target, dtype=float)
    return [set_transform_command(node, shift) for node in SHIFTED]


def offset_command(offset: np.ndarray) -> dict:
    """Put meshcat's camera at ``offset`` [m] from the origin (world axes)."""
    # The camera lives in a y-up frame: world (x, y, z) is (x, z, -y) there.
    return set_property_command(
        "/Cameras/default/rotated/<object>",
        "position",
        [float(offset[0]), float(offset[2]), float(-offset[1])],
    )
