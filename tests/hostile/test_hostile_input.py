"""Hostile input: mutated URDFs, experiment and sweep files, and bad API values.

Every case must end in a valid object or a :class:`WmmError` with a message: never another
exception, never a hang. The counts of cases and outcomes are printed at the end of the run.
Examples are derandomised (the same cases on every CI run); ``WMM_HOSTILE_SCALE`` scales their
number and ``WMM_HOSTILE_RANDOM=1`` draws fresh ones, for a longer campaign.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from _hostile import CASES, SCALE, examples, no_hang
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from controllers.sliding_mode import SlidingModeGains
from wmm_pin import WMM, Command, DiffDriveBase, State, WheelEncoder, WmmError, urdf_path
from wmm_pin.experiments import Experiment, experiment_from_dict, load_experiment, run_experiment
from wmm_pin.experiments.sweep_file import load_sweep
from wmm_pin.kinematics import ee_position
from wmm_pin.sim import SimOptions
from wmm_pin.trajectory import MotionLimits

SETTINGS = {
    "deadline": None,
    "derandomize": os.environ.get("WMM_HOSTILE_RANDOM") != "1",
    "database": None,
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
}

URDFS = {name: urdf_path(name).read_text() for name in ("paper_wmm", "spatial_wmm")}
EE = {"paper_wmm": "ee_link", "spatial_wmm": "tool"}
NUMBER = re.compile(r"-?\d+(\.\d+)?(e-?\d+)?")
ATTRIBUTE = re.compile(r'(name|link|type)="([^"]*)"')
ELEMENT = re.compile(r"<(joint|link)\b.*?</\1>", re.S)
HOSTILE_NUMBERS = ["nan", "NaN", "inf", "-inf", "-1", "-0.04", "0", "1e309", "1e-320", "",
                   "abc", "1 2", "0x10", "1e", "--1", "9" * 400, "+", "1,5"]  # fmt: skip
GARBAGE = ["<", ">", "&", "&amp;", '"', "'", "<!--", "]]>", "<link/>", "<joint/>", "\x00",
           "<robot>", "</robot>", "<link name='base_link'/>", "\u00e9", "<?xml?>",
           '<joint name="j" type="fixed"><parent link="base_link"/><child link="base_link"/>'
           "</joint>"]  # fmt: skip
NAMES = ["base_link", "left_wheel", "right_wheel", "link1", "link2", "ee_link", "tool",
         "nowhere", "", "base_link ", "arm_mount"]  # fmt: skip


@st.composite
def mutated_urdf(draw):
    """A shipped URDF with one to three mutations (text, numbers, names, elements)."""
    name = draw(st.sampled_from(sorted(URDFS)))
    text = URDFS[name]
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["truncate", "delete", "insert", "number", "attribute",
                                   "duplicate", "remove", "swap"]))  # fmt: skip
        if op == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        elif op == "delete":
            i = draw(st.integers(0, len(text)))
            text = text[:i] + text[i + draw(st.integers(1, 40)) :]
        elif op == "insert":
            i = draw(st.integers(0, len(text)))
            text = text[:i] + draw(st.sampled_from(GARBAGE)) + text[i:]
        elif op == "number":
            spans = [m.span() for m in NUMBER.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                text = text[:a] + draw(st.sampled_from(HOSTILE_NUMBERS)) + text[b:]
        elif op == "attribute":
            spans = [m.span(2) for m in ATTRIBUTE.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                types = ["revolute", "continuous", "planar", "floating", "prismatic", "weird"]
                value = draw(st.sampled_from(NAMES + types))
                text = text[:a] + value + text[b:]
        elif op in ("duplicate", "remove"):
            spans = [m.span() for m in ELEMENT.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                text = text[:b] + text[a:b] + text[b:] if op == "duplicate" else text[:a] + text[b:]
        else:  # swap a joint's parent and child
            joints = list(re.finditer(r'<parent link="([^"]*)"/>\s*<child link="([^"]*)"/>', text))
            if joints:
                m = draw(st.sampled_from(joints))
                swapped = f'<parent link="{m.group(2)}"/>\n    <child link="{m.group(1)}"/>'
                text = text[: m.start()] + swapped + text[m.end() :]
    ee = draw(st.sampled_from([None, EE[name], "nowhere"]))
    return text, ee


def check_robot(robot: WMM) -> None:
    """What a valid model guarantees."""
    base = robot.base
    assert base.wheel_radius > 0 and base.half_track > 0 and base.max_wheel_speed > 0
    assert math.isfinite(base.wheel_radius) and math.isfinite(base.half_track)
    assert np.all(robot.q_lower <= robot.q_upper) and np.all(robot.qdot_max > 0)
    assert robot.model.nv == 3 + robot.n_arm
    assert np.all(np.isfinite(ee_position(robot, robot.neutral_state())))


def outcome_of(call, counts: Counter) -> None:
    """Run ``call``; count ``"valid"`` or the WmmError's class; anything else fails the test."""
    try:
        with no_hang():
            call()
    except WmmError as exc:
        assert str(exc).strip(), f"{type(exc).__name__} without a message"
        counts[type(exc).__name__] += 1
    else:
        counts["valid"] += 1


