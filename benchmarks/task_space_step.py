"""Time one TaskSpaceTracker step, and its parts, against Pinocchio's bare kinematics, in one run.

Prints medians of:

- bare: ``pin.forwardKinematics`` + ``pin.computeFrameJacobian`` of the end-effector frame of the
  Panda on the diff-drive base (what any Jacobian-based controller pays at least once a step);
- kinematics: ``wmm_pin.kinematics.ee_frame_state`` (the one Pinocchio pass of a step: position,
  rotation, nonholonomic Jacobian);
- QP build: ``TaskSpaceTracker.build_qp`` with the kinematics done (sliding surface, cost and
  bounds written in place);
- solve: ``TaskSpaceTracker.solve`` of that problem (exact when no bound binds, else osqp), and
  how many of the steps osqp solved;
- tracker step: one ``TaskSpaceTracker.command`` (all of the above and the command),

replayed along the states of a real run of the 0.5 m circle at 0.2 m/s, so that the warm starts
are those of a run; and the ratios to the bare call. The five measurements take turns batch by
batch (QP build and solve are differences of medians: kinematics + build against kinematics,
kinematics + build + solve against kinematics + build). Target (issue 18): a step at most 20 times
the bare call.

Usage: ``python benchmarks/task_space_step.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import pinocchio as pin

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM, State
from wmm_pin.ee_paths import circle
from wmm_pin.kinematics import ee_frame_state, ee_position
from wmm_pin.sim import simulate

DT = 0.01


def batch(fn: Callable[[int], object], number: int, setup=None) -> float:
    """The time of one call, averaged over one batch of ``number`` calls [s]."""
    if setup is not None:
        setup()
    start = time.perf_counter()
    for k in range(number):
        fn(k)
    return (time.perf_counter() - start) / number


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="batches per measurement")
    args = parser.parse_args()

    robot = WMM.mount("panda")
    start = robot.ready_state()
    trajectory = circle(ee_position(robot, start), 0.5, heading=-1.5708, speed=0.2)

    # the states and references of a real run, to replay
    log = simulate(
        robot, TaskSpaceTracker(robot, period=DT), trajectory, dt=DT, initial_state=start
    )
    rows = zip(log.x, log.y, log.phi, log.q, strict=True)
    states = [State(x, y, phi, q) for x, y, phi, q in rows]
    references = trajectory.sample(log.t)
    steps = len(states)
    tracker = TaskSpaceTracker(robot, period=DT)

    def reset() -> None:
        tracker.reset(states[0], references[0])

    def step(k: int) -> None:
        tracker.command(k * DT, states[k], references[k])

    def kinematics(k: int) -> None:
        robot._frame_cache = None  # a new state each step, as in a run
        ee_frame_state(robot, states[k])

    def build(k: int) -> None:  # the kinematics (a new state) and the QP build
        tracker.build_qp(k * DT, states[k], references[k])

    osqp_steps = [0]

    def solve(k: int) -> None:  # kinematics, build and solve
        tracker.solve(tracker.build_qp(k * DT, states[k], references[k]))
        osqp_steps[0] += not tracker.solved_exactly

    model, data, frame = robot.model, robot.data, robot.ee_frame_id
    config = robot.configuration(states[steps // 2])

    def bare(_k: int) -> None:
        pin.forwardKinematics(model, data, config)
        pin.computeFrameJacobian(model, data, config, frame, pin.LOCAL_WORLD_ALIGNED)

    # the measurements take turns, batch after batch, so that a change of load on the machine
    # weighs on all of them (the ratios are of medians over the same stretch of time)
    cases = {"bare": (bare, None), "kinematics": (kinematics, None), "build": (build, reset)}
    cases |= {"solve": (solve, reset), "step": (step, reset)}
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeat):
        for name, (fn, setup) in cases.items():
            samples[name].append(batch(fn, steps, setup))
    bare_s, kinematics_s, built_s, solved_s, step_s = (
        statistics.median(samples[name]) for name in cases
    )
    build_s, solve_s = built_s - kinematics_s, solved_s - built_s
    print(f"robot             {robot.name} ({robot.n_arm} arm joints, {robot.n_inputs} inputs)")
    print(f"bare FK+Jacobian  {bare_s * 1e6:8.2f} us   1.0x")
    for label, seconds in (("kinematics", kinematics_s), ("QP build", build_s), ("solve", solve_s)):
        print(f"{label:<17} {seconds * 1e6:8.2f} us  {seconds / bare_s:4.1f}x")
    print(f"  osqp solved {osqp_steps[0] / args.repeat:.0f} of the {steps} steps, the rest exactly")
    print(f"tracker step      {step_s * 1e6:8.2f} us  {step_s / bare_s:4.1f}x  (target <= 20x)")


if __name__ == "__main__":
    main()
