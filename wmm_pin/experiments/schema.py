"""The schema of experiment files: every section and key, declared once, with its type and doc.

A :class:`Schema` is one kind of experiment (``scenario``, ``track``, ``team``) as the sections
its file may hold; a :class:`Section` lists its :class:`Key` objects, each with its value type
(:mod:`wmm_pin.experiments.values`: the range is part of it), unit, default and meaning.
Sections that set the fields of a parameter dataclass (the trackers' gains, the motion limits)
are read off that dataclass, so they never drift from it. :mod:`wmm_pin.experiments.tables`
checks a file against these tables and ``docs/experiments.md`` is generated from them
(:mod:`wmm_pin.experiments.docs`).
"""

from __future__ import annotations

import math

from controllers.distance_limit import AvoidanceGains
from controllers.sliding_mode import SlidingModeGains
from controllers.task_space_gains import TaskSpaceGains
from wmm_pin.experiments.keys import REQUIRED, Key, Schema, Section, dataclass_section
from wmm_pin.experiments.values import (
    Choice,
    Flag,
    Integer,
    Names,
    Number,
    Numbers,
    NumberTable,
    Text,
)
from wmm_pin.perturbations import DISTURBANCE_KINDS
from wmm_pin.physics.options import PhysicsOptions
from wmm_pin.scenarios import SCENARIOS
from wmm_pin.sim_options import SimOptions
from wmm_pin.trajectory import MotionLimits

POSITIVE = Number(low=0.0, low_open=True)
NON_NEGATIVE = Number(low=0.0)
FRACTION = Number(low=0.0, high=1.0, high_open=True)
#: Largest team an experiment file may ask for (a guard against a typo building millions).
MAX_ROBOTS = 64


def _sim_default(name: str) -> object:
    return SimOptions.__dataclass_fields__[name].default


# ----------------------------------------------------------------------------- robot
#: The options of ``WMM.from_urdf``: the same names as keys, Python keywords and flags.
ROBOT_OPTIONS = (
    Key(
        "ee_frame",
        Text(),
        None,
        "End-effector frame (unset: the arm's known one, else the "
        "leaf link below the most movable joints, or the makers' end-effector link between "
        "tied leaves; `wmm inspect` says which).",
    ),
    Key(
        "locked",
        NumberTable(),
        None,
        "Joints held fixed, with their positions "
        "(`{ panda_finger_joint1 = 0.02 }`; flag `--lock NAME=VALUE`).",
        "rad or m",
    ),
    Key(
        "wheel_joints",
        Names(2),
        None,
        "(left, right) wheel joint names (unset: the continuous joints named wheel, not caster).",
    ),
    Key(
        "left_wheels",
        Names(),
        None,
        "Every driven wheel joint of the left side, for a "
        "skid-steer base (with `right_wheels`; not with `wheel_joints`).",
    ),
    Key("right_wheels", Names(), None, "Every driven wheel joint of the right side."),
    Key(
        "wheel_radius",
        POSITIVE,
        None,
        "Overrides the wheel radius read off the URDF (a "
        "cylinder or sphere, a mesh's extent, else the axle height above the lowest "
        "contact).",
        "m",
    ),
    Key("half_track", POSITIVE, None, "Overrides half the distance between the wheel sides.", "m"),
    Key(
        "max_wheel_speed",
        POSITIVE,
        None,
        "Overrides the wheel joints' velocity limit "
        "(unset and absent from the URDF: 0.5 m/s at the rim).",
        "rad/s",
    ),
    Key(
        "track_multiplier",
        POSITIVE,
        None,
        "Effective over geometric track, for a "
        "skid-steer base that turns as if wider (ROS diff_drive_controller's "
        "`wheel_separation_multiplier`; unset: 1).",
    ),
)
ROBOT = Section(
    "robot",
    (
        Key("arm", Text(file=True), None, "Arm to mount on the base: an example-robot-data name "
            '(`"panda"`, `"ur5"`, ...), an arm URDF, `"compact_arm"`, or `"paper"` for the '
            "paper's robot. Default: the paper's robot in a scenario file, `\"panda\"` in a "
            "track file."),
        Key("urdf", Text(file=True), None, "A complete mobile manipulator instead of an arm: a "
            'URDF file, a shipped name (`"paper_wmm"`) or an example-robot-data name '
            '(`"tiago"`).'),
        Key("base", Text(file=True), None, "Base URDF the arm is mounted on (unset: the shipped "
            "`urdf/mobile_base.urdf`; `urdf/diff_drive_base.urdf` is the paper's small base)."),
        Key("mount", Numbers(6), None, "Arm placement (x, y, z, roll, pitch, yaw) on the base's "
            "mount frame (unset: identity).", "m, rad"),
        Key("posture", Numbers(), None, "The arm's ready posture, one value per arm joint: a "
            "track run starts there (unset: the robot's known ready posture, else each limited "
            "joint mid-range).", "rad or m"),
        *ROBOT_OPTIONS,
    ),
    "The robot: the same table in every kind of file.",
)  # fmt: skip
#: A team's ``[robot]``: every member's robot; the arms and wheel limits are in ``[team]``.
TEAM_ROBOT = Section(
    "robot",
    tuple(k for k in ROBOT.keys if k.name not in ("arm", "max_wheel_speed", "posture")),
    "Every member's robot: a complete robot (`urdf`), or the base the `team.arm` arms are "
    "mounted on, with the options of `WMM.from_urdf` (the wheel limit is `team.max_wheel_speed`).",
)
#: The arm of a file whose ``[robot]`` names neither ``arm`` nor ``urdf``, by kind.
DEFAULT_ARMS = {"scenario": "paper", "track": "panda"}

