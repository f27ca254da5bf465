"""Time a TaskSpaceTracker step with 0, 4 and 16 active distance pairs against the step without.

The Panda on the shipped base stands among short posts (0.05 m radius, 0.2 m tall, on a 0.5 m
ring round the base, so only the base's shapes are within the influence distance of them):

- none: the tracker without collision geometry;
- 0 pairs: with geometry and one post far away (the broad phase finds nothing);
- 4 pairs / 16 pairs: 4 or 16 posts round the base, ``max_pairs`` 4 or 16 (the closest pairs
  of the base's shapes and the posts fill the rows).

Each case replays the states and references of a real run of a 0.3 m line (0.1 m/s), so the
warm starts are those of a run, in two ways:

- parked base: the base held at the origin while the arm moves as in the run (a robot working
  at a table: the base's pairs with the posts do not change, and their distances are kept);
- moving base: the base moving as it did in the run (0.15 m along x over the 2 s, centred on
  the ring), so every pair in reach is computed again each step.

It prints the median step of each case and its ratio to "none" of the same replay, all in one
run (the cases take turns batch by batch). Target (issue 15): 4 active pairs at most 2 times
the step without geometry.

Usage: ``python benchmarks/collision_step.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from controllers.distance_limit import AvoidanceGains, CollisionAvoidance
from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM
from wmm_pin.ee_paths import line
from wmm_pin.kinematics import ee_position
from wmm_pin.scene import Obstacle, Scene
from wmm_pin.sim import simulate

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
        time_cases(robot, states, refs, args.repeat)


def time_cases(robot: WMM, states: list, refs: list, repeat: int) -> None:
    """Print each case's median step over ``repeat`` turns and its ratio to "none"."""
    cases = [("none", None, None)] + [
        (f"{n} pairs", posts(n), AvoidanceGains(max_pairs=n or 8)) for n in (0, 4, 16)
    ]
    trackers = {}
    for name, scene, gains in cases:
        avoidance = None if scene is None else CollisionAvoidance(robot, scene, gains)
        trackers[name] = TaskSpaceTracker(robot, avoidance=avoidance)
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
        active = len(tracker.avoidance.contacts) if tracker.avoidance is not None else 0
        print(
            f"  {name:>8}: {median * 1e6:8.1f} us per step, {median / base:5.2f}x none "
            f"({active} pairs in the QP at the end)"
        )


if __name__ == "__main__":
    main()
