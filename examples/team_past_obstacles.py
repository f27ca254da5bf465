"""Three Pandas carry a plate along the S-curve past a pillar and a wall beside the bases' paths.

The scene is ``examples/team_obstacles.toml``: the pillar (a post 0.6 m high) stands in the
right-hand robot's way at the first bend, the wall (as high) runs beside its path near the end;
both are lower than the plate is carried, so only the robots can meet them. With avoidance each
robot's task-space QP (decentralised; ``--centralised``: one QP over every robot) keeps every
shape at least 5 cm off the obstacles and off the other robots, and the object's timing law
slows while a robot is held off its grasp; ``--no-avoidance`` shows the collision they prevent.
Run it:

    python examples/team_past_obstacles.py                # figures into out/team_past_obstacles
    python examples/team_past_obstacles.py --no-avoidance
    python examples/team_past_obstacles.py --no-viz --duration 5
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.team import run_team

SCENE = Path(__file__).resolve().parent / "team_obstacles.toml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-viz", action="store_true", help="do not write figures")
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the path)")
    parser.add_argument("--no-avoidance", action="store_true", help="no distance dampers")
    parser.add_argument("--centralised", action="store_true", help="one QP over all robots")
    parser.add_argument("--out", default="out/team_past_obstacles", help="output folder")
    args = parser.parse_args(argv)

    # 1. The experiment as the tables of a team file: three Pandas, the plate, the S-curve,
    #    and the [collisions] table (the scene file, avoidance on or off).
    tables = {
        "team": {"robots": 3, "arm": "panda"},
        "payload": {"kind": "plate"},
        "path": {"kind": "s-curve"},
        "coordinator": {"mode": "centralised" if args.centralised else "decentralised"},
        "collisions": {"scene": str(SCENE), "avoidance": not args.no_avoidance},
    }
    if args.duration is not None:
        tables["sim"] = {"duration": args.duration}
    experiment = experiment_from_dict(tables, "team")

    # 2. Run it: the team, the coordinator with every robot's distance dampers, the simulation,
    #    then the clearance measured on the true states.
    result = run_team(experiment)
    f = result.metrics
    print(f"avoidance {'off' if args.no_avoidance else 'on'}: {result.log.steps} steps")
    print(
        f"min distance to obstacles {f['min_obstacle_distance_m']:.4f} m, between robots "
        f"{f['min_robot_distance_m']:.4f} m, the plate to obstacles "
        f"{f['min_object_distance_m']:.4f} m; collisions {f['collisions']}"
    )
    print(f"object error max {f['object_max_pos_error_m']:.2e} m, final "
          f"{f['object_final_pos_error_m']:.2e} m; time scale >= {f['min_time_scale']:.3f}; "
          f"internal force max {f['max_internal_force_n']:.1f} N")  # fmt: skip

    # 3. The distance-over-time figure.
    if not args.no_viz:
        from wmm_pin.viz.clearance_figure import write_clearance_figure

        d_s = experiment.get("collisions.safety_distance")
        for path in write_clearance_figure(result.log.meta["clearance"], d_s, args.out, "team"):
            print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
