"""``wmm team``: several WMMs carry one object along a path (see :mod:`multi.experiment`).

From flags, or from a TOML experiment file (``--config``; flags given on the command line win).
"""

from __future__ import annotations

import argparse

from wmm_pin.cli._output import ProgressBar, report_stream, write_json
from wmm_pin.cli._view import add_view_arguments, show


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``team`` subcommand."""
    parser = sub.add_parser("team", help="several WMMs carry one object (coordinated tracking)")
    parser.add_argument("--config", metavar="FILE", help="TOML experiment file")
    parser.add_argument("--robots", type=int, help="number of robots")
    parser.add_argument(
        "--arm", help="arm of every robot, or a comma-separated list (one per robot)"
    )
    parser.add_argument("--payload", help="bar, plate or table")
    parser.add_argument("--path", help="s-curve or line")
    parser.add_argument("--centralised", action="store_true", help="one QP over all robots")
    parser.add_argument("--no-slowing", action="store_true", help="never slow the timing law")
    parser.add_argument("--max-wheel-speed", type=float, help="wheel speed limit [rad/s]")
    parser.add_argument("--stiffness", type=float, help="grasp spring stiffness [N/m]")
    parser.add_argument("--speed", type=float, help="object cruise speed [m/s]")
    parser.add_argument("--initial-error", type=float, help="move each base this far [m]")
    parser.add_argument("--dt", type=float, help="control and simulation step [s]")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON ('-': stdout)")
    parser.add_argument("--plots", metavar="DIR", help="write figures as PNG here (matplotlib)")
    parser.add_argument("--log", metavar="FILE", help="write the team log (.npz)")
    add_view_arguments(parser)
    parser.set_defaults(func=run)


def experiment_from_args(args: argparse.Namespace):
    """The experiment of ``--config`` (or the defaults) with the flags given applied."""
    from multi.experiment import TeamExperiment

    exp = TeamExperiment.from_toml(args.config) if args.config else TeamExperiment()
    if args.robots is not None:
        exp.set("robots", args.robots, "--robots")
    if args.arm is not None:
        arms = [a.strip() for a in args.arm.split(",")]
        exp.set("arm", arms if len(arms) > 1 else arms[0], "--arm")
    for flag, attribute in (
        ("payload", "payload"),
        ("path", "path"),
        ("max_wheel_speed", "max_wheel_speed"),
        ("stiffness", "stiffness"),
        ("speed", "speed"),
        ("initial_error", "initial_error"),
        ("dt", "dt"),
        ("duration", "duration"),
    ):
        value = getattr(args, flag)
        if value is not None:
            exp.set(attribute, value, f"--{flag.replace('_', '-')}")
    if args.centralised:
        exp.set("mode", "centralised")
    if args.no_slowing:
        exp.set("slowing", False)
    return exp


def run(args: argparse.Namespace) -> int:
    """Run the experiment and write what the flags ask for; print a summary."""
    exp = experiment_from_args(args)
    arms = exp.arm if isinstance(exp.arm, str) else "+".join(exp.arm)
    label = f"{exp.robots} x {arms} {exp.payload} {exp.path} ({exp.mode})"
    bar = ProgressBar(label)
    try:
        team, log, figures = exp.run(progress=bar)
    finally:
        bar.close()
    out = report_stream(args.json)
    f = figures
    print(
        f"{label}: {f['steps']} steps; object error max {f['object_max_pos_error_m']:.3g} m, "
        f"final {f['object_final_pos_error_m']:.3g} m, heading "
        f"{f['object_max_heading_error_rad']:.3g} rad; grasp distances "
        f"{f['max_grasp_distance_deviation_m']:.3g} m, internal force "
        f"{f['max_internal_force_n']:.3g} N; time scale >= {f['min_time_scale']:.3f}; "
        f"wheel saturation steps {f['saturation_steps']}; {f['wall_s']:.2f} s",
        file=out,
    )
    if args.json:
        write_json(figures, args.json)
    if args.plots:
        from multi.figures import write_team_figures

        for path in write_team_figures(team, log, args.plots, label):
            print(f"wrote {path}", file=out)
    if args.log:
        print(f"wrote {log.save_npz(args.log)}", file=out)
    show(args, team.robots, log.robots, setup=lambda view: draw_payload(view, team, log), file=out)
    return 0


def draw_payload(view, team, log) -> None:
    """Add the carried object and its grasp frames to a Meshcat view of a team run."""
    import numpy as np

    poses = log.object.pose  # (N+1, 4): x, y, z, psi
    c, s = np.cos(poses[:, 3]), np.sin(poses[:, 3])
    object_to_world = np.zeros((poses.shape[0], 4, 4))
    object_to_world[:, 0, 0], object_to_world[:, 0, 1] = c, -s
    object_to_world[:, 1, 0], object_to_world[:, 1, 1] = s, c
    object_to_world[:, 2, 2] = object_to_world[:, 3, 3] = 1.0
    object_to_world[:, :3, 3] = poses[:, :3]
    size = [max(v, 0.01) for v in team.payload.size]
    view.add_box("payload", size, object_to_world, times=log.t, opacity=0.6)
    grasps = []
    for grasp in team.payload.grasps:
        frame = object_to_world.copy()
        frame[:, :3, 3] = np.einsum("nij,j->ni", object_to_world[:, :3, :3], grasp.position)
        frame[:, :3, 3] += poses[:, :3]
        grasps.append(frame)
    view.add_frames("grasps", np.array(grasps), times=log.t, length=0.08)