# ----------------------------------------------------------------------------- sim
DT = Key("dt", POSITIVE, 1e-3, "Simulation step.", "s")
DURATION = Key("duration", POSITIVE, None, "Simulated time (unset: the motion, then time to "
               "settle).", "s")  # fmt: skip
#: The plants a run can step.
PLANTS = ("kinematic", "mujoco")
PLANT = Key("plant", Choice(PLANTS), "kinematic", "The plant: the exact kinematic model, or the "
            "robot (team and object) in MuJoCo, set up by `[physics]` (needs the `physics` "
            "extra).")  # fmt: skip
#: The ``[physics]`` table: the fields of :class:`~wmm_pin.physics.PhysicsOptions`.
PHYSICS = dataclass_section(
    "physics", PhysicsOptions, 'The MuJoCo plant (`sim.plant = "mujoco"`, refused with another)'
)
#: Perturbation and sensing keys of ``[sim]``, the :class:`~wmm_pin.sim_options.SimOptions`
#: fields (``odometry_ticks`` builds its encoder). The same in every kind of file; in a team
#: file each may be one value or one per robot, except the team-wide ``control_period``, ``seed``.
PERTURBATIONS = (
    Key("odometry_ticks", Integer(low=1), None, "Feed the controller the odometric pose from "
        "wheel encoders of this resolution (unset: the true pose).", "ticks/rev", True),
    Key("encoder_noise", NON_NEGATIVE, _sim_default("encoder_noise"), "Standard deviation of "
        "the noise on each encoder reading (needs `odometry_ticks`).", "rad", True),
    Key("pose_noise", Numbers(3, NON_NEGATIVE), _sim_default("pose_noise"), "Standard "
        "deviations of the noise on the measured (x, y, phi).", "m, m, rad", True),
    Key("disturbance", Numbers(2, NON_NEGATIVE), _sim_default("disturbance"), "Amplitudes "
        "(a_v, a_w) of the bounded disturbance on the base velocity.", "m/s, rad/s", True),
    Key("disturbance_kind", Choice(DISTURBANCE_KINDS), _sim_default("disturbance_kind"),
        "Shape of the disturbances.", "", True),
    Key("disturbance_period", POSITIVE, _sim_default("disturbance_period"), "Hold time of a "
        "uniform draw, time scale of a random walk, hold time of a slip draw.", "s", True),
    Key("disturbance_frequency", POSITIVE, _sim_default("disturbance_frequency"), "Frequency "
        "of a sine disturbance.", "Hz", True),
    Key("joint_disturbance", NON_NEGATIVE, _sim_default("joint_disturbance"), "Amplitude of "
        "the disturbance on each joint rate.", "rad/s", True),
    Key("slip", FRACTION, _sim_default("slip"), "Share of the commanded wheel speed lost on "
        "the ground (slip + slip_spread < 1).", "", True),
    Key("slip_spread", FRACTION, _sim_default("slip_spread"), "Extra random slip per wheel, "
        "uniform in [0, slip_spread].", "", True),
    Key("wheel_speed_limit", POSITIVE, _sim_default("wheel_speed_limit"), "The plant's wheel "
        "speed limit (unset: the robot's).", "rad/s", True),
    Key("joint_rate_limit", POSITIVE, _sim_default("joint_rate_limit"), "Largest joint rate "
        "the plant delivers (unset: no limit).", "rad/s", True),
    Key("saturate_wheels", Flag(), _sim_default("saturate_wheels"), "Scale (v, w) down at the "
        "plant when a wheel would exceed its limit.", "", True),
    Key("control_period", POSITIVE, _sim_default("control_period"), "The controller runs every "
        "control_period, its command held in between; a whole number of steps (unset: every "
        "step).", "s"),
    Key("sensing_delay", NON_NEGATIVE, _sim_default("sensing_delay"), "Age of what the "
        "controller senses; a whole number of steps.", "s", True),
    Key("seed", Integer(low=0), _sim_default("seed"), "Seed of every random signal (unset: a "
        "fresh one, recorded in the log)."),
)  # fmt: skip
PERTURBATION_NAMES = tuple(k.name for k in PERTURBATIONS)

