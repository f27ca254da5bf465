"""Time one TaskSpaceTracker step against Pinocchio's bare kinematics call, in one run.

The tracker step (QP included) runs for the Panda on the diff-drive base; the bare call is
Pinocchio's forward kinematics + frame Jacobian of the same model (one computeFrameJacobian).

    python benchmarks/task_space_step.py [--repeats N]

Prints the two medians [us] and their ratio. Target (issue 4): a step under 60 us.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM
from wmm_pin.ee_paths import circle
from wmm_pin.kinematics import ee_position, integrate


def median_us(samples: list[float]) -> float:
    return float(np.median(samples) * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3000)
    args = parser.parse_args()

    robot = WMM.mount("panda")
    state = robot.ready_state()
    trajectory = circle(ee_position(robot, state), 0.5, speed=0.2)
    dt = 0.01
    references = trajectory.sample(np.arange(args.repeats) * dt)
    tracker = TaskSpaceTracker(robot, period=dt)
    tracker.reset(state, references[0])

    # 1. the tracker: one command() per step along the circle (the plant step is not timed)
    step = []
    for k, ref in enumerate(references):
        tick = time.perf_counter()
        command = tracker.command(k * dt, state, ref)
        step.append(time.perf_counter() - tick)
        state = integrate(robot, state, command, dt)

    # 2. bare Pinocchio: forward kinematics + frame Jacobian (one call) on the same model
    model, data = robot.model, robot.data
    config = robot.configuration(state)
    frame = robot.ee_frame_id
    bare = []
    for _ in range(args.repeats):
        tick = time.perf_counter()
        pin.computeFrameJacobian(model, data, config, frame, pin.LOCAL_WORLD_ALIGNED)
        bare.append(time.perf_counter() - tick)

    step_us, bare_us = median_us(step), median_us(bare)
    print(f"robot            {robot.name} ({robot.n_arm} arm joints, {robot.n_inputs} inputs)")
    print(f"tracker step     {step_us:8.1f} us  (median of {len(step)}, QP included)")
    print(f"bare FK+Jacobian {bare_us:8.1f} us  (median of {len(bare)})")
    print(f"ratio            {step_us / bare_us:8.1f} x")


if __name__ == "__main__":
    main()
