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
are those of a run; and the ratios to the bare call. Target (issue 18): a step at most 20 times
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


def per_call(fn: Callable[[int], object], number: int, repeat: int, setup=None) -> float:
    """Median over ``repeat`` batches of the time of one call [s]."""
    samples = []
    for _ in range(repeat):
        if setup is not None:
            setup()
        start = time.perf_counter()
        for k in range(number):
            fn(k)
        samples.append((time.perf_counter() - start) / number)
    return statistics.median(samples)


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

    bare_s = per_call(bare, steps, args.repeat)
    kinematics_s = per_call(kinematics, steps, args.repeat)
    build_s = per_call(build, steps, args.repeat, setup=reset) - kinematics_s
    solve_s = per_call(solve, steps, args.repeat, setup=reset) - build_s - kinematics_s
    step_s = per_call(step, steps, args.repeat, setup=reset)
    print(f"robot             {robot.name} ({robot.n_arm} arm joints, {robot.n_inputs} inputs)")
    print(f"bare FK+Jacobian  {bare_s * 1e6:8.2f} us   1.0x")
    for label, seconds in (("kinematics", kinematics_s), ("QP build", build_s), ("solve", solve_s)):
        print(f"{label:<17} {seconds * 1e6:8.2f} us  {seconds / bare_s:4.1f}x")
    print(f"  osqp solved {osqp_steps[0] / args.repeat:.0f} of the {steps} steps, the rest exactly")
    print(f"tracker step      {step_s * 1e6:8.2f} us  {step_s / bare_s:4.1f}x  (target <= 20x)")


if __name__ == "__main__":
    main()
