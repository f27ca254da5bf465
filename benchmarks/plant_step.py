"""The MuJoCo plant's cost against the kinematic plant's, as ratios measured in one run.

Prints medians of:

- one ``step`` of the kinematic plant and of the MuJoCo plant (the paper's robot at 1 ms, and
  the Panda on the mobile base at 10 ms: ten physics steps), and of MuJoCo's bare ``mj_step``
  on the same model, so the plant's own Python overhead shows;
- Scenario 2 on each plant: wall time against simulated time (the times faster than real time),
  and the MuJoCo run against the kinematic one.

The engine runs single-threaded (this project's machines have 2 cores, shared). Usage:
``python benchmarks/plant_step.py [--repeat N]`` (needs the ``physics`` extra).
"""

from __future__ import annotations

import argparse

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


def step_costs(robot: WMM, dt: float, repeat: int) -> tuple[float, float, float]:
    """Median step of the kinematic plant, the MuJoCo plant and bare ``mj_step`` x steps [s]."""
    state = robot.ready_state()
    command = Command(0.2, 0.1, np.full(robot.n_arm, 0.05))
    kinematic, physical = KinematicPlant(robot), MujocoPlant(robot)
    kinematic.reset(state)
    physical.reset(state)
    number = max(200, round(2.0 / dt))
    model, data = physical.world.model, physical.world.data
    steps = round(dt / physical.physics.timestep)
    return (
        per_call(lambda: kinematic.step(command, dt), number, repeat),
        per_call(lambda: physical.step(command, dt), number, repeat),
        per_call(lambda: mujoco.mj_step(model, data, steps), number, repeat),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="batches per measurement")
    args = parser.parse_args()

    print(f"{'plant step':<40}{'kinematic':>12}{'MuJoCo':>12}{'mj_step':>12}{'ratio':>8}")
    for label, robot, dt in (
        ("paper robot, dt = 1 ms", WMM.paper(), 1e-3),
        ("Panda on the mobile base, dt = 10 ms", WMM.mount("panda"), 1e-2),
    ):
        kin, phys, bare = step_costs(robot, dt, args.repeat)
        print(
            f"{label:<40}{kin * 1e6:>9.1f} us{phys * 1e6:>9.1f} us{bare * 1e6:>9.1f} us"
            f"{phys / kin:>7.1f}x"
        )

    robot = WMM.paper()
    scen = SCENARIOS["2"]
    trajectory = PostureTrajectory(robot, scen.start, scen.goal)
    start = displaced_start(trajectory.at(0.0), scen.initial_error)
    plant = MujocoPlant(robot)
    simulated = trajectory.duration + 2.0

    def run(plant=None):
        simulate(robot, SlidingModeTracker(robot), trajectory, plant=plant, initial_state=start)

    kinematic = per_call(run, 1, args.repeat)
    physical = per_call(lambda: run(plant), 1, args.repeat)
    print(f"\nScenario 2 at 1 ms, {simulated:.2f} s simulated:")
    print(
        f"  kinematic plant {kinematic:6.3f} s: {simulated / kinematic:6.1f}x faster than real time"
    )
    print(
        f"  MuJoCo plant    {physical:6.3f} s: {simulated / physical:6.1f}x faster than real time"
    )
    print(
        f"  MuJoCo / kinematic: {physical / kinematic:.2f}x (target: >= 10x faster than real time)"
    )


if __name__ == "__main__":
    main()