# ----------------------------------------------------------------------------- collisions
COLLISIONS = Section(
    "collisions",
    (
        Key("scene", Text(file=True), None, "Scene file of static obstacles (`[[obstacles]]` "
            "tables; unset: none)."),
        Key("avoidance", Flag(), True, "Keep the robots off obstacles and off each other with "
            "distance dampers in the QP (false: the distances are only measured)."),
        *dataclass_section("collisions", AvoidanceGains, "").keys,
    ),
    "Obstacles, and the distance dampers that keep the robots off them and off each other "
    "(the other keys are the fields of `AvoidanceGains`, which checks their ranges).",
)  # fmt: skip

# ----------------------------------------------------------------------------- scenario
POSTURE_KEYS = (
    Key("ee", Numbers(2), REQUIRED, "End-effector position (x_E, y_E).", "m"),
    Key("phi", Number(), REQUIRED, "Base heading.", "rad"),
    Key("q", Numbers(), REQUIRED, "Arm joint positions.", "rad or m"),
)
SCENARIO = Schema(
    "scenario",
    (
        ROBOT,
        Section("scenario", (
            Key("name", Choice(tuple(SCENARIOS), integers=True), "1", "The paper's scenario "
                "(Table 1 or 2); not with `[start]`/`[goal]`."),
            Key("initial_error", Numbers(3), None, "Error (x_e, y_e, phi_e) of the real base "
                "in the desired frame at t = 0 (unset: the scenario's; zero with "
                "`[start]`/`[goal]`).", "m, m, rad"),
        ), "A paper scenario (the default), or explicit postures in `[start]` and `[goal]`."),
        Section("start", POSTURE_KEYS, "Start posture (with `[goal]`, instead of a scenario)."),
        Section("goal", POSTURE_KEYS, "Goal posture (with `[start]`)."),
        dataclass_section("limits", MotionLimits, "Limits of the planned base motion"),
        dataclass_section("gains", SlidingModeGains, "The sliding-mode tracker's gains"),
        Section("sim", (DT, DURATION, PLANT, *PERTURBATIONS), "Simulation, sensing and "
                "perturbations."),
        PHYSICS,
    ),
    "The paper's posture-to-posture manoeuvre, tracked by the sliding-mode tracker.",
)  # fmt: skip

# ----------------------------------------------------------------------------- track
TRACK = Schema(
    "track",
    (
        ROBOT,
        Section("path", (
            Key("kind", Text(file=True), "circle", 'End-effector path: `"line"`, `"circle"` or '
                "a CSV file of waypoints (x,y,z rows, offsets from the start point in m)."),
            Key("radius", POSITIVE, 0.5, "Circle radius.", "m"),
            Key("length", POSITIVE, 2.0, "Line length.", "m"),
            Key("speed", POSITIVE, 0.2, "Cruise speed.", "m/s"),
            Key("accel", POSITIVE, 0.2, "Peak acceleration.", "m/s^2"),
            Key("jerk", POSITIVE, 1.0, "Peak jerk.", "m/s^3"),
            Key("heading", Number(), None, "Direction the path leaves in (unset: a line along "
                "the base, a circle whose centre lies beyond the end effector).", "rad"),
            Key("initial_error", Numbers(3), (0.0, 0.0, 0.0), "The path starts this far from "
                "the end effector.", "m"),
        ), "The end-effector path, horizontal, from the end effector's start."),
        dataclass_section("gains", TaskSpaceGains, "The task-space tracker's gains"),
        Section("sim", (
            DT.with_default(0.01),
            DURATION,
            Key("settle_from", NON_NEGATIVE, 5.0, "Start of the steady part of the run.", "s"),
            PLANT,
            *PERTURBATIONS,
        ), "Simulation, sensing and perturbations."),
        COLLISIONS,
        PHYSICS,
    ),
    "An end-effector path tracked by the task-space tracker (one QP per step).",
)  # fmt: skip

