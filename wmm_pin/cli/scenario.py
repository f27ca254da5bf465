"""``wmm scenario {1,2}`` and ``wmm run EXPERIMENT.toml``: the paper's manoeuvres, tracked."""

from __future__ import annotations

import argparse
from pathlib import Path

from wmm_pin.cli._output import ProgressBar, report_stream, write_json
from wmm_pin.cli._view import add_view_arguments, show

PAPER_FIGURES = {"1": (6, 7, 8), "2": (9, 10, 11)}
#: Encoder resolution used by ``--odometry`` when ``--ticks`` is not given.
DEFAULT_TICKS = 2048


def add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """``--json``, ``--plots``, ``--log``: what a run writes."""
    parser.add_argument("--json", metavar="FILE", help="write the metrics as JSON ('-' for stdout)")
    parser.add_argument("--plots", metavar="DIR", help="write the paper-style figures as PNG here")
    parser.add_argument("--log", metavar="FILE", help="write the full log (.npz or .csv)")


#: Perturbation flags: (flag, SimOptions field, type, help).
PERTURBATION_FLAGS = (
    ("--disturbance-kind", "disturbance_kind", str,
     "shape of the disturbances: uniform, constant, sine, random_walk"),
    ("--joint-disturbance", "joint_disturbance", float, "disturbance on each joint rate [rad/s]"),
    ("--slip", "slip", float, "share of the commanded wheel speed lost, in [0, 1)"),
    ("--slip-spread", "slip_spread", float, "extra random slip per wheel, uniform in [0, S]"),
    ("--encoder-noise", "encoder_noise", float, "noise on the encoder readings [rad] (--odometry)"),
    ("--wheel-speed-limit", "wheel_speed_limit", float, "the plant's wheel speed limit [rad/s]"),
    ("--control-period", "control_period", float, "controller period, command held [s]"),
    ("--sensing-delay", "sensing_delay", float, "age of what the controller senses [s]"),
)  # fmt: skip


def add_perturbation_arguments(parser: argparse.ArgumentParser) -> None:
    """The perturbation flags (see :data:`PERTURBATION_FLAGS`), all optional."""
    for flag, _, kind, text in PERTURBATION_FLAGS:
        parser.add_argument(flag, type=kind, help=text)


def perturbations_from_args(args: argparse.Namespace) -> dict:
    """The perturbation flags that were given, keyed by their ``[sim]`` name."""
    values = {}
    for _, name, _, _ in PERTURBATION_FLAGS:
        value = getattr(args, name)
        if value is not None:
            values[name] = value
    return values


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``scenario`` and ``run``."""
    parser = sub.add_parser("scenario", help="run one of the paper's scenarios (Tables 1, 2)")
    parser.add_argument("number", choices=("1", "2"), help="scenario number")
    add_output_arguments(parser)
    parser.add_argument("--dt", type=float, default=1e-3, help="simulation step [s]")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    parser.add_argument(
        "--initial-error", nargs=3, type=float, metavar=("XE", "YE", "PHIE"),
        help="initial base error in the desired frame [m m rad]",
    )  # fmt: skip
    parser.add_argument(
        "--disturbance", nargs=2, type=float, metavar=("AV", "AW"), default=(0.0, 0.0),
        help="bounded random disturbance on v [m/s] and w [rad/s]",
    )  # fmt: skip
    add_perturbation_arguments(parser)
    parser.add_argument("--odometry", action="store_true", help="feed the controller odometry")
    parser.add_argument("--ticks", type=int, default=DEFAULT_TICKS, help="encoder ticks per rev")
    parser.add_argument("--seed", type=int, help="seed of the random disturbance and noise")
    add_view_arguments(parser)
    parser.set_defaults(func=run_scenario)

    run = sub.add_parser("run", help="run an experiment described by a TOML file")
    run.add_argument("experiment", help="the .toml file")
    add_output_arguments(run)
    add_view_arguments(run)
    run.set_defaults(func=run_file)


def run_scenario(args: argparse.Namespace) -> int:
    """Build the experiment from the flags and run it."""
    from wmm_pin.cli.experiment import Experiment

    scen: dict = {"name": args.number}
    if args.initial_error:
        scen["initial_error"] = list(args.initial_error)
    sim: dict = {"dt": args.dt, "disturbance": list(args.disturbance)}
    if args.duration is not None:
        sim["duration"] = args.duration
    if args.odometry:
        sim["odometry_ticks"] = args.ticks
    if args.seed is not None:
        sim["seed"] = args.seed
    sim.update(perturbations_from_args(args))
    exp = Experiment.from_dict({"scenario": scen, "sim": sim})
    return execute(exp, args, f"Scenario {args.number}")


def run_file(args: argparse.Namespace) -> int:
    """Read the experiment file and run it."""
    from wmm_pin.cli.experiment import Experiment

    exp = Experiment.from_toml(args.experiment)
    label = f"Scenario {exp.scenario}" if exp.scenario else Path(args.experiment).stem
    return execute(exp, args, label)


def execute(exp, args: argparse.Namespace, label: str) -> int:
    """Run ``exp`` and write what the flags ask for; print a summary."""
    from wmm_pin.cli.experiment import run_experiment

    bar = ProgressBar(label)
    try:
        result = run_experiment(exp, progress=bar)
    finally:
        bar.close()
    out = report_stream(args.json)
    m = result.metrics
    print(
        f"{label}: {m['steps']} steps in {m['wall_s']:.2f} s; final EE error "
        f"{m['final_ee_error_m']:.3g} m; max heading error {m['max_heading_error_rad']:.3g} rad; "
        f"1 cm at {m['time_to_1cm_s']} s, 1 mm at {m['time_to_1mm_s']} s",
        file=out,
    )
    if args.json:
        write_json(m, args.json)
    if args.plots:
        from wmm_pin.viz.figures import write_figures

        numbers = PAPER_FIGURES.get(exp.scenario or "", (None, None, None))
        for path in write_figures(result.robot, result.log, args.plots, numbers, label):
            print(f"wrote {path}", file=out)
    if args.log:
        path = Path(args.log)
        if path.suffix == ".csv":
            result.log.save_csv(path)
        else:
            result.log.save_npz(path)
        print(f"wrote {path}", file=out)
    show(args, [result.robot], [result.log], file=out)
    return 0