def run_suite(name: str, strategy, check, count: int) -> Counter:
    counts = CASES.setdefault(name, Counter())
    start = sum(counts.values())

    @settings(max_examples=examples(count), **SETTINGS)
    @given(strategy)
    def property_(case):
        outcome_of(lambda: check(case), counts)

    property_()
    tried = sum(counts.values()) - start
    # (a long campaign can exhaust a small strategy: hypothesis does not repeat a case)
    assert tried >= 0.8 * examples(count) or SCALE != 1, f"only {tried} cases generated"
    return counts


# ----------------------------------------------------------------------------- URDF
def test_mutated_urdfs():
    def check(case):
        text, ee = case
        check_robot(WMM.from_urdf_string(text, ee))

    counts = run_suite("urdf", mutated_urdf(), check, 900)
    assert counts["valid"] > 0 and counts["InvalidURDF"] > 0


def test_inspect_answers_every_well_formed_urdf(tmp_path_factory):
    """``wmm inspect`` reports on any URDF that parses and builds; only a malformed one raises."""
    from wmm_pin.errors import InvalidURDF
    from wmm_pin.inspection import inspect_urdf

    folder = tmp_path_factory.mktemp("inspect")

    def check(case):
        path = folder / "robot.urdf"
        path.write_text(case[0])
        try:
            report = inspect_urdf(path)
        except InvalidURDF as exc:  # malformed: not XML, not a tree, refused by Pinocchio
            assert "not yet a usable" not in str(exc)
            raise
        assert "\nstatus      " in report

    counts = run_suite("inspect", mutated_urdf(), check, 300)
    assert counts["valid"] > 0 and counts["InvalidURDF"] > 0
    assert set(counts) <= {"valid", "InvalidURDF", "URDFNotFound"}


@st.composite
def mutated_bytes(draw):
    data = URDFS["paper_wmm"].encode()
    i = draw(st.integers(0, len(data)))
    return data[:i] + draw(st.sampled_from([b"", b"\xff\xfe", b"\x00", b"\xc3"])) + data[i:]


def test_urdf_files_with_bad_bytes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("urdf")

    def check(data):
        path = folder / "robot.urdf"
        path.write_bytes(data)
        check_robot(WMM.from_urdf(path, "ee_link"))

    run_suite("urdf-bytes", mutated_bytes(), check, 100)


# ----------------------------------------------------------------------------- experiment files
EXPERIMENTS = [
    '[scenario]\nname = "2"\ninitial_error = [-0.2, -0.6, 0.0]\n'
    "[limits]\nv_max = 0.5\na_max = 0.5\n[gains]\ngamma_x = 1.5\ngamma_y = 6.0\n"
    "[sim]\ndt = 0.002\nduration = 12.0\ndisturbance = [0.01, 0.02]\nseed = 1\n"
    "slip = 0.05\ncontrol_period = 0.004\nodometry_ticks = 2048\n",
    f'[robot]\nurdf = "{urdf_path("spatial_wmm")}"\nee_frame = "tool"\nhalf_track = 0.05\n'
    "[start]\nee = [0.9, 0.0]\nphi = 0.0\nq = [0.0, 0.3, -0.5, 0.0]\n"
    "[goal]\nee = [3.0, 1.5]\nphi = 0.5\nq = [0.4, -0.2, 0.6, 1.0]\n"
    '[sim]\ndt = 0.002\npose_noise = [0.001, 0.001, 0.0]\ndisturbance_kind = "sine"\n',
]
TOML_VALUES = ["nan", "inf", "-inf", "-1", "0", "1e400", "1e-300", '"x"', "true", "[]", "{}",
               "[1, 2]", "-0.0", "99999999999999999999", "1e308", "0.5", '"1"', "[nan, 1, 2]",
               '"paper"', "3"]  # fmt: skip
