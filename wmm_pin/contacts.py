"""Pairs of shapes and their distances: one :class:`Contact`, and :class:`Contacts`, many as arrays.

What :func:`wmm_pin.proximity.near_contacts` finds and a velocity damper reads (its distances,
witness points and normals); the block is allocated once and refilled each control step.
"""

from __future__ import annotations

import operator
from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple

import numpy as np


class Contact(NamedTuple):
    """One pair of shapes and their distance.

    Attributes:
        distance: Signed distance [m] (negative when they overlap).
        own: The robot's geometry object.
        peer: -1 for an obstacle, else the other robot (its index in the peers given).
        other: The obstacle's index, or the other robot's geometry object.
        point_own: Witness point on the robot, shape (3,) [m].
        point_other: Witness point on the other shape, shape (3,) [m].
        normal: Unit direction from the robot's shape to the other, shape (3,).
    """

    distance: float
    own: int
    peer: int
    other: int
    point_own: np.ndarray
    point_other: np.ndarray
    normal: np.ndarray


class Contacts:
    """The pairs of one robot, closest first, as arrays (no object per pair).

    A block of ``capacity`` pairs of which the first :attr:`count` are filled; the properties
    are views of the filled part. Indexing gives one pair as a :class:`Contact` (a copy).
    """

    def __init__(self, capacity: int) -> None:
        """Allocate room for ``capacity`` pairs."""
        self.capacity = int(capacity)
        self.count = 0
        #: Whether a pair is with another robot (else every pair is with an obstacle).
        self.robots = False
        self._distances = np.zeros(self.capacity)
        self._index = np.zeros((3, self.capacity), dtype=np.intp)  # own, peer, other
        #: per pair: witness point on the robot, on the other shape, normal
        self._witness = np.zeros((self.capacity, 3, 3))
        self._witness[:, 1] = np.nan  # read for pairs with robots only
        self._others_read = False
        self._lines = np.zeros((self.capacity, 6))
        self._lines_flat = self._lines.reshape(-1)
        self._line_blocks = [self._lines[:k] for k in range(self.capacity + 1)]  # first k lines
        # the last write's numbers (points and normals, distances, indices) till an array is
        # asked for
        self._pending: tuple[Any, ...] | None = None
        #: The distances [m] and the robot's geometry objects of the pairs as written (floats
        #: and ints, what a hot loop reads).
        self.values: Sequence[float] = ()
        self.owners: Sequence[int] = ()
        #: Times the block was written (cleared) so far: a reader can tell a block rewritten
        #: from one left as it was.
        self.writes = 0
        #: (model, coal results of the pairs) of the last write with obstacles only, or None.
        self.source: tuple[object, Sequence[object]] | None = None

    def clear(self) -> None:
        """Empty the block for a new write."""
        self.count = 0
        self.robots = False
        self.writes += 1
        self.source = None
        self._pending = None
        self.values, self.owners = (), ()

    def write(
        self, distances: Sequence[float], owns: Sequence[int], peers: Sequence[int],
        others: Sequence[int], results: Sequence[Any],
    ) -> None:  # fmt: skip
        """Fill the (cleared) block: distances, indices and coal's results, closest first.

        The robot's witness points and the normals are read as floats (into :attr:`lines`;
        the arrays of points and normals only when asked for), the other shapes' points (pairs
        with robots only) as arrays.
        """
        m = self.count = len(distances)
        self.values, self.owners = distances, owns
        self.robots = max(peers) >= 0
        pending: list[list[float]] = []
        lines: list[float] = []
        for result in results:
            point, normal = result.getNearestPoint1().tolist(), result.normal.tolist()
            px, py, pz = point
            nx, ny, nz = normal
            pending.append(point + normal)
            lines += (nx, ny, nz, py * nz - pz * ny, pz * nx - px * nz, px * ny - py * nx)
        self._pending = (pending, distances, owns, peers, others)
        self._lines_flat[: len(lines)] = lines
        if self.robots:  # the other robot's witness point enters its rows
            self._witness[:m, 1] = [r.getNearestPoint2() for r in results]
            self._others_read = True
        elif self._others_read:
            self._witness[:, 1] = np.nan
            self._others_read = False

    def write_obstacles(
        self, model: object, pairs: Sequence[tuple[float, int, Any, int, int]]
    ) -> None:
        """Fill the (cleared) block from pairs with obstacles, as :meth:`write` does.

        Each pair (distance, rank, coal's result, the robot's object, the obstacle), closest
        first, as :func:`wmm_pin.obstacle_pairs.visit_obstacles` gives them; the block is then
        named by ``model`` and the results (:meth:`holds`).
        """
        distances, _, results, owns, others = zip(*pairs)  # noqa: B905 - 5 each (keywords: a slow call)
        self.write(distances, owns, (-1,) * len(distances), others, results)
        self.source = (model, results)

    @property
    def _points(self) -> np.ndarray:
        """The witness block (capacity, 3, 3), after :meth:`_arrays`."""
        self._arrays()
        return self._witness

    def _arrays(self) -> None:
        """The arrays of the last write from its numbers (once, when first read)."""
        pending = self._pending
        if pending is not None:
            witness, distances, owns, peers, others = pending
            m = len(distances)
            self._distances[:m] = distances
            self._index[:, :m] = (owns, peers, others)
            self._witness[:m, ::2] = np.array(witness).reshape(m, 2, 3)
            self._pending = None

    def holds(self, model: object, results: Sequence[object]) -> bool:
        """Whether the block was last written with these pairs' results of ``model`` (in order)."""
        source = self.source
        return (
            source is not None
            and source[0] is model
            and len(source[1]) == len(results)
            and all(map(operator.is_, source[1], results))
        )

    @property
    def distances(self) -> np.ndarray:
        """Signed distances [m], shape (count,)."""
        self._arrays()
        return self._distances[: self.count]

    @property
    def own(self) -> np.ndarray:
        """The robot's geometry object of each pair, shape (count,)."""
        self._arrays()
        return self._index[0, : self.count]

    @property
    def peer(self) -> np.ndarray:
        """-1 for an obstacle, else the other robot's index in the peers, shape (count,)."""
        self._arrays()
        return self._index[1, : self.count]

    @property
    def other(self) -> np.ndarray:
        """The obstacle, or the other robot's geometry object, shape (count,)."""
        self._arrays()
        return self._index[2, : self.count]

    @property
    def lines(self) -> np.ndarray:
        """Each pair's normal line through the robot's witness point, shape (count, 6).

        In Plücker coordinates (n, p x n): its rate under a twist (v, w) at the world origin
        is n^T v + (p x n)^T w, so a damper row is this line times a Jacobian.
        """
        return self._lines[: self.count]

    @property
    def points_own(self) -> np.ndarray:
        """Witness points on the robot, shape (count, 3) [m]."""
        return self._points[: self.count, 0]

    @property
    def points_other(self) -> np.ndarray:
        """Witness points on the other shapes, shape (count, 3) [m].

        Read only when a pair is with another robot (:attr:`robots`), else NaN: no row needs
        a point on a still obstacle.
        """
        return self._points[: self.count, 1]

    @property
    def normals(self) -> np.ndarray:
        """Unit directions from the robot's shape to the other, shape (count, 3)."""
        return self._points[: self.count, 2]

    def __len__(self) -> int:
        """How many pairs."""
        return self.count

    def __getitem__(self, k: int) -> Contact:
        """Pair ``k`` (negative counts from the end) as a :class:`Contact`."""
        if not -self.count <= k < self.count:
            raise IndexError(f"pair {k} of {self.count}")
        k %= self.count
        point_own, point_other, normal = self._points[k].copy()
        own, peer, other = self._index[:, k].tolist()
        return Contact(float(self._distances[k]), own, peer, other, point_own, point_other, normal)

    def __iter__(self) -> Iterator[Contact]:
        """The pairs as :class:`Contact` objects, closest first."""
        return (self[k] for k in range(self.count))
