"""Time a TaskSpaceTracker step with 0, 4 and 16 active distance pairs against the step without.

The Panda on the shipped base stands among short posts (0.05 m radius, 0.2 m tall, on a 0.5 m
ring round the base, so only the base's shapes are within the influence distance of them):

- none: the tracker without collision geometry;
- 0 pairs: with geometry and one post far away (the broad phase finds nothing);
- 4 pairs / 16 pairs: 4 or 16 posts round the base, ``max_pairs`` 4 or 16 (the closest pairs
  of the base's shapes and the posts fill the rows);
- floor: a minimal step with those 4 pairs in Python through coal's bindings
  (:class:`FloorAvoidance`): the 4 pairs known in advance (no broad phase, no sorting, no
  record of them), the end effector's pass alone (their shapes are on the base, so their rows
  are closed forms of the base's pose), one ``updateGeometryPlacements`` (every shape, the arm's
  too, which a step knowing its pairs could leave), per pair coal's call
  and its two witness reads, the rows, bounds and repulsion in floats. It gives the same
  commands as "4 pairs" (checked over the replay before the timing): the same job with
  nothing else.

Each case replays the states and references of a real run of a 0.3 m line (0.1 m/s), so the
warm starts are those of a run, in two ways:

- parked base: the base held at the origin while the arm moves as in the run (a robot working
  at a table: the base's pairs with the posts do not change, and their distances are kept);
- moving base: the base moving as it did in the run (0.15 m along x over the 2 s, centred on
  the ring), so every pair in reach is computed again each step.

It prints the median step of each case and its ratio to "none" of the same replay, all in one
run (the cases take turns batch by batch). Target (issue 15): 4 active pairs at most 2 times
the step without geometry. The floor shows how much of a moving base's ratio any Python
implementation must spend: coal's calls and witness reads (Boost.Python) and the geometry's
placement, with no bookkeeping at all.

Usage: ``python benchmarks/collision_step.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import coal
import numpy as np
import pinocchio as pin

from controllers.distance_limit import AvoidanceGains, CollisionAvoidance
from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM
from wmm_pin.ee_paths import line
from wmm_pin.kinematics import ee_frame_state, ee_position
from wmm_pin.scene import Obstacle, Scene
from wmm_pin.sim import simulate
from wmm_pin.state import State

DT = 0.01


def posts(count: int, radius: float = 0.5) -> Scene:
    """``count`` short posts on a ring round the base at the origin (one far away for 0)."""
    if count == 0:
        return Scene((Obstacle("cylinder", (0.05, 0.2), (5.0, 5.0, 0.1)),))
    angles = math.pi / 4 + 2.0 * math.pi * np.arange(count) / count
    return Scene(
        tuple(
            Obstacle("cylinder", (0.05, 0.2), (radius * math.cos(a), radius * math.sin(a), 0.1))
            for a in angles
        )
    )


class FloorAvoidance(CollisionAvoidance):
    """A 4-pair step with nothing but its coal calls, witness reads, rows and bounds.

    Step k (at t = k dt) computes the pairs ``pairs[k]`` (the robot's object, the obstacle),
    given in advance and all on the base: what the real step found (:func:`check_floor`). A
    point p on the base moves as v (cos phi, sin phi, 0) + w e_z x (p - (x, y, 0)), so a
    pair's row over (v, w) is -(n . h, n_y (p_x - x) - n_x (p_y - y)), zero over the arm.
    """

    def __init__(
        self, robot: WMM, scene: Scene, gains: AvoidanceGains, pairs: list[list[tuple[int, int]]]
    ) -> None:
        """The robot's geometry (as the real step's) and each pair's coal function and result."""
        super().__init__(robot, scene, gains)
        model, obstacles = self.model, self.obstacles
        assert obstacles is not None
        request, made = coal.DistanceRequest(), {}
        for own, other in {pair for step in pairs for pair in step}:
            assert model.joint_of[own] == 1, "base shapes only"
            made[own, other] = (
                model.poses[own], obstacles.transforms[other],
                coal.ComputeDistance(model.shapes[own], obstacles.shapes[other]),
                coal.DistanceResult(), request,
            )  # fmt: skip
        self._steps = [[made[pair] for pair in step] for step in pairs]
        self._floor_rows = [np.zeros((len(step), robot.n_inputs)) for step in pairs]

    def place(self, state: State, peers: object = None) -> bool:
        """The end effector's pass (every joint's placement) and the shapes placed from it."""
        robot = self.model.robot
        robot._frame_cache = None  # a pass of its own (another tracker's may be kept for state)
        ee_frame_state(robot, state)
        pin.updateGeometryPlacements(
            robot.model, robot.data, self.model.geometry, self.model.geometry_data
        )
        return True

    def fill(self, t, state, rows, lower, upper, gradient=None, placed=None) -> None:  # type: ignore[no-untyped-def]
        """Each pair's distance, witness point and normal, its row, bound and repulsion."""
        k = round(t / DT)
        x, y, c, s = state.x, state.y, math.cos(state.phi), math.sin(state.phi)
        slope, offset = self._slope, self._offset
        w, a, b = self.gains.repulsion, self._share_slope, self._share_offset
        own, lows, push_v, push_w = self._floor_rows[k], [], 0.0, 0.0
        for j, (pose, obstacle, distance, result, request) in enumerate(self._steps[k]):
            result.clear()
            d = distance(pose, obstacle, request, result)
            px, py, _ = result.getNearestPoint1().tolist()
            nx, ny, _ = result.normal.tolist()
            row_v, row_w = -(nx * c + ny * s), nx * (py - y) - ny * (px - x)
            own[j, 0], own[j, 1] = row_v, row_w
            lows.append(d * slope - offset)
            share = min(max(d * a + b, 0.0), w)
            push_v += row_v * share
            push_w += row_w * share
        m = len(lows)
        rows[:m] = own
        lower[:m] = lows
        if gradient is not None:
            gradient[0] -= push_v
            gradient[1] -= push_w
        self.written_rows, self.changed = own, True