TOML_NUMBER = re.compile(r"(?<![\w.])-?\d+(\.\d+)?(e-?\d+)?(?![\w.])")
TOML_LINE_VALUE = re.compile(r"= (.*)$", re.M)
SIM_KEYS = ["dt", "duration", "slip", "slip_spread", "control_period", "sensing_delay",
            "encoder_noise", "disturbance_period", "joint_rate_limit", "wheel_speed_limit",
            "odometry_ticks", "seed", "disturbance_kind", "extra"]  # fmt: skip


@st.composite
def mutated_experiment(draw):
    text = draw(st.sampled_from(EXPERIMENTS))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["truncate", "delete", "number", "value", "line", "add"]))
        if op == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        elif op == "delete":
            i = draw(st.integers(0, len(text)))
            text = text[:i] + text[i + draw(st.integers(1, 20)) :]
        elif op in ("number", "value"):
            pattern = TOML_NUMBER if op == "number" else TOML_LINE_VALUE
            spans = [m.span(0 if op == "number" else 1) for m in pattern.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                text = text[:a] + draw(st.sampled_from(TOML_VALUES)) + text[b:]
        elif op == "line":
            lines = text.splitlines()
            if lines:
                del lines[draw(st.integers(0, len(lines) - 1))]
            text = "\n".join(lines) + "\n"
        else:
            text += (
                f"[sim]\n{draw(st.sampled_from(SIM_KEYS))} = {draw(st.sampled_from(TOML_VALUES))}\n"
            )
    return text


def short_run(exp: Experiment) -> None:
    """Plan, build and simulate a few steps (a mutated duration would make CI slow)."""
    run_experiment(exp.updated({"sim.duration": min(exp.get("sim.duration") or math.inf, 0.02)}))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # overflows on the way to an error
def test_mutated_experiment_files():
    folder = Path(tempfile.mkdtemp())

    def check(text):
        path = folder / "exp.toml"
        path.write_text(text)
        short_run(load_experiment(path))

    counts = run_suite("experiment", mutated_experiment(), check, 450)
    assert counts["valid"] > 0 and counts["InvalidParameter"] > 0


@st.composite
def mutated_sweep(draw):
    base = ('[sweep]\nsamples = 2\nseed = 3\n[experiment.scenario]\nname = "2"\n'
            "[experiment.sim]\ndt = 0.002\n"
            '[grid]\n"gains.gamma_y" = [4.0, 6.0]\n'
            '[random]\n"sim.disturbance" = [[0.0, 0.05], [0.0, 0.1]]\n')  # fmt: skip
    text = base
    op = draw(st.sampled_from(["number", "value", "truncate", "key"]))
    if op == "truncate":
        text = text[: draw(st.integers(0, len(text)))]
    elif op == "key":
        key = draw(st.sampled_from(['"sim.slip"', '"gains.nope"', '"."', '"sim"', "samples",
                                    '"scenario.initial_error"', '"robot.urdf"']))  # fmt: skip
        table = draw(st.sampled_from(["grid", "random", "sweep"]))
        text += f"[{table}.x]\n" if key == '"."' else ""
        text = text.replace(
            f"[{table}]\n", f"[{table}]\n{key} = {draw(st.sampled_from(TOML_VALUES))}\n"
        )
    else:
        pattern = TOML_NUMBER if op == "number" else TOML_LINE_VALUE
        spans = [m.span(0 if op == "number" else 1) for m in pattern.finditer(text)]
        a, b = draw(st.sampled_from(spans))
        text = text[:a] + draw(st.sampled_from(TOML_VALUES)) + text[b:]
    return text


def test_mutated_sweep_files():
    folder = Path(tempfile.mkdtemp())

    def check(text):
        path = folder / "sweep.toml"
        path.write_text(text)
        load_sweep(path)

    run_suite("sweep-file", mutated_sweep(), check, 250)


# ----------------------------------------------------------------------------- Python API values
ANY_VALUE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**20), 10**20),
    st.text(max_size=5),
    st.none(),
    st.booleans(),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.just(np.nan),
    st.just(np.array([1.0, np.inf])),
)
SIM_FIELDS = ["encoder", "disturbance", "disturbance_period", "pose_noise", "seed",
              "saturate_wheels", "disturbance_kind", "disturbance_frequency", "joint_disturbance",
              "slip", "slip_spread", "encoder_noise", "wheel_speed_limit", "joint_rate_limit",
              "control_period", "sensing_delay"]  # fmt: skip
