"""Checks of an experiment as a whole, and the parameter objects its sections build.

Each key is checked on its own by the schema; what depends on several keys is checked here,
before anything is loaded: the robot table's combinations, a scenario's postures, the gains and
limits (built once to run their own checks), the simulation options of every robot (their
cross-field rules, the periods that must be whole numbers of steps) and the length of a team's
per-robot lists. Every error names the dotted key at fault.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeVar

from controllers.sliding_mode import SlidingModeGains
from controllers.task_space_gains import TaskSpaceGains
from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments.schema import DEFAULT_ARMS, PERTURBATION_NAMES
from wmm_pin.odometry import WheelEncoder
from wmm_pin.physics.options import PhysicsOptions, check_options
from wmm_pin.sim_options import SimOptions, whole_steps
from wmm_pin.trajectory import MotionLimits

if TYPE_CHECKING:
    from wmm_pin.experiments.experiment import Experiment

T = TypeVar("T")
#: The parameter dataclass each kind's dataclass sections build.
DATACLASSES: dict[tuple[str, str], type] = {
    ("scenario", "gains"): SlidingModeGains,
    ("scenario", "limits"): MotionLimits,
    ("track", "gains"): TaskSpaceGains,
    ("scenario", "physics"): PhysicsOptions,
    ("track", "physics"): PhysicsOptions,
    ("team", "physics"): PhysicsOptions,
}
#: :class:`SimOptions` fields named otherwise in ``[sim]``.
_SIM_NAMES = {"encoder": "odometry_ticks", "ticks_per_rev": "odometry_ticks"}


def check_experiment(exp: Experiment) -> None:
    """Check what depends on several keys (see the module docstring).

    Raises:
        InvalidParameter: Naming the dotted key at fault.
    """
    check_robot_table(exp)
    if exp.kind == "scenario":
        _check_postures(exp)
    for (kind, section), cls in DATACLASSES.items():
        if kind == exp.kind:
            section_object(exp, section, cls)
    robots = exp.get("team.robots") if exp.kind == "team" else 1
    for key in exp.schema.section("sim").keys:
        if key.per_robot:
            exp.per_robot(f"sim.{key.name}", robots)
    if exp.kind == "team":
        exp.per_robot("team.arm", robots)
        exp.per_robot("team.max_wheel_speed", robots)
    options = robot_options(exp, robots)
    if exp.get("sim.plant") == "mujoco":
        _check_physics(exp, options)
    elif exp.has_section("physics"):
        raise InvalidParameter(
            "physics",
            f"sets up the MuJoCo plant, which this experiment does not run (sim.plant "
            f'is {exp.get("sim.plant")!r}): give sim.plant = "mujoco" or leave the table out',
        )


def _check_physics(exp: Experiment, options: list[SimOptions]) -> None:
    """What the MuJoCo plant needs: whole physics steps, no kinematic-only perturbation."""
    timestep = section_object(exp, "physics", PhysicsOptions).timestep
    dt = exp.get("sim.dt")
    if whole_steps(dt, timestep, "sim.dt", step="physics.timestep") < 1:
        raise InvalidParameter("sim.dt", f"is shorter than the physics step {timestep} s")
    for index, each in enumerate(options):
        try:
            check_options(each)
        except InvalidParameter as exc:
            raise exc.renamed(_field(exp, exc.field, index)) from None


def check_robot_table(exp: Experiment) -> None:
    """The ``[robot]`` keys that go together (with ``team.arm`` in a team file).

    Raises:
        InvalidParameter: An arm with a complete URDF, a base or mount without an arm to mount,
            or a base, mount or end-effector frame with the paper's robot.
    """
    team = exp.kind == "team"
    if exp.given("robot.urdf"):
        for key in ("team.arm",) if team else ("robot.arm",):
            if exp.given(key):
                raise InvalidParameter(key, "not with robot.urdf (a complete robot has its own)")
        for key in ("base", "mount"):
            if exp.given(f"robot.{key}"):
                raise InvalidParameter(
                    f"robot.{key}", "not with robot.urdf (a complete robot has its own)"
                )
        return
    arms = exp.per_robot("team.arm", exp.get("team.robots")) if team else [arm_of(exp)]
    if "paper" in arms:
        for key in ("base", "mount", "ee_frame"):
            if exp.given(f"robot.{key}"):
                raise InvalidParameter(f"robot.{key}", "not with the paper's robot")


def arm_of(exp: Experiment) -> str | None:
    """The arm to mount: ``robot.arm``, else the kind's default; ``None`` with ``robot.urdf``."""
    if exp.given("robot.urdf"):
        return None
    arm = exp.get("robot.arm")
    return str(arm) if arm is not None else DEFAULT_ARMS[exp.kind]


def _check_postures(exp: Experiment) -> None:
    start, goal = exp.has_section("start"), exp.has_section("goal")
    if (start or goal) and exp.given("scenario.name"):
        raise InvalidParameter("scenario.name", "give a scenario name or start/goal, not both")
    if start != goal:
        missing = "goal" if start else "start"
        raise InvalidParameter(missing, "missing: give both start and goal")


def section_object(exp: Experiment, section: str, cls: type[T]) -> T:
    """The dataclass ``cls`` built from the section's values given (its defaults otherwise).

    Raises:
        InvalidParameter: Its own check failed, named ``section.field``.
    """
    prefix = f"{section}."
    values = {k[len(prefix) :]: v for k, v in exp.values.items() if k.startswith(prefix)}
    try:
        return cls(**values)
    except InvalidParameter as exc:
        raise exc.renamed(f"{section}.{exc.field}") from None


def robot_options(exp: Experiment, count: int = 1) -> list[SimOptions]:
    """The simulation options of each of ``count`` robots, from ``[sim]``.

    Raises:
        InvalidParameter: An option out of its domain, a period or delay that is not a whole
            number of steps of ``sim.dt``, a per-robot list of the wrong length; named
            ``sim.KEY`` (``sim.KEY[i]`` for one robot's entry).
    """
    dt = exp.get("sim.dt")
    columns = {name: exp.per_robot(f"sim.{name}", count) for name in PERTURBATION_NAMES}
    options = []
    for i in range(count):
        values: dict[str, Any] = {name: column[i] for name, column in columns.items()}
        options.append(_options(exp, values, i))
        for name in ("control_period", "sensing_delay"):
            if values[name] is not None:
                whole_steps(values[name], dt, _field(exp, name, i))
    return options


def _options(exp: Experiment, values: dict[str, Any], index: int) -> SimOptions:
    ticks = values.pop("odometry_ticks")
    try:
        encoder = None if ticks is None else WheelEncoder(ticks)
        return SimOptions(encoder=encoder, **values)
    except InvalidParameter as exc:
        base, _, rest = exc.field.partition("[")
        name = _SIM_NAMES.get(base, base)
        suffix = f"[{rest}" if rest else ""
        raise exc.renamed(_field(exp, name, index) + suffix) from None


def _field(exp: Experiment, name: str, index: int) -> str:
    """``sim.NAME``, or ``sim.NAME[index]`` when the key lists one value per robot."""
    from wmm_pin.experiments.experiment import PerRobot

    key = f"sim.{name}"
    return f"{key}[{index}]" if isinstance(exp.get(key), PerRobot) else key