def check_floor(robot: WMM, states: list, refs: list, real: TaskSpaceTracker) -> TaskSpaceTracker:
    """A tracker with :class:`FloorAvoidance` of the pairs ``real`` finds, the commands checked.

    Raises:
        AssertionError: ``real`` did not find 4 pairs at a step, or the floor's commands differ
            from ``real``'s by more than 1e-9.
    """
    avoidance = real.avoidance
    assert avoidance is not None and avoidance.obstacles is not None
    found, pairs = avoidance.contacts, []
    real.reset(states[0], refs[0])
    for k, (state, ref) in enumerate(zip(states, refs, strict=True)):
        real.command(k * DT, state, ref)
        pairs.append(list(zip(found.own.tolist(), found.other.tolist(), strict=True)))
        assert len(pairs[-1]) == 4, f"step {k}: {len(pairs[-1])} pairs"
    scene = avoidance.obstacles.scene
    floor = TaskSpaceTracker(robot, avoidance=FloorAvoidance(robot, scene, avoidance.gains, pairs))
    real.reset(states[0], refs[0])
    floor.reset(states[0], refs[0])
    for k, (state, ref) in enumerate(zip(states, refs, strict=True)):
        u_real, u_floor = real.command(k * DT, state, ref), floor.command(k * DT, state, ref)
        gap = max(abs(u_real.v - u_floor.v), abs(u_real.w - u_floor.w),
                  float(np.max(np.abs(u_real.qdot - u_floor.qdot))))  # fmt: skip
        assert gap < 1e-9, f"step {k}: the floor's command differs by {gap:.2e}"
    return floor


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="batches per measurement")
    args = parser.parse_args()

    robot = WMM.mount("panda")
    start = robot.ready_state()
    path = line(ee_position(robot, start), ee_position(robot, start) + [0.3, 0.0, 0.0], speed=0.1)
    run = simulate(robot, TaskSpaceTracker(robot), path, duration=2.0, dt=DT, initial_state=start)
    refs = path.sample(run.t)
    replays = {
        "parked base": [start.replace(x=0.0, y=0.0, phi=0.0, q=q) for q in run.q],
        "moving base": [
            start.replace(x=x, y=y, phi=phi, q=q)
            for x, y, phi, q in zip(
                run.x - run.x.mean(), run.y - run.y.mean(), run.phi, run.q, strict=True
            )
        ],
    }
    for label, states in replays.items():
        print(f"{label}:")
        time_cases(robot, states, refs, args.repeat, floor=label == "moving base")


def time_cases(robot: WMM, states: list, refs: list, repeat: int, floor: bool) -> None:
    """Print each case's median step over ``repeat`` turns and its ratio to "none"."""
    cases = [("none", None, None)] + [
        (f"{n} pairs", posts(n), AvoidanceGains(max_pairs=n or 8)) for n in (0, 4, 16)
    ]
    trackers = {}
    for name, scene, gains in cases:
        avoidance = None if scene is None else CollisionAvoidance(robot, scene, gains)
        trackers[name] = TaskSpaceTracker(robot, avoidance=avoidance)
    if floor:
        trackers["floor"] = check_floor(robot, states, refs, trackers["4 pairs"])
    samples: dict[str, list[float]] = {name: [] for name in trackers}
    for _ in range(repeat):  # the cases take turns, so a change of load hits them alike
        for name, tracker in trackers.items():
            tracker.reset(states[0], refs[0])
            begin = time.perf_counter()
            for k, (state, ref) in enumerate(zip(states, refs, strict=True)):
                tracker.command(k * DT, state, ref)
            samples[name].append((time.perf_counter() - begin) / len(states))
    base = statistics.median(samples["none"])
    for name, tracker in trackers.items():
        median = statistics.median(samples[name])
        avoidance = tracker.avoidance
        if isinstance(avoidance, FloorAvoidance):
            active = len(avoidance._steps[-1])
        else:
            active = len(avoidance.contacts) if avoidance is not None else 0
        print(
            f"  {name:>8}: {median * 1e6:8.1f} us per step, {median / base:5.2f}x none "
            f"({active} pairs in the QP at the end)"
        )


if __name__ == "__main__":
    main()