GAIN_FIELDS = [f for f in SlidingModeGains.__dataclass_fields__]
LIMIT_FIELDS = [f for f in MotionLimits.__dataclass_fields__]


@st.composite
def api_call(draw):
    target = draw(st.sampled_from(["base", "encoder", "state", "command", "sim", "gains",
                                   "limits", "paper", "experiment"]))  # fmt: skip
    values = draw(st.lists(ANY_VALUE, min_size=4, max_size=4))
    if target == "sim":
        return target, {draw(st.sampled_from(SIM_FIELDS)): values[0]}
    if target == "gains":
        return target, {draw(st.sampled_from(GAIN_FIELDS)): values[0]}
    if target == "limits":
        return target, {draw(st.sampled_from(LIMIT_FIELDS)): values[0]}
    if target == "paper":
        key = draw(st.sampled_from(["wheel_radius", "half_track", "max_wheel_speed"]))
        return target, {key: values[0]}
    if target == "experiment":
        section = draw(st.sampled_from(["sim", "gains", "limits", "scenario", "robot", "start"]))
        key = draw(st.sampled_from(SIM_KEYS + ["name", "initial_error", "urdf", "ee", "q"]))
        return target, {section: {key: values[0]}}
    return target, values


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_api_values(paper_robot):
    def check(case):
        target, values = case
        if target == "base":
            DiffDriveBase(*values[:3])
        elif target == "encoder":
            WheelEncoder(values[0])
        elif target == "state":
            paper_robot.check_state(State(*values))
        elif target == "command":
            Command(*values[:3])
        elif target == "sim":
            SimOptions(**values)
        elif target == "gains":
            SlidingModeGains(**values)
        elif target == "limits":
            MotionLimits(**values)
        elif target == "paper":
            check_robot(WMM.paper(**values))
        else:
            short_run(experiment_from_dict(values))

    run_suite("api", api_call(), check, 700)


@pytest.fixture(scope="module")
def paper_robot():
    return WMM.paper()


# ----------------------------------------------------------------------------- team files
TEAM_FILE = Path(__file__).parents[2] / "examples" / "team_halved_wheels.toml"
TEAM_VALUES = TOML_VALUES + ['"bar"', '"table"', '"line"', '"centralised"', "1", "[0.0, 0.0]"]


@st.composite
def mutated_team(draw):
    # the shipped team file with the project's own compact arm (no example-robot-data meshes)
    text = TEAM_FILE.read_text().replace('arm = "panda"', 'arm = "compact_arm"')
    for _ in range(draw(st.integers(1, 2))):
        op = draw(st.sampled_from(["number", "value", "line", "truncate"]))
        if op == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        elif op == "line":
            lines = text.splitlines()
            if lines:
                del lines[draw(st.integers(0, len(lines) - 1))]
            text = "\n".join(lines) + "\n"
        else:
            pattern = TOML_NUMBER if op == "number" else TOML_LINE_VALUE
            spans = [m.span(0 if op == "number" else 1) for m in pattern.finditer(text)]
            if spans:
                a, b = draw(st.sampled_from(spans))
                text = text[:a] + draw(st.sampled_from(TEAM_VALUES)) + text[b:]
    return text


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_mutated_team_files():
    """Team experiment files (robots, payload and its grasps, path, coordinator), built."""
    from wmm_pin.experiments.team import build_team

    folder = Path(tempfile.mkdtemp())

    def check(text):
        path = folder / "team.toml"
        path.write_text(text)
        build_team(load_experiment(path, "team"))

    counts = run_suite("team-file", mutated_team(), check, 200)
    assert counts["valid"] > 0
