"""``wmm track``: an arm on a base tracking an end-effector path with the task-space tracker.

From flags, or from a TOML experiment file (``--config``; flags given on the command line win)::

    [robot]
    arm = "panda"                 # example-robot-data name, arm URDF, "compact_arm" or "paper"
    # urdf = "my_robot.urdf"      # or a complete mobile manipulator (a file or "tiago")
    # base = "urdf/diff_drive_base.urdf"
    # ee_frame = "panda_hand_tcp"
    # mount = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]      # x y z roll pitch yaw on the mount frame
    # locked = { panda_finger_joint1 = 0.02 }
    # posture = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # start posture of the arm

    [path]
    kind = "circle"               # "line", "circle" or a CSV file of waypoints
    radius = 0.5                  # circle [m]
    length = 2.0                  # line [m]
    speed = 0.2                   # cruise speed [m/s]
    accel = 0.2                   # peak acceleration [m/s^2]
    jerk = 1.0                    # peak jerk [m/s^3]
    # heading = 0.0               # direction the path leaves in [rad]
    initial_error = [0.0, 0.0, 0.0]

    [gains]                       # TaskSpaceGains fields
    surface = 3.0

    [sim]
    dt = 0.01
    # duration = 20.0             # the path's duration plus 3 s by default
    settle_from = 5.0             # start of the "steady" part of the run [s]

Paths start at the end effector's start position plus ``initial_error`` (so the initial
end-effector error is its norm) and stay horizontal. A line leaves along ``heading`` (the base's
heading by default); a circle leaves along ``heading``, by default chosen so that its centre lies
beyond the end effector as seen from the arm's mount, which takes the far side of the circle out
of the arm's reach. CSV waypoints (``x,y,z`` rows) are offsets from the start point [m].
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from wmm_pin.cli._output import ProgressBar, report_stream, write_json
from wmm_pin.cli._view import add_view_arguments, show
from wmm_pin.config import read_toml
from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_number

SECTIONS = {
    "robot": ("arm", "urdf", "base", "ee_frame", "mount", "locked", "posture"),
    "path": ("kind", "radius", "length", "speed", "accel", "jerk", "heading", "initial_error"),
    "gains": None,  # TaskSpaceGains fields, checked when building them
    "sim": ("dt", "duration", "settle_from"),
}


@dataclass
class TrackExperiment:
    """Everything one ``wmm track`` run needs (see the module docstring for the file form)."""

    arm: str | None = "panda"
    urdf: str | None = None
    base: str | None = None
    ee_frame: str | None = None
    mount: tuple[float, ...] | None = None
    locked: dict = field(default_factory=dict)
    posture: tuple[float, ...] | None = None
    kind: str = "circle"
    radius: float = 0.5
    length: float = 2.0
    speed: float = 0.2
    accel: float = 0.2
    jerk: float = 1.0
    heading: float | None = None
    initial_error: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gains: dict = field(default_factory=dict)
    dt: float = 0.01
    duration: float | None = None
    settle_from: float = 5.0

    @classmethod
    def from_toml(cls, path: str | Path) -> TrackExperiment:
        """Read an experiment file.

        Raises:
            InvalidParameter: Missing file, invalid TOML, an unknown section or key, a value of
                the wrong kind (the message names it).
        """
        path = Path(path)
        data = read_toml(path, "config")
        exp = cls()
        for section, table in data.items():
            if section not in SECTIONS:
                raise InvalidParameter(section, f"unknown section; valid: {', '.join(SECTIONS)}")
            if not isinstance(table, dict):
                raise InvalidParameter(section, "expected a table")
            valid = SECTIONS[section]
            if section == "gains":
                exp.gains = dict(table)
                continue
            for key, value in table.items():
                if key not in valid:
                    raise InvalidParameter(
                        f"{section}.{key}", f"unknown key; valid keys: {', '.join(valid)}"
                    )
                setattr(exp, key, _value(exp, key, value, f"{section}.{key}"))
        if "urdf" in data.get("robot", {}) and "arm" not in data.get("robot", {}):
            exp.arm = None
        for key in ("urdf", "base"):
            value = getattr(exp, key)
            if value is not None and not Path(value).is_absolute():
                candidate = path.parent / value
                if candidate.is_file() and not Path(value).is_file():
                    setattr(exp, key, str(candidate))
        if exp.kind not in ("line", "circle") and not Path(exp.kind).is_absolute():
            candidate = path.parent / exp.kind
            if candidate.is_file() and not Path(exp.kind).is_file():
                exp.kind = str(candidate)
        return exp

    def build_robot(self):
        """The robot: ``WMM.paper()``, a complete URDF, or an arm mounted on a base."""
        from wmm_pin.robot import WMM

        if self.urdf is not None:
            if self.arm is not None:
                raise InvalidParameter("robot.urdf", "give an arm to mount or a complete URDF")
            urdf = Path(self.urdf)
            if not urdf.is_file() and urdf.suffix != ".urdf":
                from wmm_pin.mount import resolve_arm

                urdf = resolve_arm(self.urdf).path  # an example-robot-data robot ("tiago")
            return WMM.from_urdf(urdf, self.ee_frame, locked=self.locked or None)
        if self.arm == "paper":
            return WMM.paper()
        return WMM.mount(
            self.arm,
            base=self.base,
            mount=self.mount,
            ee_frame=self.ee_frame,
            locked=self.locked or None,
        )

    def start_state(self, robot):
        """The robot's start: base at the origin, arm in ``posture`` (or its ready posture)."""
        import numpy as np

        from wmm_pin.state import State

        if self.posture is not None:
            return State(0.0, 0.0, 0.0, self.posture)
        if robot.name == "paper_wmm":
            return State(0.0, 0.0, 0.0, (math.pi / 4, -1.2))
        ready = robot.ready_state()
        if np.array_equal(ready.q, robot.neutral_state().q):
            # no known ready posture: limited joints mid-range, away from their limits
            limited = np.isfinite(robot.q_lower) & np.isfinite(robot.q_upper)
            middle = 0.5 * (
                np.where(limited, robot.q_lower, 0.0) + np.where(limited, robot.q_upper, 0.0)
            )
            return State(0.0, 0.0, 0.0, np.where(limited, middle, ready.q))
        return ready

    def trajectory(self, robot, state):
        """The end-effector path of this experiment, from ``state``."""
        import numpy as np

        from wmm_pin import ee_paths
        from wmm_pin.kinematics import ee_position, mount_position

        start = ee_position(robot, state) + np.asarray(self.initial_error, dtype=float)
        options = {"speed": self.speed, "accel": self.accel, "jerk": self.jerk}
        if self.kind == "line":
            heading = state.phi if self.heading is None else self.heading
            end = start + self.length * np.array([math.cos(heading), math.sin(heading), 0.0])
            return ee_paths.line(start, end, **options)
        if self.kind == "circle":
            heading = self.heading
            if heading is None:
                outward = (ee_position(robot, state) - mount_position(robot, state))[:2]
                if np.linalg.norm(outward) < 1e-6:
                    outward = np.array([math.cos(state.phi), math.sin(state.phi)])
                heading = math.atan2(outward[1], outward[0]) - math.pi / 2
            return ee_paths.circle(start, self.radius, heading=heading, **options)
        waypoints = ee_paths.read_waypoints(self.kind)
        if waypoints.shape[0] < 2:
            raise InvalidParameter("path", f"{self.kind}: needs at least two waypoints")
        return ee_paths.spline(start + waypoints, **options)


