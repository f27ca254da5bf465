"""``wmm demo``: the paper's robot and both scenarios (what ``make demo`` runs)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    parser = sub.add_parser("demo", help="the paper's robot and scenarios, figures in --out")
    parser.add_argument("--out", default="out", help="output folder")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the robot, run Scenarios 1 and 2, write figures, metrics and logs to ``--out``.

    Without matplotlib (the ``viz`` extra) the figures are skipped, with a note; the rest is
    written.
    """
    from wmm_pin.cli._output import write_json
    from wmm_pin.cli._report import PAPER_FIGURES
    from wmm_pin.experiments import experiment_from_dict
    from wmm_pin.experiments.scenario import run_scenario
    from wmm_pin.kinematics import base_pose_for, ee_position
    from wmm_pin.robot import WMM
    from wmm_pin.scenarios import scenario
    from wmm_pin.trajectory import PostureTrajectory
    from wmm_pin.viz.figures import figures_available, write_figures
    from wmm_pin.viz.meshcat_view import export_html

    robot = WMM.paper()
    print(robot.summary())
    print("frames      " + ", ".join(robot.frame_names))
    table1 = scenario("1").start
    ee = ee_position(robot, base_pose_for(robot, table1.ee_xy, table1.phi, table1.q))
    print(f"end effector at the Table 1 start: ({ee[0]:+.6f}, {ee[1]:+.6f}, {ee[2]:.3f}) m")
    out = Path(args.out)
    plots = figures_available()
    if not plots:
        print("figures skipped: they need matplotlib (pip install 'wmm-pin[viz]')")
    for number in ("1", "2"):
        result = run_scenario(experiment_from_dict({"scenario": {"name": number}}))
        trajectory = result.trajectory
        assert isinstance(trajectory, PostureTrajectory)
        folder = out / f"scenario_{number}"
        write_json(result.metrics, str(folder / "metrics.json"))
        if plots:
            write_figures(
                result.robot, result.log, folder, PAPER_FIGURES[number], f"Scenario {number}"
            )
        result.log.save_npz(folder / "log.npz")
        export_html(result.robot, result.log, out / f"scenario_{number}.html")
        start = trajectory.start_state
        m = result.metrics
        print(
            f"scenario {number}: base start ({start.x:+.6f}, {start.y:+.6f}, {start.phi:+.4f}), "
            f"path {trajectory.path_length:.3f} m in {trajectory.duration:.2f} s; "
            f"final EE error {m['final_ee_error_m']:.2e} m, max position error "
            f"{m['max_pos_error_m']:.2e} m, 1 mm at {m['time_to_1mm_s']} s -> {folder}/"
        )
    return 0
