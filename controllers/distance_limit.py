r"""Collision avoidance as velocity-damper rows of a QP: one robot against a scene and others.

For a pair at signed distance d, witness points p_a on the robot and p_b on the other shape,
and unit normal n from a to b, the distance changes as d' = n^T (J_b u_b - J_a u_a); the
damper (Faverjon and Tournassoud) keeps d above the safety distance d_s once it is inside the
influence distance d_i:

.. math::

    n^T (J_b u_b - J_a u_a) \ge -\xi \, \frac{d - d_s}{d_i - d_s} \qquad (d < d_i),

so d approaches d_s no faster than exponentially, at rate xi / (d_i - d_s). The rows use the
nonholonomic Jacobian (columns v, w, qdot_arm): a base steers around an obstacle, never
sideways. A static obstacle (or another robot taken as still) has u_b = 0.

The rows are a fixed block of :attr:`AvoidanceGains.max_pairs` rows of the QP: the closest
pairs within d_i fill the first rows, the rest are zero with infinite bounds. The Jacobian rows
of all pairs are computed at once from the joint Jacobians of one ``pin.computeJointJacobians``
pass (:meth:`wmm_pin.collision_model.CollisionModel.update`): with the world-frame joint
Jacobians (J_v, J_w) at the world origin, a point p on joint j moves as
(J_v - [p]_x J_w) restricted to j's supporting joints, so n^T J_p = (n^T J_v + (p x n)^T J_w)
on those columns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from wmm_pin.collision_model import CollisionModel
from wmm_pin.errors import CollisionError, InvalidParameter
from wmm_pin.proximity import Contact, Contacts, Obstacles, near_contacts
from wmm_pin.robot import WMM
from wmm_pin.scene import Scene
from wmm_pin.state import State

#: What osqp treats as infinite (the same as controllers.qp).
INFINITY = 1e30


@dataclass(frozen=True)
class AvoidanceGains:
    """Parameters of the distance dampers.

    Attributes:
        safety_distance: d_s, the distance kept [m].
        influence_distance: d_i, the distance below which a pair enters the QP [m].
        damping: xi, the approach speed allowed at d_i [m/s].
        max_pairs: Rows reserved in the QP per robot (the closest pairs fill them).
        repulsion: w_r, weight of the cost term that rewards moving a close pair apart; 0 for
            the dampers alone.
    """

    safety_distance: float = 0.05
    influence_distance: float = 0.3
    damping: float = 0.5
    max_pairs: int = 8
    repulsion: float = 0.05

    def __post_init__(self) -> None:
        """Validate: 0 <= d_s < d_i finite, xi > 0, at least one pair."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidParameter(f.name, "must be a number")
            if not math.isfinite(value):
                raise InvalidParameter(f.name, "must be finite")
        if self.safety_distance < 0.0:
            raise InvalidParameter("safety_distance", "must not be negative")
        if not self.influence_distance > self.safety_distance:
            raise InvalidParameter("influence_distance", "must exceed safety_distance")
        if self.repulsion < 0.0:
            raise InvalidParameter("repulsion", "must not be negative")
        if not self.damping > 0.0:
            raise InvalidParameter("damping", "must be positive")
        if not (float(self.max_pairs).is_integer() and 1 <= self.max_pairs <= 256):
            raise InvalidParameter("max_pairs", "must be a whole number in [1, 256]")
        object.__setattr__(self, "max_pairs", int(self.max_pairs))

    def lower(self, distance: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The damper's lower bound on d' for each distance [m/s] (into ``out`` if given)."""
        d_s, d_i = self.safety_distance, self.influence_distance
        slope = -self.damping / (d_i - d_s)
        bound = np.multiply(distance, slope, out=out)
        bound -= slope * d_s
        return bound


def support_columns(robot: WMM) -> np.ndarray:
    """Which nonholonomic columns move each joint, shape (njoints, n_inputs), floats 0/1."""
    model = robot.model
    mask = np.zeros((model.njoints, model.nv))
    for joint in range(1, model.njoints):
        for s in model.supports[joint]:
            if s > 0:
                mask[joint, model.idx_vs[s] : model.idx_vs[s] + model.nvs[s]] = 1.0
    return mask.take(robot.nonholonomic_columns, axis=1)


#: The Levi-Civita symbol, eps[i, j, k]: (p x n)_i = eps[i, j, k] p_j n_k.
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[0, 1, 2] = _LEVI_CIVITA[1, 2, 0] = _LEVI_CIVITA[2, 0, 1] = 1.0
_LEVI_CIVITA[0, 2, 1] = _LEVI_CIVITA[2, 1, 0] = _LEVI_CIVITA[1, 0, 2] = -1.0
#: ``_POINT_MAP @ J`` stacks, per column c of J (twist (v_c, w_c) at the world origin), the
#: 3 x 4 matrix [[w_c]_x | v_c] row by row, so that the outer product n (p, 1)^T (12 entries)
#: times it is n^T (v_c + w_c x p) = n^T v_c + (p x n)^T w_c: entry (4 i + j, 3 + l) is
#: ([w]_x)_ij's coefficient -eps[i, j, l], entry (4 i + 3, i) is 1.
_POINT_MAP = np.zeros((12, 6))
_POINT_MAP.reshape(3, 4, 6)[:, :3, 3:] = 0.0 - _LEVI_CIVITA
_POINT_MAP.reshape(3, 4, 6)[:, 3, :3] = np.eye(3)


def _jacobian_map(robot: WMM) -> np.ndarray:
    """``_POINT_MAP`` times the joint Jacobians' nonholonomic columns, shape (12, n_inputs)."""
    return np.matmul(_POINT_MAP, robot.data.J.take(robot.nonholonomic_columns, axis=1))


def point_rows(
    model: CollisionModel, masks: np.ndarray, objects: np.ndarray, points: np.ndarray,
    normals: np.ndarray, out: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """n_k^T J(p_k) for points p_k on objects k of ``model`` (placed), shape (m, n_inputs).

    One product for every pair: each pair's outer product n_k (p_k, 1)^T, 12 entries, times
    the world-frame joint Jacobians at the origin (their nonholonomic columns) mapped by
    ``_POINT_MAP`` (the cross product p_k x n_k folded into the Jacobian), each row then
    multiplied by its object's joint's mask.

    Args:
        model: The robot's geometry, placed at the state of interest.
        masks: :func:`support_columns` of its robot (negated, -masks: the rows negated, the
            rate of the distance to a still shape).
        objects: Geometry object of each point, shape (m,).
        points: World points, shape (m, 3) [m].
        normals: World directions, shape (m, 3).
        out: Where to write the rows, shape (m, n_inputs) (a new array when ``None``).
    """
    m = points.shape[0]
    homogeneous = np.ones((m, 4))
    homogeneous[:, :3] = points
    terms = np.multiply(normals[:, :, None], homogeneous[:, None, :])
    rows = np.matmul(terms.reshape(m, 12), _jacobian_map(model.robot), out=out)
    rows *= masks.take(model.joints.take(objects), axis=0)
    return rows


class CollisionAvoidance:
    """The distance-damper rows of one robot: its geometry, the scene, the other robots.

    Attributes:
        model: The robot's geometry.
        obstacles: The scene's obstacles (``None``: none).
        gains: The dampers' parameters.
        enabled: Whether the rows enter the QP (the distances are measured either way).
        peers: Other robots' geometry, taken as still (set by a coordinator).
        contacts: The pairs of the last :meth:`fill`, closest first.
    """

    def __init__(
        self,
        robot: WMM,
        scene: Scene | None = None,
        gains: AvoidanceGains | None = None,
        *,
        enabled: bool = True,
        model: CollisionModel | None = None,
    ) -> None:
        """Build the robot's geometry (or take ``model``) and the scene's shapes."""
        self.model = model if model is not None else CollisionModel(robot)
        self.obstacles = Obstacles(scene) if scene is not None and len(scene) else None
        self.gains = gains or AvoidanceGains()
        self.enabled = bool(enabled)
        self.peers: Sequence[CollisionModel] = ()
        #: The pairs of the last :meth:`fill` (or :meth:`contacts_at`), closest first; a block
        #: written in place, so it holds the last step's pairs only.
        self.contacts = Contacts(self.gains.max_pairs)
        self.masks = support_columns(robot)
        #: -masks: the robot's own rows enter the distance's rate with a minus sign.
        self.negated_masks = -self.masks
        # per object: its joint's row of -masks; room for the rows (C-ordered) and its first k
        # rows for each k, the last pairs' masks, the joint Jacobians' view of the robot's data
        self._object_masks = self.negated_masks.take(self.model.joints, axis=0)
        self._rows = np.empty((self.gains.max_pairs, robot.n_inputs))
        self._row_blocks = [self._rows[:k] for k in range(self.gains.max_pairs + 1)]
        self._owners: Sequence[int] = ()
        self._data, self._jacobians = None, robot.data.J
        self._masks = self._object_masks[:0]
        self._columns = robot.nonholonomic_columns
        # AvoidanceGains.lower and repulsion's shares as d * slope + offset, in floats
        g = self.gains
        span = g.influence_distance - g.safety_distance
        self._slope = -g.damping / span
        self._offset = self._slope * g.safety_distance
        self._share_slope = -g.repulsion / span
        self._share_offset = g.repulsion * g.influence_distance / span
        #: Whether the last :meth:`fill` changed the rows (a solver's matrix needs updating).
        self.changed = True
        #: Rows the last fill wrote (more than the block at first: the first fill sets it all).
        self._filled = self.gains.max_pairs + 1
        # the contacts' write and the row block the last fill read, and its repulsion term
        self._written = -1
        self._block: np.ndarray | None = None
        self._push: np.ndarray | None = None
        #: The rows the last :meth:`fill` left in its block, a C-ordered copy (``None``: none),
        #: valid till the next fill.
        self.written_rows: np.ndarray | None = None

    @property
    def rows(self) -> int:
        """Rows this limit adds to a QP (0 when disabled)."""
        return self.gains.max_pairs if self.enabled else 0

    def place(self, state: State, peers: Sequence[CollisionModel] | None = None) -> bool:
        """Place the robot's geometry at ``state`` unless nothing is within reach; whether placed.

        Nothing is placed when the robot's envelope (:meth:`CollisionModel.envelope`) is
        farther than d_i from every obstacle's and every peer's (a gate only: no pair of
        such a robot is within d_i, so it is not looked at while the last call found pairs).
        A tracker places the robot before it asks for the end effector's kinematics, which
        the placement's pass then gives (one Pinocchio pass a step).
        """
        group = self.peers if peers is None else peers
        if not self.contacts.count and not self.model.near(
            state, self.obstacles, group, self.gains.influence_distance
        ):
            return False
        self.model.update(state)
        return True

    def contacts_at(
        self, state: State, peers: Sequence[CollisionModel] | None = None,
        placed: bool | None = None,
    ) -> Contacts:  # fmt: skip
        """The closest pairs within d_i at ``state`` (peers placed already), in :attr:`contacts`.

        The robot is placed first (:meth:`place`: not when nothing is within reach), unless
        ``placed`` is what a :meth:`place` of this state just returned.
        """
        g, found = self.gains, self.contacts
        if not (self.place(state, peers) if placed is None else placed):
            found.clear()
            return found
        group = self.peers if peers is None else peers
        return near_contacts(
            self.model, self.obstacles, group, g.influence_distance, g.max_pairs, out=found
        )

    def fill(
        self,
        t: float,
        state: State,
        rows: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        gradient: np.ndarray | None = None,
        placed: bool | None = None,
    ) -> None:
        r"""Write the damper rows of ``state`` into a QP's row block (views), in place.

        With a ``gradient`` (the QP's q over this robot's inputs), the repulsion term
        :math:`-w_r \sum_k s_k \dot d_k`, :math:`s_k = (d_i - d_k) / (d_i - d_s)` clipped to
        [0, 1], is added to it: the dampers only stop an approach, and a nonholonomic base
        blocked head-on has no reason to turn away; this term gives it one before it is
        blocked (the gradient of a repulsive potential, in the inputs); only obstacles repel.

        Args:
            t: Time, for the error [s].
            state: The robot's state.
            rows: The block of A, shape (max_pairs, n_inputs).
            lower: Its lower bounds, shape (max_pairs,).
            upper: Its upper bounds, shape (max_pairs,).
            gradient: The cost gradient to add the repulsion to, shape (n_inputs,).
            placed: What :meth:`place` of ``state`` just returned (``None``: placed here).

        Raises:
            CollisionError: A pair already overlaps (negative distance).
        """
        contacts = self.contacts_at(state, placed=placed)
        m = contacts.count
        if m and contacts.writes == self._written and rows is self._block:
            # the block as the last fill read it (the same pairs of shapes, which have not
            # moved, so the same Jacobian columns): its rows and bounds are in place already
            self.changed = False
            if gradient is not None and self._push is not None:
                gradient -= self._push
            return
        self._written, self._push, self.written_rows = -1, None, None
        filled, self._filled = self._filled, m
        self.changed = bool(m or filled)
        if not self.changed:
            return  # the rows are zero and unbounded already
        if filled > m:  # rows the last fill wrote and this one does not
            rows[m:filled] = 0.0
            lower[m:filled] = -INFINITY
            if filled > self.gains.max_pairs:  # the first fill: the whole block
                upper[:] = INFINITY
        if not m:
            return
        distances = contacts.values  # floats: the bounds below in floats
        if distances[0] < 0.0:  # closest first
            self.check(t, contacts)
        # d' = n^T (J_b u_b - J_a u_a): the robot's own rate enters with a minus sign
        own = self.written_rows = self._own_rows(contacts)
        rows[:m] = own
        lower[:m], shares = self._floats(distances)
        if gradient is not None and self.gains.repulsion > 0.0:
            if contacts.robots:
                shares = self.repulsion(contacts, contacts.distances).tolist()
            self._push = own.T.dot(shares)
            gradient -= self._push
        self._written, self._block = contacts.writes, rows

    def _floats(self, distances: Sequence[float]) -> tuple[list[float], list[float]]:
        """The pairs' damper bounds and repulsion shares (with obstacles), in floats."""
        slope, offset = self._slope, self._offset
        w, a, b = self.gains.repulsion, self._share_slope, self._share_offset
        lows, shares = [], []  # floats
        for d in distances:
            lows.append(d * slope - offset)
            s = d * a + b
            shares.append(w if s > w else (0.0 if s < 0.0 else s))  # max(min(s, w), 0.0)
        return lows, shares

    def _own_rows(self, contacts: Contacts) -> np.ndarray:
        """The pairs' rows of the robot's own inputs, shape (count, n_inputs), negated.

        Each pair's normal line (:attr:`Contacts.lines`, Plücker coordinates (n, p x n))
        times the world-frame joint Jacobians at the origin (their nonholonomic columns),
        n^T J_v + (p x n)^T J_w, as :func:`point_rows`, one product for every pair; each row
        then multiplied by its object's joint's mask, negated. Into the limit's own block.
        """
        m = contacts.count
        data = self.model.robot.data
        if data is not self._data:  # data.J is a view of Pinocchio's own (updated in place)
            self._data, self._jacobians = data, data.J
        joints = self._jacobians.take(self._columns, axis=1)
        rows = contacts._line_blocks[m].dot(joints, out=self._row_blocks[m])
        if contacts.owners != self._owners:  # each row's mask, taken again when they change
            self._owners = contacts.owners
            self._masks = self._object_masks.take(self._owners, axis=0)
        rows *= self._masks
        return rows

    def repulsion(
        self, contacts: Contacts | Sequence[Contact], distances: np.ndarray
    ) -> np.ndarray:
        """w_r s_k of each pair, s_k = (d_i - d_k) / (d_i - d_s) clipped to [0, 1].

        Only obstacles repel: between robots of a team the formation sets the distances, and a
        push apart would pull at the grasps (the dampers alone keep robots apart).

        Args:
            contacts: The pairs.
            distances: Their distances, shape (m,) [m].
        """
        g = self.gains
        span = g.influence_distance - g.safety_distance
        share = np.multiply(distances, -g.repulsion / span)
        share += g.repulsion * g.influence_distance / span
        np.minimum(share, g.repulsion, out=share)
        np.maximum(share, 0.0, out=share)
        if isinstance(contacts, Contacts):
            if contacts.robots:
                share[contacts.peer >= 0] = 0.0
        else:
            share[np.fromiter((c.peer >= 0 for c in contacts), bool, len(contacts))] = 0.0
        return share

    def clearance_use(self) -> float:
        """(d_i - d) / (d_i - d_s) of the closest pair of the last :meth:`fill`, in [0, 1]."""
        if not self.contacts.count:
            return 0.0
        g = self.gains
        use = (g.influence_distance - float(self.contacts.distances[0])) / (
            g.influence_distance - g.safety_distance
        )
        return min(1.0, max(0.0, use))

    def check(
        self, t: float, contacts: Contacts, peers: Sequence[CollisionModel] | None = None
    ) -> None:
        """Raise :class:`CollisionError` for the first overlapping pair of ``contacts``.

        ``peers``: the robots the pairs' ``peer`` indices refer to (:attr:`peers` if ``None``).
        """
        if contacts.count and contacts.distances[0] < 0.0:  # closest first
            c = contacts[0]
            raise CollisionError(self.pair_name(c, peers), t, c.distance)

    def pair_name(self, contact: Contact, peers: Sequence[CollisionModel] | None = None) -> str:
        """``robot/link object - obstacle or robot/object`` for messages (peers as in check)."""
        own = f"{self.model.robot.name}/{self.model.names[contact.own]}"
        if contact.peer < 0:
            assert self.obstacles is not None
            return f"{own} - {self.obstacles.scene.obstacles[contact.other].label}"
        peer = (self.peers if peers is None else peers)[contact.peer]
        return f"{own} - {peer.robot.name}/{peer.names[contact.other]}"