# ----------------------------------------------------------------------------- team
TEAM = Schema(
    "team",
    (
        TEAM_ROBOT,
        Section("team", (
            Key("robots", Integer(low=2, high=MAX_ROBOTS), 3, "How many robots (two or more)."),
            Key("arm", Text(file=True), "panda", "Arm of each robot, mounted on `robot.base` "
                '(`"paper"`: the paper\'s robot; not with `robot.urdf`).', "", True),
            Key("max_wheel_speed", POSITIVE, None, "Wheel speed limit of each robot (unset: "
                "0.48 m/s at its wheels' rim).", "rad/s", True),
            Key("stiffness", POSITIVE, 1e4, "Grasp spring stiffness.", "N/m"),
        ), "The robots."),
        Section("payload", (
            Key("kind", Choice(("bar", "plate", "table")), "plate", "Object: a bar (2 grasps), "
                "a plate (grasps on a circle) or a table (4 grasps)."),
            Key("radius", POSITIVE, None, "Plate: radius of the grasp circle (unset: about "
                "0.8 m of rim per robot, at least 0.6 m).", "m"),
            Key("length", POSITIVE, None, "Bar, table: length (unset: 1.2 m bar, 1.6 m table).",
                "m"),
            Key("width", POSITIVE, 1.0, "Table: width.", "m"),
            Key("height", POSITIVE, None, "Height it is carried at (unset: the median of the "
                "arms' ready end-effector heights).", "m"),
            Key("mass", POSITIVE, 2.0, "Its mass (the MuJoCo plant's object has it; the "
                "kinematic plant's is weightless).", "kg"),
            Key("inertia", Numbers(3, POSITIVE), None, "Principal moments of inertia about its "
                "axes (unset: a uniform box of its size and mass).", "kg m^2"),
        ), "The carried object."),
        Section("path", (
            Key("kind", Choice(("s-curve", "line")), "s-curve", "The object's path."),
            Key("length", POSITIVE, 5.0, "Path length.", "m"),
            Key("bend", Number(), 0.6, "S-curve: largest angle off the start direction.", "rad"),
            Key("turn", Number(), 0.5 * math.pi, "Heading change of the object over the path.",
                "rad"),
            Key("speed", POSITIVE, 0.25, "Cruise speed.", "m/s"),
            Key("accel", POSITIVE, 0.25, "Peak acceleration.", "m/s^2"),
        ), "The object's path, rest to rest."),
        Section("coordinator", (
            Key("mode", Choice(("decentralised", "centralised")), "decentralised",
                "One task-space tracker per robot, or one QP over all robots."),
            Key("slowing", Flag(), True, "Slow the object's timing law near a robot's limit."),
            Key("consistency", FRACTION, 0.9, "Decentralised: beta_max, the weight of the "
                "rigid-fit feedback."),
        ), "How the robots are coordinated."),
        Section("sim", (
            DT.with_default(0.01),
            Key("duration", POSITIVE, None, "Simulated time (unset: until the slowed timing "
                "law ends, then `settle`).", "s"),
            Key("settle", POSITIVE, 2.0, "Time simulated after the timing law has ended.", "s"),
            Key("initial_error", NON_NEGATIVE, 0.0, "Move each base this far at the start, in a "
                "fan of directions.", "m"),
            PLANT,
            *PERTURBATIONS,
        ), "Simulation, sensing and perturbations; per-robot keys take one value for every "
           "robot or a list of one per robot."),
        COLLISIONS,
        PHYSICS,
    ),
    "Several robots carry one object along a path.",
)  # fmt: skip

#: Every kind of experiment, in the order kind detection prefers them.
SCHEMAS = {schema.kind: schema for schema in (SCENARIO, TRACK, TEAM)}
KINDS = tuple(SCHEMAS)

# ----------------------------------------------------------------------------- sweep
SWEEP = Section(
    "sweep",
    (
        Key("samples", Integer(low=1), 1, "Runs per grid point."),
        Key("seed", Integer(low=0), 0, "Seed of the random draws and of each run's `sim.seed`."),
    ),
    "The sweep itself; `[experiment]` holds the base experiment's tables, `[grid]` lists of "
    "values and `[random]` `[low, high]` ranges, both by dotted key.",
)
SWEEP_SECTIONS = ("sweep", "experiment", "grid", "random")