def _value(exp: TrackExperiment, key: str, value: object, name: str) -> object:
    """``value`` checked against the kind of the field ``key``."""
    kinds = {f.name: f.type for f in fields(exp)}
    if key in ("arm", "urdf", "base", "ee_frame", "kind"):
        if not isinstance(value, str):
            raise InvalidParameter(name, f"expected a string, got {value!r}")
        return value
    if key == "locked":
        if not isinstance(value, dict):
            raise InvalidParameter(name, "expected a table of joint = value")
        return {k: _number(v, f"{name}.{k}") for k, v in value.items()}
    if key in ("mount", "posture", "initial_error"):
        count = {"mount": 6, "initial_error": 3}.get(key)
        if not isinstance(value, list) or (count is not None and len(value) != count):
            raise InvalidParameter(name, f"expected a list of {count or 'n'} numbers")
        return tuple(_number(v, f"{name}[{i}]") for i, v in enumerate(value))
    if key in kinds:
        return _number(value, name)
    raise InvalidParameter(name, "unknown key")  # pragma: no cover


def _number(value: object, name: str) -> float:
    return require_number(value, name)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``track`` subcommand."""
    parser = sub.add_parser(
        "track", help="track an end-effector path with an arm on a base (task-space QP)"
    )
    parser.add_argument("--config", metavar="FILE", help="TOML experiment file")
    parser.add_argument("--arm", help="example-robot-data name, arm URDF, 'compact_arm' or 'paper'")
    parser.add_argument(
        "--robot", metavar="URDF", help="a complete mobile manipulator: URDF or 'tiago'"
    )
    parser.add_argument("--base", metavar="URDF", help="base URDF (default: diff_drive_base)")
    parser.add_argument("--ee-frame", help="end-effector frame")
    parser.add_argument(
        "--mount", nargs=6, type=float, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="arm placement on the base's mount frame [m, rad]",
    )  # fmt: skip
    parser.add_argument("--path", help="line, circle or a CSV file of waypoints (offsets)")
    parser.add_argument("--radius", type=float, help="circle radius [m]")
    parser.add_argument("--length", type=float, help="line length [m]")
    parser.add_argument("--speed", type=float, help="cruise speed [m/s]")
    parser.add_argument("--heading", type=float, help="direction the path leaves in [rad]")
    parser.add_argument(
        "--initial-error", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
        help="the path starts this far from the end effector [m]",
    )  # fmt: skip
    parser.add_argument("--dt", type=float, help="control and simulation step [s]")
    parser.add_argument("--duration", type=float, help="simulated time [s]")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON ('-': stdout)")
    parser.add_argument("--plots", metavar="DIR", help="write figures as PNG here (matplotlib)")
    parser.add_argument("--log", metavar="FILE", help="write the full log (.npz or .csv)")
    add_view_arguments(parser)
    parser.set_defaults(func=run)


def experiment_from_args(args: argparse.Namespace) -> TrackExperiment:
    """The experiment of ``--config`` (or the defaults) with the flags given applied."""
    exp = TrackExperiment.from_toml(args.config) if args.config else TrackExperiment()
    if args.robot is not None:
        exp.urdf, exp.arm = args.robot, None
    if args.arm is not None:
        exp.arm, exp.urdf = args.arm, None
    for flag, key in (
        ("base", "base"),
        ("ee_frame", "ee_frame"),
        ("path", "kind"),
        ("radius", "radius"),
        ("length", "length"),
        ("speed", "speed"),
        ("heading", "heading"),
        ("dt", "dt"),
        ("duration", "duration"),
    ):
        value = getattr(args, flag)
        if value is not None:
            setattr(exp, key, value)
    if args.mount is not None:
        exp.mount = tuple(args.mount)
    if args.initial_error is not None:
        exp.initial_error = tuple(args.initial_error)
    return exp


def run_track(exp: TrackExperiment, progress=None):
    """Build the robot, path and tracker of ``exp``, simulate; return (robot, log, figures)."""
    from controllers.task_space import TaskSpaceGains, TaskSpaceTracker
    from wmm_pin.sim import simulate
    from wmm_pin.tracking import tracking_figures

    robot = exp.build_robot()
    state = exp.start_state(robot)
    trajectory = exp.trajectory(robot, state)
    valid = {f.name for f in fields(TaskSpaceGains)}
    for key in exp.gains:
        if key not in valid:
            raise InvalidParameter(
                f"gains.{key}", f"unknown gain; valid: {', '.join(sorted(valid))}"
            )
    gains = TaskSpaceGains(**{k: float(v) for k, v in exp.gains.items()})
    tracker = TaskSpaceTracker(robot, gains, period=exp.dt)
    duration = exp.duration if exp.duration is not None else trajectory.duration + 3.0
    log = simulate(
        robot,
        tracker,
        trajectory,
        duration=duration,
        dt=exp.dt,
        initial_state=state,
        progress=progress,
    )
    figures = tracking_figures(robot, log, exp.settle_from)
    return robot, log, figures


def run(args: argparse.Namespace) -> int:
    """Run the experiment and write what the flags ask for; print a summary."""
    exp = experiment_from_args(args)
    label = f"{exp.arm or Path(exp.urdf).stem} {Path(exp.kind).name}"
    bar = ProgressBar(label)
    try:
        robot, log, figures = run_track(exp, progress=bar)
    finally:
        bar.close()
    out = report_stream(args.json)
    f = figures
    print(
        f"{label}: {f['steps']} steps, steady EE error {f['steady_ee_error_m']:.3g} m, "
        f"max {f['max_ee_error_m']:.3g} m, 1 mm at {f['time_to_1mm_s']} s; "
        f"limit ratios: joints {f['max_joint_limit_ratio']:.3f}, joint rates "
        f"{f['max_joint_velocity_ratio']:.3f}, wheels {f['max_wheel_speed_ratio']:.3f}; "
        f"step {f['step_us_median']:.1f} us",
        file=out,
    )
    if args.json:
        write_json(figures, args.json)
    if args.plots:
        from wmm_pin.viz.tracking_figures import write_tracking_figures

        for path in write_tracking_figures(robot, log, args.plots, label):
            print(f"wrote {path}", file=out)
    if args.log:
        path = Path(args.log)
        log.save_csv(path) if path.suffix == ".csv" else log.save_npz(path)
        print(f"wrote {path}", file=out)
    show(args, [robot], [log], file=out)
    return 0
