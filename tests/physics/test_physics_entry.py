"""Choosing the MuJoCo plant from every entry point, its errors, where MuJoCo is imported."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from wmm_pin.errors import InvalidParameter
from wmm_pin.experiments import experiment_from_dict
from wmm_pin.experiments.plants import physics_options
from wmm_pin.physics import PhysicsOptions

ROOT = Path(__file__).resolve().parents[2]
#: The only library modules that import MuJoCo (the physics plant's own).
MUJOCO_MODULES = {
    "wmm_pin/physics/model.py",
    "wmm_pin/physics/arm_shapes.py",  # the arm's collision shapes in the model
    "wmm_pin/physics/collision_bits.py",  # who touches whom in a world
    "wmm_pin/physics/world.py",
    "wmm_pin/physics/plant.py",
    "wmm_pin/physics/warnings_log.py",  # MuJoCo's warning handler, shared by model and world
}


def test_mujoco_is_imported_by_the_physics_modules_only():
    for package in ("wmm_pin", "controllers", "multi"):
        for path in (ROOT / package).rglob("*.py"):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
            names |= {
                n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
            }
            if any(name.split(".")[0] == "mujoco" for name in names):
                assert str(path.relative_to(ROOT)) in MUJOCO_MODULES, path


def test_the_library_imports_without_mujoco():
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "import wmm_pin.physics, wmm_pin.experiments, multi, wmm_pin.cli\n"
        "from wmm_pin.experiments import experiment_from_dict, run_experiment\n"
        "exp = experiment_from_dict({'sim': {'plant': 'mujoco'}}, 'scenario')\n"
        "try:\n"
        "    run_experiment(exp)\n"
        "except Exception as exc:\n"
        "    print(type(exc).__name__, exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("PhysicsNotInstalled")
    assert "pip install 'wmm-pin[physics]'" in out.stdout


@pytest.mark.parametrize("command", [["scenario", "2"], ["track"], ["team", "--robots", "2"]])
def test_without_mujoco_the_cli_says_how_to_install_it(command):
    code = (
        "import sys; sys.modules['mujoco'] = None\nfrom wmm_pin.cli import main\nsys.exit(main())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, *command, "--plant", "mujoco"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wmm: error: the MuJoCo plant needs")
    assert "Traceback" not in out.stderr


def test_wmm_run_takes_the_plant_from_the_file_or_the_flag(tmp_path):
    from wmm_pin.cli import main

    path = tmp_path / "run.toml"
    path.write_text('kind = "scenario"\n[sim]\nplant = "mujoco"\nduration = 0.2\n')
    assert main(["run", str(path), "--json", str(tmp_path / "m.json")]) == 0
    assert "peak_wheel_torque_nm" in (tmp_path / "m.json").read_text()
    assert main(["run", str(path), "--plant", "kinematic", "--json", str(tmp_path / "k.json")]) == 0
    assert "peak_wheel_torque_nm" not in (tmp_path / "k.json").read_text()


def test_the_kinematic_plant_s_perturbations_are_refused_by_name(capsys):
    from wmm_pin.cli import main

    assert main(["scenario", "2", "--plant", "mujoco", "--slip", "0.1"]) == 2
    assert "--slip" in capsys.readouterr().err
    with pytest.raises(InvalidParameter, match=r"sim\.disturbance\[1\]"):
        experiment_from_dict(
            {"sim": {"plant": "mujoco", "disturbance": [[0, 0], [0.1, 0.1], [0, 0]]}}, "team"
        )


@pytest.mark.parametrize(
    ("tables", "field"),
    [
        ({"physics": {"friction": -1.0}}, "physics.friction"),
        ({"physics": {"timestep": 0.002}}, "physics.timestep"),
        ({"physics": {"arm_servo": "torque"}}, "physics.arm_servo"),
        ({"physics": {"contact_time_constant": 1e-4}}, "physics.contact_time_constant"),
        ({"physics": {"frction": 1.0}}, "physics.frction"),
        ({"physics": {"casters": [[0.2, 0.1]]}}, "physics.casters[0]"),
        ({"physics": {"casters": [[0.2, 0.1, 0.03], [0.2, -0.1, -0.03]]}}, "physics.casters[1]"),
        ({"physics": {"casters": []}}, "physics.casters"),
        ({"sim": {"plant": "bullet"}}, "sim.plant"),
        ({"sim": {"plant": "mujoco", "dt": 0.0015}}, "sim.dt"),
    ],
)
def test_bad_physics_values_name_their_key(tables, field):
    with pytest.raises(InvalidParameter) as caught:
        experiment_from_dict(tables, "scenario")
    assert caught.value.field == field


def test_the_physics_table_is_the_options_dataclass():
    from dataclasses import fields

    from wmm_pin.experiments.schema import PHYSICS

    assert PHYSICS.names == tuple(f.name for f in fields(PhysicsOptions))
    for key in PHYSICS.keys:
        assert key.default == getattr(PhysicsOptions(), key.name)
    casters = [[0.2, 0.1, 0.03], [-0.2, 0, 0.03]]
    exp = experiment_from_dict({"sim": {"plant": "mujoco"}, "physics": {"casters": casters}})
    assert physics_options(exp).casters == ((0.2, 0.1, 0.03), (-0.2, 0.0, 0.03))


def test_a_physics_table_without_the_mujoco_plant_is_refused_not_ignored(tmp_path, capsys):
    """A ``[physics]`` table in a kinematic run changed nothing and said nothing. It is refused
    in a file; a plant chosen by ``--plant`` or varied by a sweep leaves it out of the runs that
    do not use it."""
    from wmm_pin.cli import main
    from wmm_pin.experiments.sweep_file import sweep_from_tables

    tables = {"scenario": {"name": "2"}, "sim": {"duration": 0.05}, "physics": {"friction": 0.7}}
    with pytest.raises(InvalidParameter) as caught:
        experiment_from_dict(tables, "scenario")
    assert caught.value.field == "physics" and "'kinematic'" in caught.value.reason
    path = tmp_path / "run.toml"
    path.write_text('[sim]\nplant = "mujoco"\nduration = 0.05\n[physics]\nfriction = 0.7\n')
    assert main(["run", str(path), "--plant", "kinematic", "--json", str(tmp_path / "k.json")]) == 0
    assert "peak_wheel_torque_nm" not in (tmp_path / "k.json").read_text()
    grid = {"sim.plant": ["kinematic", "mujoco"]}
    sweep = sweep_from_tables({"experiment": tables, "grid": grid})
    plants = {run.experiment["sim"]["plant"]: run.experiment for run in sweep.runs}
    assert "physics" not in plants["kinematic"] and plants["mujoco"]["physics"] == {"friction": 0.7}
    with pytest.raises(InvalidParameter, match="physics"):  # the plant not varied: the file's error
        sweep_from_tables({"experiment": tables, "grid": {"sim.dt": [0.001, 0.002]}})


def test_a_plant_chosen_by_flag_or_sweep_applies_before_the_check(tmp_path, capsys):
    """Found by the review: ``wmm track --config F --plant kinematic`` and ``wmm team`` refused
    the file's [physics] (only ``wmm run`` dropped it); ``wmm run F --plant mujoco`` refused a
    file of [physics] without a plant; a sweep across plants no longer found relative file names
    (the base failed its check) and kept physics values among its kinematic runs' parameters."""
    from wmm_pin.cli import main
    from wmm_pin.experiments import load_experiment
    from wmm_pin.experiments.sweep_file import load_sweep

    track = tmp_path / "track.toml"
    track.write_text('[sim]\nplant = "mujoco"\nduration = 0.05\n[physics]\nfriction = 0.7\n')
    code = main(
        [
            "track",
            "--config",
            str(track),
            "--plant",
            "kinematic",
            "--json",
            str(tmp_path / "t.json"),
        ]
    )
    assert code == 0 and "peak_wheel_torque_nm" not in (tmp_path / "t.json").read_text()
    bare = tmp_path / "bare.toml"
    bare.write_text('[scenario]\nname = "2"\n[physics]\nfriction = 0.7\n')
    with pytest.raises(InvalidParameter, match="^physics: "):
        load_experiment(bare)
    exp = load_experiment(bare, plant="mujoco")
    assert exp.get("sim.plant") == "mujoco" and physics_options(exp).friction == 0.7
    assert load_experiment(bare, plant="kinematic").has_section("physics") is False
    bad = tmp_path / "bad.toml"
    bad.write_text("sim = 3\n")  # a [sim] that is no table is still named, not replaced
    with pytest.raises(InvalidParameter, match="^sim: expected a table"):
        load_experiment(bad, plant="kinematic")
    (tmp_path / "myrobot.urdf").write_text("<robot/>")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        '[experiment]\nkind = "track"\n[experiment.robot]\nurdf = "myrobot.urdf"\n'
        "[experiment.physics]\nfriction = 0.7\n"
        '[grid]\n"sim.plant" = ["kinematic", "mujoco"]\n"physics.friction" = [0.5, 0.9]\n'
    )
    runs = load_sweep(sweep).runs
    assert {r.experiment["robot"]["urdf"] for r in runs} == {str(tmp_path / "myrobot.urdf")}
    kinematic = [r for r in runs if r.experiment["sim"]["plant"] == "kinematic"]
    assert len(kinematic) == 2 and all("physics.friction" not in r.params for r in kinematic)
    assert all("physics" not in r.experiment for r in kinematic)
