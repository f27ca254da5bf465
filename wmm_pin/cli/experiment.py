"""Experiments: one robot, one manoeuvre, one tracker, one simulation, from a TOML file or flags.

An experiment file holds everything a run needs, so that the run is reproducible from it::

    [robot]                 # optional: the paper's robot by default
    urdf = "urdf/paper_wmm.urdf"
    ee_frame = "ee_link"
    half_track = 0.04       # optional overrides: wheel_radius, half_track, max_wheel_speed

    [scenario]              # either a paper scenario ...
    name = "2"
    initial_error = [-0.2, -0.6, 0.0]     # optional, overrides the scenario's

    [start]                 # ... or explicit postures (both tables)
    ee = [0.0, 0.0]
    phi = 0.0
    q = [0.39, -0.79]
    [goal]
    ee = [3.0, 3.0]
    phi = 0.0
    q = [0.79, -0.39]

    [limits]                # MotionLimits fields
    v_max = 0.5
    [gains]                 # SlidingModeGains fields
    gamma_x = 1.5
    [sim]
    dt = 0.001
    duration = 12.0         # optional: the manoeuvre plus 2 s by default
    odometry_ticks = 2048   # optional: feed the controller wheel odometry
    disturbance = [0.0, 0.0]
    pose_noise = [0.0, 0.0, 0.0]
    seed = 1
    # optional perturbations, the SimOptions fields of the same names:
    # disturbance_kind ("uniform", "constant", "sine", "random_walk"), disturbance_period,
    # disturbance_frequency, joint_disturbance, slip, slip_spread, encoder_noise,
    # wheel_speed_limit, joint_rate_limit, saturate_wheels, control_period, sensing_delay
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

from controllers.sliding_mode import SlidingModeGains, SlidingModeTracker
from wmm_pin.config import read_toml
from wmm_pin.errors import InvalidParameter
from wmm_pin.geometry import require_number
from wmm_pin.log import Log
from wmm_pin.metrics import metrics
from wmm_pin.odometry import WheelEncoder
from wmm_pin.robot import WMM
from wmm_pin.scenarios import displaced_start, scenario
from wmm_pin.sim import SimOptions, simulate, whole_steps
from wmm_pin.trajectory import MotionLimits, Posture, PostureTrajectory

SECTIONS = ("robot", "scenario", "start", "goal", "limits", "gains", "sim")
#: ``[sim]`` keys passed to :class:`~wmm_pin.sim.SimOptions` as they are.
PERTURBATION_KEYS = (
    "disturbance_kind", "disturbance_period", "disturbance_frequency", "joint_disturbance",
    "slip", "slip_spread", "encoder_noise", "wheel_speed_limit", "joint_rate_limit",
    "saturate_wheels", "control_period", "sensing_delay",
)  # fmt: skip
SIM_KEYS = ("dt", "duration", "odometry_ticks", "disturbance", "pose_noise", "seed")


@dataclass
class Experiment:
    """Everything one run needs (see the module docstring for the file form)."""

    robot: dict = field(default_factory=dict)
    scenario: str | None = "1"
    start: Posture | None = None
    goal: Posture | None = None
    initial_error: tuple[float, float, float] | None = None
    limits: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)
    dt: float = 1e-3
    duration: float | None = None
    odometry_ticks: int | None = None
    disturbance: tuple[float, float] = (0.0, 0.0)
    pose_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seed: int | None = None
    perturbations: dict = field(default_factory=dict)

    @classmethod
    def from_toml(cls, path: str | Path) -> Experiment:
        """Read an experiment file.

        Raises:
            InvalidParameter: The file is missing, is not TOML, or has an unknown section, key or
                a value of the wrong kind (the message names it).
        """
        path = Path(path)
        data = read_toml(path, "experiment")
        experiment = cls.from_dict(data)
        urdf = experiment.robot.get("urdf")
        if urdf is not None and not Path(urdf).is_absolute():
            candidate = path.parent / urdf
            if candidate.is_file() and not Path(urdf).is_file():
                experiment.robot["urdf"] = str(candidate)
        return experiment

    @classmethod
    def from_dict(cls, data: dict) -> Experiment:
        """Build from the parsed TOML tables."""
        if not isinstance(data, dict):
            raise InvalidParameter("experiment", "expected tables")
        for key in data:
            if key not in SECTIONS:
                raise InvalidParameter(
                    key, f"unknown section; valid sections: {', '.join(SECTIONS)}"
                )
        exp = cls()
        robot = _table(data, "robot")
        _known(
            robot, "robot", ("urdf", "ee_frame", "wheel_radius", "half_track", "max_wheel_speed")
        )
        for key, value in robot.items():
            if key in ("urdf", "ee_frame"):
                if not isinstance(value, str) or not value:
                    raise InvalidParameter(f"robot.{key}", f"expected a name, got {value!r}")
            else:
                _number(value, f"robot.{key}")
        exp.robot = dict(robot)
        scen = _table(data, "scenario")
        _known(scen, "scenario", ("name", "initial_error"))
        if "start" in data or "goal" in data:
            if "name" in scen:
                raise InvalidParameter(
                    "scenario.name", "give a scenario name or start/goal, not both"
                )
            exp.scenario = None
            exp.start = _posture(_table(data, "start"), "start")
            exp.goal = _posture(_table(data, "goal"), "goal")
        else:
            name = scen.get("name", "1")
            if isinstance(name, bool) or not isinstance(name, str | int):
                raise InvalidParameter("scenario.name", f"expected a name, got {name!r}")
            exp.scenario = str(name)
        if "initial_error" in scen:
            exp.initial_error = _numbers(scen["initial_error"], 3, "scenario.initial_error")
        exp.limits = dict(_table(data, "limits"))
        _known(exp.limits, "limits", tuple(f.name for f in fields(MotionLimits)))
        exp.gains = dict(_table(data, "gains"))
        _known(exp.gains, "gains", tuple(f.name for f in fields(SlidingModeGains)))
        sim = _table(data, "sim")
        _known(sim, "sim", SIM_KEYS + PERTURBATION_KEYS)
        if "dt" in sim:
            exp.dt = _positive(sim["dt"], "sim.dt")
        if "duration" in sim:
            exp.duration = _positive(sim["duration"], "sim.duration")
        if "odometry_ticks" in sim:
            exp.odometry_ticks = _integer(sim["odometry_ticks"], "sim.odometry_ticks")
        if "disturbance" in sim:
            exp.disturbance = _numbers(sim["disturbance"], 2, "sim.disturbance")
        if "pose_noise" in sim:
            exp.pose_noise = _numbers(sim["pose_noise"], 3, "sim.pose_noise")
        if "seed" in sim:
            exp.seed = _integer(sim["seed"], "sim.seed")
        for key in PERTURBATION_KEYS:
            if key not in sim:
                continue
            value = sim[key]
            if key == "disturbance_kind":
                if not isinstance(value, str):
                    raise InvalidParameter(f"sim.{key}", f"expected a string, got {value!r}")
            elif key == "saturate_wheels":
                if not isinstance(value, bool):
                    raise InvalidParameter(f"sim.{key}", f"expected true or false, got {value!r}")
            else:
                value = _number(value, f"sim.{key}")
            exp.perturbations[key] = value
        exp.sim_options()  # validate the [sim] table as a whole, naming its keys
        for key in ("control_period", "sensing_delay"):
            if exp.perturbations.get(key) is not None:
                whole_steps(exp.perturbations[key], exp.dt, f"sim.{key}")
        return exp

    def sim_options(self) -> SimOptions:
        """The simulator options of this experiment.

        Raises:
            InvalidParameter: An option is out of its domain (the field is named ``sim.KEY``).
        """
        try:
            return SimOptions(
                encoder=None if self.odometry_ticks is None else WheelEncoder(self.odometry_ticks),
                disturbance=self.disturbance,
                pose_noise=self.pose_noise,
                seed=self.seed,
                **self.perturbations,
            )
        except InvalidParameter as exc:
            text = str(exc)
            message = text[len(exc.field) + 2 :] if text.startswith(f"{exc.field}: ") else text
            name = "odometry_ticks" if exc.field == "ticks_per_rev" else exc.field
            raise InvalidParameter(f"sim.{name}", message) from None

    @property
    def control_period(self) -> float:
        """The tracker's period: ``sim.control_period``, or the step ``sim.dt``."""
        return self.perturbations.get("control_period", self.dt)

    def build_robot(self) -> WMM:
        """The robot this experiment names (the paper's by default)."""
        options = {k: v for k, v in self.robot.items() if k not in ("urdf", "ee_frame")}
        if "urdf" in self.robot:
            return WMM.from_urdf(self.robot["urdf"], self.robot.get("ee_frame"), **options)
        if "ee_frame" in self.robot:
            raise InvalidParameter("robot.ee_frame", "needs robot.urdf")
        return WMM.paper(**options)

    def postures(self) -> tuple[Posture, Posture, tuple[float, float, float]]:
        """Start and goal postures, and the initial error of the real base."""
        if self.scenario is not None:
            scen = scenario(self.scenario)
            start, goal, error = scen.start, scen.goal, scen.initial_error
        else:
            start, goal, error = self.start, self.goal, (0.0, 0.0, 0.0)
        if self.initial_error is not None:
            error = self.initial_error
        return start, goal, error


