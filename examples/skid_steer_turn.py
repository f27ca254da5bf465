"""How a skid-steer base turns in physics, and the track multiplier that makes up for it.

A differential drive turns at w = r (w_R - w_L) / (2 b). A skid-steer base (the Husky: two
wheels a side, driven alike) must slide its wheels sideways to turn, so on the MuJoCo plant it
turns slower than that. This script commands a turn on the spot, measures the yaw rate MuJoCo
gives, and prints the ratio of the commanded rate to the one reached: the effective track over
the geometric one, what ``--track-multiplier`` (ROS diff_drive_controller's
``wheel_separation_multiplier``) tells the controllers.

Usage: ``python examples/skid_steer_turn.py [--urdf FILE] [--yaw RATE] [--friction MU]``
(needs the ``physics`` extra; the robot by default: Clearpath's Husky with a UR5, from
``tests/fixtures/robots``). ``--no-viz`` and ``--duration S`` are accepted (the example tests
run every example so); the duration is the time measured after a second of spin-up.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from wmm_pin import WMM, Command
from wmm_pin.physics import MujocoPlant, PhysicsOptions

HUSKY = Path(__file__).resolve().parents[1] / "tests/fixtures/robots/husky_ur5/husky_ur5.urdf"
DT = 1e-3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", default=str(HUSKY), help="a skid-steer robot's URDF")
    parser.add_argument("--yaw", type=float, default=0.5, help="commanded yaw rate [rad/s]")
    parser.add_argument("--friction", type=float, default=1.0, help="floor friction")
    parser.add_argument("--duration", type=float, default=1.0, help="time measured [s]")
    parser.add_argument("--no-viz", action="store_true", help="(nothing is drawn anyway)")
    args = parser.parse_args()

    robot = WMM.from_urdf(args.urdf)
    plant = MujocoPlant(robot, PhysicsOptions(friction=args.friction))
    plant.reset(robot.ready_state())
    command = Command(0.0, args.yaw, np.zeros(robot.n_arm))
    for _ in range(round(1.0 / DT)):  # spin up
        plant.step(command, DT)
    before = plant.state
    for _ in range(round(args.duration / DT)):
        plant.step(command, DT)
    reached = (plant.state.phi - before.phi) / args.duration
    drift = float(np.hypot(plant.state.x - before.x, plant.state.y - before.y))
    print(f"{robot.name}: {len(robot.wheels)} wheels, half track {robot.base.half_track:.4f} m")
    print(f"commanded yaw rate {args.yaw:.3f} rad/s on the spot, reached {reached:.3f} rad/s")
    print(f"the base frame's centre drifted {drift:.3f} m in {args.duration:g} s")
    if reached > 0:
        print(f"track multiplier that makes up for the scrub: {args.yaw / reached:.2f}")


if __name__ == "__main__":
    main()
