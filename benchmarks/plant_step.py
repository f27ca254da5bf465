"""The MuJoCo plant's cost against the kinematic plant's, as ratios measured in one run.

Prints medians of:

- one ``step`` of the kinematic plant and of the MuJoCo plant (the paper's robot at 1 ms, and
  the Panda on the mobile base at 10 ms: ten physics steps), MuJoCo's own ``mj_step`` inside
  those plant steps (MuJoCo's step timer, the physics steps as the plant takes them), and the
  plant's own Python overhead: the plant step less its ``mj_step``; bare ``mj_step`` calls in a
  tight loop, with nothing between them, are listed too (they run warmer than in a plant);
- Scenario 2 on each plant: wall time against simulated time (the times faster than real time),
  the MuJoCo run against the kinematic one, and how much of the MuJoCo run is ``mj_step``.

The engine runs single-threaded (this project's machines have 2 cores, shared). Usage:
``python benchmarks/plant_step.py [--repeat N]`` (needs the ``physics`` extra).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import mujoco
import numpy as np
from control_step import per_call  # the sibling benchmark's timer (run as a script)

from controllers.sliding_mode import SlidingModeTracker
from wmm_pin import WMM, Command
from wmm_pin.physics import MujocoPlant
from wmm_pin.plant import KinematicPlant
from wmm_pin.scenarios import SCENARIOS, displaced_start
from wmm_pin.sim import simulate
from wmm_pin.trajectory import PostureTrajectory


def step_costs(robot: WMM, dt: float, repeat: int) -> dict[str, float]:
    """Median step of the kinematic and the MuJoCo plant, and MuJoCo's own share [s].

    The MuJoCo plant's batches are timed whole and by MuJoCo's step timer at once, so the
    overhead (the step less its ``mj_step``) is a median over the same batches.
    """
    state = robot.ready_state()
    command = Command(0.2, 0.1, np.full(robot.n_arm, 0.05))
    kinematic, physical = KinematicPlant(robot), MujocoPlant(robot)
    kinematic.reset(state)
    physical.reset(state)
    number = max(200, round(2.0 / dt))
    model, data = physical.world.model, physical.world.data
    steps = round(dt / physical.physics.timestep)
    kinematic_step = per_call(lambda: kinematic.step(command, dt), number, repeat)
    timer = data.timer[mujoco.mjtTimer.mjTIMER_STEP]
    walls, engine = [], []  # per batch: the plant step, and the mj_step inside it [s]
    for _ in range(repeat):
        timer.duration, timer.number = 0.0, 0
        start = time.perf_counter()
        for _ in range(number):
            physical.step(command, dt)
        walls.append((time.perf_counter() - start) / number)
        engine.append(timer.duration / number if timer.number else math.nan)
    return {
        "kinematic": kinematic_step,
        "mujoco": statistics.median(walls),
        "mj_step": statistics.median(engine),
        "overhead": statistics.median(w - e for w, e in zip(walls, engine, strict=True)),
        "bare": per_call(lambda: mujoco.mj_step(model, data, steps), number, repeat),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="batches per measurement")
    args = parser.parse_args()

    columns = ("kinematic", "MuJoCo", "mj_step", "overhead", "bare", "ratio")
    print(f"{'plant step':<38}" + "".join(f"{name:>11}" for name in columns))
    for label, robot, dt in (
        ("paper robot, dt = 1 ms", WMM.paper(), 1e-3),
        ("Panda on the mobile base, dt = 10 ms", WMM.mount("panda"), 1e-2),
    ):
        costs = step_costs(robot, dt, args.repeat)
        times = "".join(
            f"{costs[key] * 1e6:>8.1f} us"
            for key in ("kinematic", "mujoco", "mj_step", "overhead", "bare")
        )
        print(f"{label:<38}{times}{costs['mujoco'] / costs['kinematic']:>10.1f}x")
    print(
        "  (mj_step: MuJoCo's own time inside the plant's steps; overhead: the plant's Python,"
        " the step less its mj_step; bare: mj_step alone in a tight loop)"
    )

    robot = WMM.paper()
    scen = SCENARIOS["2"]
    trajectory = PostureTrajectory(robot, scen.start, scen.goal)
    start = displaced_start(trajectory.at(0.0), scen.initial_error)
    plant = MujocoPlant(robot)
    simulated = trajectory.duration + 2.0

    engine: list[float] = []  # each MuJoCo run's time in mj_step (settling included)

    def run(plant=None):
        simulate(robot, SlidingModeTracker(robot), trajectory, plant=plant, initial_state=start)
        if plant is not None:  # the reset at the run's start zeroed MuJoCo's timers
            engine.append(plant.world.data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration)

    kinematic = per_call(run, 1, args.repeat)
    physical = per_call(lambda: run(plant), 1, args.repeat)
    print(f"\nScenario 2 at 1 ms, {simulated:.2f} s simulated:")
    print(
        f"  kinematic plant {kinematic:6.3f} s: {simulated / kinematic:6.1f}x faster than real time"
    )
    print(
        f"  MuJoCo plant    {physical:6.3f} s: {simulated / physical:6.1f}x faster than real time"
        f" (mj_step {statistics.median(engine):.3f} s of it)"
    )
    print(
        f"  MuJoCo / kinematic: {physical / kinematic:.2f}x (target: >= 10x faster than real time)"
    )


if __name__ == "__main__":
    main()
