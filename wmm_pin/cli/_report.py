"""Running an experiment from the command line: the progress bar, the summary, the outputs.

Every run command (``wmm scenario``, ``track``, ``team``, ``run``) builds an
:class:`~wmm_pin.experiments.Experiment` from its flags or file and hands it to :func:`execute`,
which runs it and writes what ``--json``, ``--plots``, ``--log``, ``--view`` and ``--html``
ask for.
"""

from __future__ import annotations

import argparse
import os
from math import isfinite
from pathlib import Path

from wmm_pin.cli._output import (
    STDOUT_NAMES,
    ProgressBar,
    check_distinct,
    check_output,
    report_stream,
    write_failed,
    write_json,
)
from wmm_pin.cli._view import add_view_arguments, check_view_arguments, show
from wmm_pin.errors import InvalidParameter, SimulationError

#: The paper's figure numbers of each scenario's path, velocity and error figures.
PAPER_FIGURES = {"1": (6, 7, 8), "2": (9, 10, 11)}


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """``--json``, ``--plots``, ``--log`` and the viewing options: what a run writes."""
    parser.add_argument("--json", metavar="FILE", help="write the metrics as JSON ('-' for stdout)")
    parser.add_argument("--plots", metavar="DIR", help="write the figures as PNG here")
    parser.add_argument("--log", metavar="FILE", help="write the full log (.npz, or .csv)")
    add_view_arguments(parser)


def label_of(exp, source: str | None = None) -> str:
    """Words that name the run in its summary and figure titles."""
    from wmm_pin.experiments.scenario import scenario_label

    if exp.kind == "team":
        arm = exp.get("team.arm")
        arms = arm if isinstance(arm, str) else "+".join(arm)
        if exp.given("robot.urdf"):
            arms = Path(exp.get("robot.urdf")).stem
        return (
            f"{exp.get('team.robots')} x {arms} {exp.get('payload.kind')} "
            f"{exp.get('path.kind')} ({exp.get('coordinator.mode')})"
        )
    if exp.kind == "track":
        robot = exp.get("robot.arm") if not exp.given("robot.urdf") else None
        robot = robot or (Path(exp.get("robot.urdf")).stem if exp.given("robot.urdf") else "panda")
        return f"{robot} {Path(exp.get('path.kind')).name}"
    name = scenario_label(exp)
    if name is not None:
        return f"Scenario {name}"
    return Path(source).stem if source else "postures"


def execute(exp, args: argparse.Namespace, label: str) -> int:
    """Run ``exp``, print its summary and write what the flags ask for."""
    from wmm_pin.experiments import TeamResult, run_experiment
    from wmm_pin.experiments.collisions import scene_of

    check_outputs(args)
    check_distinct(run_outputs(args), input_files(exp, args))
    bar = ProgressBar(label)
    try:
        result = run_experiment(exp, progress=bar)
    finally:
        bar.close()
    check_finite(result)
    out = report_stream(args.json)
    print(SUMMARIES[exp.kind](label, result.metrics), file=out)
    if args.json:
        write_json(result.metrics, args.json)
    for flag, target, write in (("--plots", args.plots, _figures), ("--log", args.log, _save_log)):
        if target:
            try:
                paths = write(result, target, label)
            except OSError as exc:
                raise write_failed(flag, exc) from None
            for path in paths:
                print(f"wrote {path}", file=out)
    shown = exp.kind in ("track", "team") and (args.view or args.html)
    scene = scene_of(exp) if shown else None

    def beside(path: Path) -> Path:
        return _save_log(result, str(path), label)[0]

    if isinstance(result, TeamResult):
        team, log = result.team, result.log

        def setup(view: object) -> None:
            draw_payload(view, team, log)
            draw_scene(view, scene)

        show(args, team.robots, log.robots, setup=setup, file=out,
             save_log=beside)  # fmt: skip
    else:
        show(args, [result.robot], [result.log], setup=lambda view: draw_scene(view, scene),
             file=out, save_log=beside)  # fmt: skip
    return 0


def draw_scene(view: object, scene: object) -> None:
    """Add the run's obstacles (a :class:`~wmm_pin.scene.Scene`, or ``None``) to a view."""
    if scene is not None:
        from wmm_pin.viz.obstacles import draw_obstacles

        draw_obstacles(view, scene)  # type: ignore[arg-type]


def _g(value: float | None, spec: str = ".3g") -> str:
    """A figure for the summary line (``-`` when the run did not produce it)."""
    return "-" if value is None else format(value, spec)


def _scenario_summary(label: str, m: dict) -> str:
    return (
        f"{label}: {m['steps']} steps in {_g(m['wall_s'], '.2f')} s; final EE error "
        f"{_g(m['final_ee_error_m'])} m; max heading error {_g(m['max_heading_error_rad'])} rad; "
        f"1 cm at {m['time_to_1cm_s']} s, 1 mm at {m['time_to_1mm_s']} s"
    )


def _track_summary(label: str, f: dict) -> str:
    return (
        f"{label}: {f['steps']} steps, steady EE error {_g(f['steady_ee_error_m'])} m, "
        f"max {_g(f['max_ee_error_m'])} m, 1 mm at {f['time_to_1mm_s']} s; "
        f"limit ratios: joints {_g(f['max_joint_limit_ratio'], '.3f')}, joint rates "
        f"{_g(f['max_joint_velocity_ratio'], '.3f')}, "
        f"wheels {_g(f['max_wheel_speed_ratio'], '.3f')} of {_g(f['max_wheel_speed_rad_s'])} "
        "rad/s; "
        f"step {_g(f['step_us_median'], '.1f')} us{_clearance(f)}"
    )


