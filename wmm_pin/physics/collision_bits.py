"""The collision bits of a MuJoCo world: who touches whom.

A pair of geoms touches when one's ``contype`` meets the other's ``conaffinity``. Robot shapes
(wheels, casters, a chassis) touch the floor and the obstacles; arm shapes
(:mod:`wmm_pin.physics.arm_shapes`) the obstacles; in a world of several robots robot i's also
take bit 2^(5 + i) and the other robots' in their affinity (from 27 robots on, all share
:data:`OTHER_ROBOTS`, each robot's own pairs excluded); the carried object touches the obstacles
only:

========  ===================  =================================
geom      contype              conaffinity
========  ===================  =================================
floor     1                    2
robot i   2 (+ 2^(5 + i))      1 (+ the other robots' bits)
arm i     4 (+ 2^(5 + i))      0 (+ the other robots' bits)
obstacle  1                    2 | 4 | 16
object    16                   0
========  ===================  =================================
"""

from __future__ import annotations

import itertools

import mujoco

#: The robot shapes' bit and affinity (the floor's bit), and the arm shapes' bit.
ROBOT_CONTYPE, ROBOT_CONAFFINITY, ARM_CONTYPE = 2, 1, 4
#: The bit robots share beyond :data:`ROBOT_BITS`, and the carried object's.
OTHER_ROBOTS, OBJECT_CONTYPE = 8, 16
#: Robot i's own bit is 2^(FIRST_ROBOT_BIT + i), for up to ROBOT_BITS robots (bits 5 to 30).
FIRST_ROBOT_BIT, ROBOT_BITS = 5, 26
#: An obstacle's affinity: the robots' shapes, the arms' and the object.
OBSTACLE_CONAFFINITY = ROBOT_CONTYPE | ARM_CONTYPE | OBJECT_CONTYPE


def touch_other_robots(spec: mujoco.MjSpec, index: int, count: int) -> None:
    """Make robot ``index`` of ``count`` touch the others, never itself.

    Up to :data:`ROBOT_BITS` robots, each has a collision bit of its own, which the others'
    shapes have in their affinity and its own do not; with more, they share
    :data:`OTHER_ROBOTS` and every pair of one robot's bodies is excluded (MuJoCo leaves out a
    parent and its child only: an arm's hull over its chassis would touch).
    """
    if count <= ROBOT_BITS:
        own = 1 << (FIRST_ROBOT_BIT + index)
        others = sum(1 << (FIRST_ROBOT_BIT + j) for j in range(count) if j != index)
    else:
        own = others = OTHER_ROBOTS
    for geom in spec.geoms:
        if geom.contype & (ROBOT_CONTYPE | ARM_CONTYPE):
            geom.contype |= own
            geom.conaffinity |= others
    if own == others:
        names = [body.name for body in spec.bodies if body.name != "world"]
        for first, second in itertools.combinations(names, 2):
            exclude = spec.add_exclude()
            exclude.bodyname1, exclude.bodyname2 = first, second
