"""Our task-space step against a peer's: pink's ``solve_ik`` (quadprog) on a fixed-base Panda.

Both solve one differential-IK QP per step for the same end-effector motion (the 0.5 m circle at
0.2 m/s that ``wmm track --arm panda --path circle`` runs, at 100 Hz): pink with a frame task on
the Panda's hand (position only, as our tracker) and a posture task, over the 7 arm joints (its
configuration and velocity limits on); ours with the whole robot, base and arm (9 inputs, joint,
joint-velocity and wheel limits). Pink's problem is smaller (no base, no wheels), which favours
it. The two are timed alternately, batch after batch in one run, so a load on the machine weighs
on both; the figure is the ratio of the medians.

Needs the benchmark extra: ``pip install 'wmm-pin[bench]'`` (pin-pink, quadprog).
Usage: ``python benchmarks/peers.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

from controllers.task_space import TaskSpaceTracker
from wmm_pin import WMM, State
from wmm_pin.ee_paths import circle
from wmm_pin.kinematics import ee_position
from wmm_pin.sim import simulate

DT = 0.01


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=9, help="alternating batches")
    args = parser.parse_args()
    try:
        import pink
        from pink.tasks import FrameTask, PostureTask
    except ImportError:
        raise SystemExit("needs the bench extra: pip install 'wmm-pin[bench]'") from None

    # ours: the Panda on the base, replaying the states and references of a real run
    robot = WMM.mount("panda")
    start = robot.ready_state()
    trajectory = circle(ee_position(robot, start), 0.5, heading=-1.5708, speed=0.2)
    log = simulate(
        robot, TaskSpaceTracker(robot, period=DT), trajectory, dt=DT, initial_state=start
    )
    states = [State(x, y, p, q) for x, y, p, q in zip(log.x, log.y, log.phi, log.q, strict=True)]
    references = trajectory.sample(log.t)
    tracker = TaskSpaceTracker(robot, period=DT)

    def ours() -> None:
        tracker.reset(states[0], references[0])
        for k, (state, reference) in enumerate(zip(states, references, strict=True)):
            tracker.command(k * DT, state, reference)

    # pink: example-robot-data's fixed-base Panda following the same points, relative to its base
    import example_robot_data

    panda = example_robot_data.load("panda")
    model = panda.model
    data = model.createData()
    q0 = np.array([*start.q, 0.0, 0.0])[: model.nq]
    frame = FrameTask("panda_hand_tcp", position_cost=1.0, orientation_cost=0.0)
    posture = PostureTask(cost=1e-2)
    offset = ee_position(robot, start) - _hand(model, data, q0)
    targets = [r.position - offset for r in references]

    def theirs() -> None:
        configuration = pink.Configuration(model, data, q0)
        posture.set_target(q0)
        for target in targets:
            frame.set_target(pin.SE3(np.eye(3), target))
            velocity = pink.solve_ik(configuration, [frame, posture], DT, solver="quadprog")
            configuration.integrate_inplace(velocity, DT)

    steps = len(states)
    ours_s, theirs_s = [], []
    for _ in range(args.repeat):
        for batch, samples in ((ours, ours_s), (theirs, theirs_s)):
            tick = time.perf_counter()
            batch()
            samples.append((time.perf_counter() - tick) / steps)
    ours_us, theirs_us = statistics.median(ours_s) * 1e6, statistics.median(theirs_s) * 1e6
    print(f"steps per batch                  {steps} (alternating, {args.repeat} batches each)")
    print(f"ours: TaskSpaceTracker.command   {ours_us:8.1f} us  (Panda on the base, 9 inputs)")
    print(f"pink: solve_ik, quadprog         {theirs_us:8.1f} us  (fixed-base Panda, 7 joints)")
    print(f"ratio ours / pink                {ours_us / theirs_us:8.2f}   (target <= 0.5)")


def _hand(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("panda_hand_tcp")].translation.copy()


if __name__ == "__main__":
    main()
