"""The experiment schema: every key checked and named, unknown names listed, kinds, docs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from controllers.sliding_mode import SlidingModeGains
from controllers.task_space_gains import TaskSpaceGains
from wmm_pin import InvalidParameter, urdf_path
from wmm_pin.errors import InvalidTeam
from wmm_pin.experiments import SCHEMAS, experiment_from_dict, load_experiment
from wmm_pin.experiments.docs import schema_markdown
from wmm_pin.experiments.schema import REQUIRED, Key
from wmm_pin.experiments.sweep_file import sweep_from_tables
from wmm_pin.experiments.values import (
    Choice,
    Flag,
    Integer,
    Names,
    Number,
    NumberRows,
    Numbers,
    NumberTable,
    Text,
)
from wmm_pin.sim_options import SimOptions
from wmm_pin.trajectory import MotionLimits

ROOT = Path(__file__).resolve().parents[2]
#: A string that must never appear in an error message (it stands for a file's content).
SECRET = "zq-secret-zq"
EVERY_KEY = [
    (kind, section.name, key)
    for kind, schema in SCHEMAS.items()
    for section in schema.sections
    for key in section.keys
]
IDS = [f"{kind}:{section}.{key.name}" for kind, section, key in EVERY_KEY]


def wrong_value(key: Key) -> object:
    """A value of the wrong type for ``key``: a string, or a table for string keys."""
    if isinstance(key.type, Text | Choice):
        return {"x": SECRET}
    return SECRET


def tables_with(kind: str, section: str, key: str, value: object) -> dict:
    tables: dict = {"kind": kind, section: {key: value}}
    if section in ("start", "goal"):  # a posture needs all of its keys, and both postures
        posture = {"ee": [0.9, 0.0], "phi": 0.0, "q": [0.3, 0.2]}
        tables["start"] = {**posture, **tables.get("start", {})}
        tables["goal"] = {**posture, **tables.get("goal", {})}
    if section == "physics":  # a [physics] table sets up the MuJoCo plant, refused without it
        tables["sim"] = {"plant": "mujoco"}
    return tables


@pytest.mark.parametrize(("kind", "section", "key"), EVERY_KEY, ids=IDS)
def test_every_key_of_the_wrong_type_is_named_without_quoting_it(kind, section, key):
    with pytest.raises(InvalidParameter) as info:
        experiment_from_dict(tables_with(kind, section, key.name, wrong_value(key)))
    assert info.value.field == f"{section}.{key.name}"
    assert info.value.reason.startswith("expected ")
    assert SECRET not in str(info.value)


@pytest.mark.parametrize(("kind", "section", "key"), EVERY_KEY, ids=IDS)
def test_every_default_is_accepted_and_is_what_the_experiment_reads(kind, section, key):
    if key.default is REQUIRED:
        return
    exp = experiment_from_dict({"kind": kind})
    assert exp.get(f"{section}.{key.name}") == key.default
    if key.default is not None:
        given = experiment_from_dict(tables_with(kind, section, key.name, _toml(key.default)))
        assert given.get(f"{section}.{key.name}") == key.default


def _toml(value: object) -> object:
    return list(value) if isinstance(value, tuple) else value


@pytest.mark.parametrize("kind", SCHEMAS)
def test_unknown_sections_and_keys_list_the_valid_ones(kind):
    schema = SCHEMAS[kind]
    with pytest.raises(InvalidParameter) as info:
        experiment_from_dict({"kind": kind, "nope": {}})
    assert info.value.field == "nope"
    assert info.value.reason == f"unknown section; valid sections: {', '.join(schema.names)}"
    for section in schema.sections:
        with pytest.raises(InvalidParameter) as info:
            experiment_from_dict({"kind": kind, section.name: {"nope": 1}})
        assert info.value.field == f"{section.name}.nope"
        assert info.value.reason == f"unknown key; valid keys: {', '.join(section.names)}"


def test_team_files_raise_team_errors():
    with pytest.raises(InvalidTeam, match=r"^sim\.dt: must be positive, got -1$"):
        experiment_from_dict({"team": {}, "sim": {"dt": -1}})


@pytest.mark.parametrize(
    ("sim", "message"),
    [
        ({"dt": -1}, "sim.dt: must be positive, got -1"),
        ({"dt": 0}, "sim.dt: must be positive, got 0"),
        ({"dt": math.nan}, "sim.dt: must be finite, got nan"),
        ({"dt": math.inf}, "sim.dt: must be finite, got inf"),
        ({"slip": 1.0}, "sim.slip: must be >= 0 and < 1, got 1"),
        ({"slip": -0.1}, "sim.slip: must be >= 0 and < 1, got -0.1"),
        ({"sensing_delay": -0.001}, "sim.sensing_delay: must be >= 0, got -0.001"),
        ({"odometry_ticks": 0}, "sim.odometry_ticks: must be >= 1, got 0"),
        ({"odometry_ticks": 2048.0}, "sim.odometry_ticks: expected an integer, got 2048"),
        ({"seed": -1}, "sim.seed: must be >= 0, got -1"),
        ({"seed": True}, "sim.seed: expected an integer, got a boolean"),
        ({"disturbance": [0.1]}, "sim.disturbance: expected a list of 2 numbers, got a list of 1"),
        ({"disturbance": [0.1, -1]}, "sim.disturbance[1]: must be >= 0, got -1"),
        ({"pose_noise": [0, 0, "x"]}, "sim.pose_noise[2]: expected a number, got a string"),
        ({"disturbance_kind": "pink"}, "sim.disturbance_kind: not one of uniform, constant"),
        ({"saturate_wheels": 1}, "sim.saturate_wheels: expected true or false, got 1"),
        ({"control_period": 0.0035}, "sim.control_period: 0.0035 s is not a whole number"),
        ({"slip": 0.5, "slip_spread": 0.5}, "sim.slip: slip + slip_spread must stay below 1"),
        ({"encoder_noise": 0.01}, "sim.encoder_noise: needs an encoder"),
    ],
)
def test_ranges_and_cross_checks_name_the_key(sim, message):
    with pytest.raises(InvalidParameter) as info:
        experiment_from_dict({"sim": sim})
    assert str(info.value).startswith(message)


@pytest.mark.parametrize(
    ("tables", "message"),
    [
        ({"robot": {"urdf": "x.urdf", "arm": "panda"}}, "robot.arm: not with robot.urdf"),
        ({"robot": {"base": "b.urdf"}}, "robot.base: not with the paper's robot"),
        ({"robot": {"mount": [0, 0, 0, 0, 0]}}, "robot.mount: expected a list of 6 numbers"),
        ({"robot": {"locked": {"j": "x"}}}, "robot.locked.j: expected a number, got a string"),
        ({"scenario": {"name": "3"}}, "scenario.name: not one of 1, 2"),
        ({"scenario": {"name": 2}, "start": {}}, "start.ee: missing"),
        ({"start": {"ee": [0, 0], "phi": 0, "q": [0, 0]}}, "goal: missing"),
        ({"gains": {"gamma_x": -1.0}}, "gains.gamma_x"),
        ({"limits": {"wheel_speed_fraction": 2.0}}, "limits.wheel_speed_fraction: must be at"),
        ({"kind": "track", "gains": {"surface": 0.0}}, "gains.surface: must be a positive"),
        ({"kind": "track", "path": {"speed": 0}}, "path.speed: must be positive, got 0"),
        ({"team": {"robots": 65}}, "team.robots: must be from 2 to 64, got 65"),
        ({"team": {"arm": ["panda", "ur5"]}}, "team.arm: 2 values listed for 3 robots"),
        ({"coordinator": {"consistency": 1.0}}, "coordinator.consistency: must be >= 0 and < 1"),
        ({"kind": "robot"}, "kind: not one of scenario, track, team"),
        ({"team": {}, "scenario": {}}, "kind: the sections are of a team and of a scenario"),
        ({"sim": SECRET}, "sim: expected a table"),
    ],
)
def test_other_errors_name_the_key(tables, message):
    with pytest.raises(InvalidParameter) as info:
        experiment_from_dict(tables)
    assert str(info.value).startswith(message)
    assert SECRET not in str(info.value)


def test_the_kind_comes_from_the_key_or_the_sections():
    assert experiment_from_dict({}).kind == "scenario"
    assert experiment_from_dict({"sim": {"dt": 0.01}}).kind == "scenario"
    assert experiment_from_dict({"path": {"kind": "line"}}).kind == "track"
    assert experiment_from_dict({"payload": {"kind": "bar"}, "path": {}}).kind == "team"
    assert experiment_from_dict({"kind": "team", "sim": {"dt": 0.02}}).kind == "team"
    assert experiment_from_dict({}, "track").kind == "track"
    with pytest.raises(InvalidParameter, match="^kind: a team experiment where a track one"):
        experiment_from_dict({"kind": "team"}, "track")


def test_perturbation_defaults_are_the_sim_options_defaults():
    # the plant's own defaults, independent of the schema
    options = SimOptions()
    exp = experiment_from_dict({})
    for f in dataclasses.fields(SimOptions):
        if f.name != "encoder":
            assert exp.get(f"sim.{f.name}") == getattr(options, f.name), f.name
    assert exp.get("sim.odometry_ticks") is None and options.encoder is None


@pytest.mark.parametrize(
    ("kind", "section", "cls"),
    [
        ("scenario", "gains", SlidingModeGains),
        ("scenario", "limits", MotionLimits),
        ("track", "gains", TaskSpaceGains),
    ],
)
def test_dataclass_sections_are_the_dataclass_fields(kind, section, cls):
    keys = SCHEMAS[kind].section(section).keys
    assert [k.name for k in keys] == [f.name for f in dataclasses.fields(cls)]
    assert [k.default for k in keys] == [f.default for f in dataclasses.fields(cls)]
    assert all(k.doc.strip(".") for k in keys)


def test_relative_files_are_found_in_the_file_folder(tmp_path):
    folder = tmp_path / "exp"
    folder.mkdir()
    (folder / "robot.urdf").write_text(urdf_path("spatial_wmm").read_text())
    (folder / "exp.toml").write_text('[robot]\nurdf = "robot.urdf"\nee_frame = "tool"\n')
    exp = load_experiment(folder / "exp.toml")
    assert Path(exp.get("robot.urdf")) == folder / "robot.urdf"
    # a name that is not a file there stays as written (an example-robot-data robot)
    (folder / "named.toml").write_text('kind = "track"\n[robot]\nurdf = "tiago"\n')
    assert load_experiment(folder / "named.toml").get("robot.urdf") == "tiago"


def test_tables_round_trip_and_updates_are_checked():
    exp = experiment_from_dict({"scenario": {"name": 2}, "sim": {"disturbance": [0.1, 0.2]}})
    assert experiment_from_dict(exp.tables()) == exp
    assert exp.tables()["sim"]["disturbance"] == [0.1, 0.2]  # JSON data
    shorter = exp.updated({"sim.duration": 1.0, "sim.disturbance": None})
    assert shorter.get("sim.duration") == 1.0 and shorter.get("sim.disturbance") == (0.0, 0.0)
    assert not exp.given("sim.duration")  # the original is unchanged
    with pytest.raises(InvalidParameter, match=r"^--dt: must be positive"):
        exp.updated({"sim.dt": -1.0}, labels={"sim.dt": "--dt"})
    with pytest.raises(InvalidParameter, match=r"^sim\.nope: unknown key"):
        exp.updated({"sim.nope": 1})


def test_sweep_sections_are_checked_too():
    with pytest.raises(InvalidParameter, match=r"^sweep\.samples: must be >= 1, got 0"):
        sweep_from_tables({"sweep": {"samples": 0}})
    with pytest.raises(InvalidParameter, match=r"^sweep\.seeds: unknown key; valid keys: sam"):
        sweep_from_tables({"sweep": {"seeds": 1}})
    with pytest.raises(InvalidParameter, match=r"^gains\.gama: in run 0: unknown key"):
        sweep_from_tables({"grid": {"gains.gama": [1.0]}})


@pytest.mark.parametrize(
    "kind",
    [
        Number(),
        Integer(),
        Text(),
        Choice(("a",)),
        Flag(),
        Numbers(2),
        Names(2),
        NumberTable(),
        NumberRows(3),
    ],
)
def test_no_value_type_quotes_a_string_it_rejects(kind):
    for value in (SECRET, [SECRET], {"k": SECRET}, [[SECRET]], None):
        try:
            kind.check(value, "field")
        except InvalidParameter as exc:
            assert SECRET not in str(exc) and exc.field.startswith("field")


def test_the_reference_page_is_current():
    page = ROOT / "docs" / "experiments.md"
    assert page.read_text(encoding="utf-8") == schema_markdown(), "run docs/make_experiments.py"
    for schema in SCHEMAS.values():
        for section in schema.sections:
            for key in section.keys:
                assert f"| `{key.name}` |" in page.read_text(encoding="utf-8")