def _clearance(f: dict) -> str:
    """``; min distance to obstacles ... m, robots ... m, collisions N`` when measured."""
    if "collisions" not in f:
        return ""
    parts = [
        f"{what} {_g(f[key], '.3f')} m"
        for what, key in (
            ("obstacles", "min_obstacle_distance_m"),
            ("robots", "min_robot_distance_m"),
            ("the object to obstacles", "min_object_distance_m"),
        )
        if key in f
    ]
    distances = f"; min distance to {', '.join(parts)}" if parts else ""  # an empty scene
    return f"{distances}; collisions {f['collisions']}"


def _team_summary(label: str, f: dict) -> str:
    return (
        f"{label}: {f['steps']} steps; object error max {_g(f['object_max_pos_error_m'])} m, "
        f"final {_g(f['object_final_pos_error_m'])} m, heading "
        f"{_g(f['object_max_heading_error_rad'])} rad; grasp distances "
        f"{_g(f['max_grasp_distance_deviation_m'])} m, internal force "
        f"{_g(f['max_internal_force_n'])} N; time scale >= {_g(f['min_time_scale'], '.3f')}; "
        f"wheel saturation steps {f['saturation_steps']}; {_g(f['wall_s'], '.2f')} s"
        f"{_clearance(f)}"
    )


SUMMARIES = {"scenario": _scenario_summary, "track": _track_summary, "team": _team_summary}


def _figures(result, folder: str, label: str) -> list[Path]:
    written = _kind_figures(result, folder, label)
    series = result.log.meta.get("clearance")
    if series:
        from wmm_pin.viz.clearance_figure import write_clearance_figure

        d_s = result.experiment.get("collisions.safety_distance")
        written += write_clearance_figure(series, d_s, folder, label)
    return written


def _kind_figures(result, folder: str, label: str) -> list[Path]:
    kind = result.experiment.kind
    if kind == "team":
        from multi.figures import write_team_figures

        return write_team_figures(result.team, result.log, folder, label)
    if kind == "track":
        from wmm_pin.viz.tracking_figures import write_tracking_figures

        return write_tracking_figures(result.robot, result.log, folder, label)
    from wmm_pin.viz.figures import write_figures

    numbers = PAPER_FIGURES.get(result.log.meta.get("scenario") or "", (None, None, None))
    return write_figures(result.robot, result.log, folder, numbers, label)


def _save_log(result, target: str, label: str) -> list[Path]:
    path = Path(log_target(target))
    if path.suffix == ".csv" and result.experiment.kind != "team":
        result.log.save_csv(path)
        return [path]
    return [result.log.save_npz(path)]


def log_target(target: str) -> str:
    """Where ``--log`` writes: the name given, ``.npz`` added unless it ends in .npz or .csv."""
    return target if Path(target).suffix in (".npz", ".csv") else target + ".npz"


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before the run, every output flag whose path cannot be written."""
    check_output("--json", args.json)
    check_output("--plots", args.plots, folder=True)
    check_output("--log", None if args.log is None else log_target(args.log))
    if args.log is not None and not args.log.strip():
        raise InvalidParameter("--log", "is an empty path")
    html = getattr(args, "html", None)
    if html in STDOUT_NAMES:
        raise InvalidParameter("--html", "needs a file name (a page and its log are no stream)")
    check_output("--html", html)
    if args.plots is not None:
        _no_figure_over(args)
    check_view_arguments(args)


def _no_figure_over(args: argparse.Namespace) -> None:
    """Refuse an output in the ``--plots`` folder with a figure's suffix (a figure replaces it)."""
    folder = os.path.realpath(args.plots)
    for flag, target in run_outputs(args).items():
        if target is None or target in STDOUT_NAMES:
            continue
        path = os.path.realpath(target)
        if os.path.dirname(path) == folder and path.endswith(".png"):
            raise InvalidParameter(flag, f"{target} is in the --plots folder, where figures go")


def run_outputs(args: argparse.Namespace) -> dict[str, str | None]:
    """The files a run command writes, by flag (``--html`` writes its log beside the page)."""
    log = None if args.log is None else log_target(args.log)
    html = getattr(args, "html", None)
    beside = None if html is None else str(Path(html).with_suffix(".npz"))
    return {"--json": args.json, "--log": log, "--html": html, "--html (its log)": beside,
            "--plots": args.plots}  # fmt: skip


def input_files(exp, args: argparse.Namespace) -> dict[str, object]:
    """The files a run reads, by field: the experiment file and every file key's value."""
    files: dict[str, object] = {
        "experiment": getattr(args, "experiment", None),
        "--config": getattr(args, "config", None),
    }
    for dotted, value in exp.values.items():
        if not getattr(exp.schema.key(dotted).type, "file", False):
            continue
        if isinstance(value, str):
            files[dotted] = value
        elif isinstance(value, list | tuple):  # one per robot
            files.update((f"{dotted}[{i}]", v) for i, v in enumerate(value))
    return files


#: Figures that are infinite by definition in some runs: the ratio of w's total variation to
#: that of a reference that never turns.
MAY_BE_INFINITE = frozenset({"tv_w_over_tv_wd"})


def check_finite(result) -> None:
    """Refuse a run whose figures are not finite (an input too large, a diverging run)."""
    bad = sorted(
        k
        for k, v in result.metrics.items()
        if isinstance(v, float) and not isfinite(v) and not (k in MAY_BE_INFINITE and v > 0)
    )
    if bad:
        raise SimulationError(
            f"the run's figures are not finite ({', '.join(bad)}); nothing was written: an "
            "input is too large or the run diverged",
            result.log,
        )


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