@dataclass
class Result:
    """What a run produced."""

    robot: WMM
    trajectory: PostureTrajectory
    log: Log
    metrics: dict


def run_experiment(exp: Experiment, progress=None) -> Result:
    """Plan, track and simulate ``exp``; return the robot, trajectory, log and metrics."""
    robot = exp.build_robot()
    start, goal, error = exp.postures()
    trajectory = PostureTrajectory(robot, start, goal, MotionLimits(**exp.limits))
    gains = SlidingModeGains(**exp.gains)
    tracker = SlidingModeTracker(robot, gains, period=exp.control_period)
    options = exp.sim_options()
    initial = displaced_start(trajectory.at(0.0), error)
    log = simulate(
        robot,
        tracker,
        trajectory,
        duration=exp.duration,
        dt=exp.dt,
        initial_state=initial,
        options=options,
        progress=progress,
    )
    log.meta["scenario"] = exp.scenario
    log.meta["initial_error"] = list(error)
    return Result(robot, trajectory, log, metrics(log))


def _table(data: dict, name: str) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise InvalidParameter(name, "expected a table")
    return table


def _known(table: dict, section: str, valid: tuple[str, ...]) -> None:
    for key in table:
        if key not in valid:
            raise InvalidParameter(
                f"{section}.{key}", f"unknown key; valid keys: {', '.join(valid)}"
            )


def _number(value: object, name: str) -> float:
    return require_number(value, name)


def _positive(value: object, name: str) -> float:
    number = _number(value, name)
    if number <= 0:
        raise InvalidParameter(name, f"must be positive, got {number}")
    return number


def _integer(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidParameter(name, f"expected an integer, got {value!r}")
    return value


def _numbers(value: object, count: int, name: str) -> tuple:
    if not isinstance(value, list | tuple) or len(value) != count:
        raise InvalidParameter(name, f"expected a list of {count} numbers, got {value!r}")
    return tuple(_number(v, f"{name}[{i}]") for i, v in enumerate(value))


def _posture(table: dict, name: str) -> Posture:
    _known(table, name, ("ee", "phi", "q"))
    for key in ("ee", "phi", "q"):
        if key not in table:
            raise InvalidParameter(f"{name}.{key}", "missing")
    q = table["q"]
    if not isinstance(q, list):
        raise InvalidParameter(f"{name}.q", f"expected a list of numbers, got {q!r}")
    return Posture(
        _numbers(table["ee"], 2, f"{name}.ee"),
        _number(table["phi"], f"{name}.phi"),
        tuple(_number(v, f"{name}.q[{i}]") for i, v in enumerate(q)),
    )
