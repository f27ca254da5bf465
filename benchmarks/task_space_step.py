"""Time one TaskSpaceTracker step against Pinocchio's bare kinematics, measured in one run.

Prints medians of:

- bare: ``pin.forwardKinematics`` + ``pin.computeFrameJacobian`` of the end-effector frame of the
  Panda on the diff-drive base (what any Jacobian-based controller pays at least once a step);
- tracker step: one ``TaskSpaceTracker.command`` (sliding surface, QP build, osqp update and
  solve, the command), replayed along the states of a real run of the 0.5 m circle at 0.2 m/s,
  so that the warm starts are those of a run;

and their ratio. Target (issue 4): a step under 60 us, at most 50 times the bare call.

Usage: ``python benchmarks/task_space_step.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import pinocchio as pin

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM, State
from wmm_pin.ee_paths import circle
from wmm_pin.kinematics import ee_position
from wmm_pin.sim import simulate

DT = 0.01


def per_call(fn, number: int, repeat: int, setup=None) -> float:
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

    def reset():
        tracker.reset(states[0], references[0])

    def step(k):
        tracker.command(k * DT, states[k], references[k])

    model, data, frame = robot.model, robot.data, robot.ee_frame_id
    config = robot.configuration(states[steps // 2])

    def bare(_k):
        pin.forwardKinematics(model, data, config)
        pin.computeFrameJacobian(model, data, config, frame, pin.LOCAL_WORLD_ALIGNED)

    bare_s = per_call(bare, steps, args.repeat)
    step_s = per_call(step, steps, args.repeat, setup=reset)
    print(f"robot            {robot.name} ({robot.n_arm} arm joints, {robot.n_inputs} inputs)")
    print(f"bare FK+Jacobian {bare_s * 1e6:8.2f} us")
    print(f"tracker step     {step_s * 1e6:8.2f} us  (QP included, {steps} steps per batch)")
    print(f"ratio            {step_s / bare_s:8.1f} x")


if __name__ == "__main__":
    main()
