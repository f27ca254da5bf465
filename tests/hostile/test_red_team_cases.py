"""The holes a red-team pass over the entry points found (2026-12-20), one test each.

Each test reproduces a case by hand and checks the named error (the field, one line from the
command line, no traceback) or the right result that replaces the crash, the hang, the
gigabytes or the silent wrong answer.
"""

from __future__ import annotations

import math
import os
import re
import struct

import numpy as np
import pytest
from _hostile import no_hang

from wmm_pin import WMM, WmmError, urdf_path
from wmm_pin.cli import main
from wmm_pin.errors import InvalidParameter, InvalidURDF, MeshRefused

SECRET = "SECRET-7f3a"


def wmm(capsys, *args: str) -> tuple[int, str, str]:
    try:
        code = main(list(args))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def one_error(err: str, start: str) -> None:
    assert err.count("\n") == 1 and err.startswith("wmm: error: " + start), err
    assert "Traceback" not in err and SECRET not in err


def stl(*triangles: tuple[float, ...]) -> bytes:
    """A binary STL of the triangles given (nine coordinates each)."""
    data = b"red team".ljust(80) + struct.pack("<I", len(triangles))
    for t in triangles:
        data += struct.pack("<12fH", 0, 0, 1, *t, 0)
    return data


TRIANGLE = (0, 0, 0, 0.1, 0, 0, 0, 0.1, 0)


def with_collision(geometry: str, link: str = "link2") -> str:
    text = urdf_path("paper_wmm").read_text()
    element = f"<collision><geometry>{geometry}</geometry></collision>"
    new = re.sub(rf'(<link name="{link}"\s*>)', r"\1" + element, text, count=1)
    assert new != text
    return new


# ----------------------------------------------------------------------------- perturbations
def test_a_held_draw_far_shorter_than_the_step_keeps_no_rows_and_is_refused():
    """``--disturbance-period 1e-9`` stored one row per skipped draw: a MemoryError traceback."""
    from wmm_pin.perturbations import MAX_DRAWS, disturbance

    signal = disturbance("uniform", [1.0], 1e-9, 1.0, np.random.default_rng(0))
    with no_hang(10), pytest.raises(InvalidParameter, match="^disturbance_period: 1e-09 s is"):
        for k in range(100):
            signal.sample(k * 1e-3, 1e-3)
    assert MAX_DRAWS * 1e-9 < 99e-3  # refused within the loop, not after it


def test_skipped_held_draws_are_the_generator_s_own_in_order():
    """Draws skipped in bulk are those drawn row by row: the value at t is the t / T-th draw."""
    from wmm_pin.perturbations import disturbance

    period, dt = 1e-5, 1e-3
    signal = disturbance("uniform", [2.0], period, 1.0, np.random.default_rng(5))
    got = [signal.sample(k * dt, dt)[0] for k in range(50)]
    draws = np.random.default_rng(5).uniform(0.0, 1.0, (50 * 100 + 256, 1))[:, 0]
    expected = [-2.0 + 4.0 * draws[round(k * dt / period)] for k in range(50)]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- physics
def test_a_physics_run_that_blows_up_is_a_named_error_not_a_reset(capfd, tmp_path, monkeypatch):
    """MuJoCo reset itself every step and the run exited 0 (figures of a robot at its start)."""
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    code = main(["scenario", "2", "--duration", "0.05", "--plant", "mujoco",
                 "--wheel-radius", "1e9", "--json", "-"])  # fmt: skip
    out, err = capfd.readouterr()
    assert code == 2 and "{" not in out and "WARNING" not in out + err
    one_error(err, "the physics simulation became unstable")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_a_settle_time_beyond_two_million_physics_steps_is_refused():
    """``physics.settle = 1e9`` reached ``mj_step`` as a C int: a TypeError traceback."""
    from wmm_pin.experiments import experiment_from_dict

    with pytest.raises(InvalidParameter, match="^physics.settle: must be at most 2000000"):
        experiment_from_dict({"scenario": {"name": "2"}, "physics": {"settle": 1e9}})


# ----------------------------------------------------------------------------- files read
def test_a_fifo_or_device_given_as_a_toml_file_is_refused_unread(tmp_path, capsys):
    """A fifo hung ``read_bytes`` for ever; ``/dev/zero`` read until a MemoryError."""
    from wmm_pin.scene import Scene

    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    with no_hang(5), pytest.raises(InvalidParameter, match="^scene: .*is not a regular file"):
        Scene.from_file(fifo)


def test_dev_zero_as_an_experiment_is_one_line(capsys):
    code, _, err = wmm(capsys, "run", "/dev/zero")
    assert code == 2
    one_error(err, "experiment: /dev/zero: is not a regular file")


@pytest.mark.parametrize("command", ["run", "track", "team"])
def test_an_empty_experiment_file_is_refused_not_run_with_the_defaults(tmp_path, capsys, command):
    """An empty file (the wrong one, a write that failed) ran Scenario 1 with exit 0."""
    empty = tmp_path / "experiment.toml"
    empty.write_text("# nothing here\n")
    args = [command, str(empty)] if command == "run" else [command, "--config", str(empty)]
    code, out, err = wmm(capsys, *args)
    assert code == 2 and not out
    one_error(err, "experiment: the file is empty: give its kind or a section")


@pytest.mark.parametrize(
    ("tables", "field"),
    [
        ({"sim": {f"dt\n{SECRET}": 1}}, "sim"),
        ({f"sim\n{SECRET}": {}}, "experiment"),
        ({"sim": {"k" * 5000: 1}}, "sim"),
        ({"robot": {"locked": {f"j\n{SECRET}": math.nan}}}, "robot.locked"),
    ],
)
def test_names_from_the_file_that_would_break_the_line_are_not_quoted(tables, field):
    """A key with a line break made a two-line error; a 200 kB key was printed whole."""
    from wmm_pin.experiments import experiment_from_dict

    with pytest.raises(InvalidParameter) as info:
        experiment_from_dict(tables)
    assert info.value.field == field and SECRET not in str(info.value)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_sweep_errors_do_not_quote_the_values_of_the_file():
    """``got 'SECRET...'``: a grid value or range of the file was in the message."""
    from wmm_pin.experiments.sweep_file import sweep_from_tables

    for tables in ({"grid": {"gains.gamma_y": SECRET}}, {"random": {"sim.slip": [[SECRET]]}},
                   {"grid": {f"a\n{SECRET}": [1]}}, {"grid": {f"a\n{SECRET}.b": [1]}}):  # fmt: skip
        with pytest.raises(InvalidParameter) as info:
            sweep_from_tables({"experiment": {"scenario": {"name": "2"}}, **tables})
        assert SECRET not in str(info.value) and "\n" not in str(info.value)


# ----------------------------------------------------------------------------- URDF values
def test_urdf_numbers_are_named_not_quoted():
    """``got '1 1 SECRET'``: the attribute's text was in the message."""
    text = with_collision(f'<box size="1 1 {SECRET}"/>')
    with pytest.raises(InvalidURDF, match="collision box size: not a number$") as info:
        WMM.from_urdf_string(text)
    assert SECRET not in str(info.value)


def test_a_negative_mass_is_refused_at_load():
    """It loaded; the physics model's servo gains came out negative: a ValueError traceback."""
    text = urdf_path("paper_wmm").read_text().replace('<mass value="0.6"/>', '<mass value="-1"/>')
    with pytest.raises(InvalidURDF, match="link 'link2' inertial mass: negative"):
        WMM.from_urdf_string(text)


def test_a_nan_inertial_origin_is_refused_without_cxx_noise(capfd):
    text = urdf_path("paper_wmm").read_text()
    text = text.replace('<origin xyz="0.20 0 0"/>\n      <mass', '<origin xyz="nan 0 0"/>\n<mass')
    assert 'xyz="nan 0 0"' in text
    with pytest.raises(InvalidURDF, match="link 'link2' inertial origin xyz: not finite"):
        WMM.from_urdf_string(text)
    assert capfd.readouterr().err == ""


# ----------------------------------------------------------------------------- collision shapes
@pytest.mark.parametrize(
    "geometry",
    ['<box size="-1 0.1 0.1"/>', '<cylinder radius="-0.1" length="0.2"/>',
     '<sphere radius="-0.05"/>', '<box size="1e300 1 1"/>'],
)  # fmt: skip
def test_collision_primitives_of_negative_or_absurd_size_are_refused(geometry):
    """A negative box gave wrong distances with exit 0; 1e300 made the QP fail."""
    from wmm_pin.collision_model import CollisionModel

    robot = WMM.from_urdf_string(with_collision(geometry))
    with pytest.raises(InvalidURDF, match="^collision shape 'link2_0': "):
        CollisionModel(robot)


def mesh_robot(tmp_path, data: bytes, scale: str = "1 1 1", name: str = "part.stl") -> WMM:
    (tmp_path / name).write_bytes(data)
    text = with_collision(f'<mesh filename="{name}" scale="{scale}"/>')
    (tmp_path / "robot.urdf").write_text(text)
    return WMM.from_urdf(tmp_path / "robot.urdf")


def test_a_mesh_without_a_hull_is_kept_as_its_triangles(tmp_path):
    """A one-triangle (or flat) mesh raised coal's ValueError: 'less than 4 points'."""
    import coal

    from wmm_pin.collision_model import CollisionModel

    model = CollisionModel(mesh_robot(tmp_path, stl(TRIANGLE)))
    shape = model.shapes[model.names.index("link2_0")]
    assert isinstance(shape, coal.BVHModelBase) and shape.num_vertices == 3
    box = coal.Box(0.2, 0.2, 0.2)  # the triangle's nearest point to a box 1 m along x
    result = coal.DistanceResult()
    far = coal.Transform3s(np.eye(3), np.array([1.1, 0.0, 0.0]))
    distance = coal.distance(shape, coal.Transform3s(), box, far, coal.DistanceRequest(), result)
    assert distance == pytest.approx(1.1 - 0.1 - 0.1, abs=1e-6)


@pytest.mark.parametrize(
    ("triangle", "scale"), [((math.nan,) * 9, "1 1 1"), (TRIANGLE, "1e300 1 1")]
)
def test_a_mesh_of_non_finite_or_huge_vertices_is_refused(tmp_path, triangle, scale):
    from wmm_pin.collision_model import CollisionModel

    robot = mesh_robot(tmp_path, stl(triangle), scale)
    with pytest.raises(InvalidURDF, match="^collision shape 'link2_0': "):
        CollisionModel(robot)


def test_a_mesh_the_loader_cannot_read_is_one_line_naming_it(tmp_path, capsys):
    """The message was the loader's seven lines: C++ file, function, assimp's words."""
    from wmm_pin.collision_model import CollisionModel

    robot = mesh_robot(tmp_path, b"", name="empty.stl")
    with pytest.raises(InvalidURDF, match="cannot read the mesh 'empty.stl'\\)$") as info:
        CollisionModel(robot)
    assert "\n" not in str(info.value) and "assimp" not in str(info.value)


def test_ply_meshes_are_refused_unread(tmp_path):
    """assimp's PLY reader hangs on a 70-byte header and segfaults on a face index too large."""
    from wmm_pin.meshes import mesh_file

    (tmp_path / "bomb.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 99999999999\nend_header\n"
    )
    with pytest.raises(MeshRefused, match="PLY meshes are not read"):
        mesh_file("bomb.ply", [tmp_path])


# ----------------------------------------------------------------------------- robots, QP, scene
def test_a_wheel_radius_that_overflows_the_qp_is_refused_by_name(capsys):
    """``--wheel-radius 1e-300``: an OSQPException traceback from the tracker's set-up."""
    from wmm_pin import DiffDriveBase

    with pytest.raises(InvalidParameter, match="^wheel_radius: must be at least 1e-06 m"):
        DiffDriveBase(1e-300, 0.1)
    code, _, err = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05",
                       "--wheel-radius", "1e-300")  # fmt: skip
    assert code == 2
    one_error(err, "robot.wheel_radius: must be at least 1e-06 m")


def test_a_qp_of_non_finite_data_is_refused_before_osqp_sees_it():
    import scipy.sparse as sparse

    from controllers.qp import FixedPatternQP

    P, A = sparse.csc_matrix(np.array([[math.inf]])), sparse.csc_matrix(np.array([[1.0]]))
    with pytest.raises(InvalidParameter, match="^qp: has non-finite entries"):
        FixedPatternQP(P, np.zeros(1), A, np.array([-1.0]), np.array([1.0]), {"verbose": False})


def test_obstacles_beyond_a_million_metres_are_refused():
    """A position of 1e300 overflowed the distances: RuntimeWarning, then non-finite figures."""
    from wmm_pin.scene import Scene

    table = {"shape": "box", "size": [0.4, 0.4, 1.0], "position": [1e300, 0.0, 0.5]}
    with pytest.raises(InvalidParameter, match=r"^obstacles\[0\].position: must be within 1e\+06"):
        Scene.from_tables([table])


def test_an_empty_package_dir_is_not_the_working_folder(capsys):
    code, out, err = wmm(capsys, "scenario", "2", "--duration", "0.05", "--package-dir", "")
    assert code == 2 and out == ""
    one_error(err, "--package-dir: is an empty path")


def test_the_summary_of_an_empty_scene_names_no_distance():
    """``min distance to ; collisions 0`` with one robot and no obstacle."""
    from wmm_pin.cli._report import _clearance

    assert _clearance({"collisions": 0}) == "; collisions 0"
    both = {"collisions": 1, "min_obstacle_distance_m": 0.5}
    assert _clearance(both) == "; min distance to obstacles 0.500 m; collisions 1"


def test_a_control_step_off_the_physics_step_names_the_physics_step(capsys):
    """``--plant mujoco --dt 0.0005`` said ``not a whole number of steps of dt = 0.001 s``: the
    0.001 s is the physics step, not dt."""
    code, _, err = wmm(capsys, "track", "--arm", "compact_arm", "--plant", "mujoco",
                       "--duration", "0.05", "--dt", "0.0005")  # fmt: skip
    assert code == 2
    one_error(err, "--dt: 0.0005 s is not a whole number of steps of physics.timestep = 0.001 s")


# ----------------------------------------------------------------------------- logs (red team 2)
def saved_log(tmp_path, capsys) -> dict[str, np.ndarray]:
    code, _, _ = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05",
                     "--log", str(tmp_path / "run.npz"))  # fmt: skip
    assert code == 0
    with np.load(tmp_path / "run.npz") as data:
        return {name: data[name] for name in data.files}


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("x", "array 'x' has the wrong shape or type"),
        ("wheel_angles", "array 'wheel_angles' has the wrong shape or type"),
        ("t", "its times do not increase"),
    ],
)
def test_a_log_of_wrong_columns_or_times_is_refused(tmp_path, capsys, case, message):
    """A 2-D ``x`` (ValueError) or a one-column ``wheel_angles`` (IndexError) were tracebacks
    of ``wmm view``; times running backwards or standing still animated with exit 0."""
    arrays = saved_log(tmp_path, capsys)
    if case == "t":
        arrays["t"] = arrays["t"][::-1].copy()
    elif case == "x":
        arrays["x"] = np.stack([arrays["x"], arrays["x"]], axis=1)
    else:
        arrays[case] = arrays[case][:, :1]
    np.savez(tmp_path / "bad.npz", **arrays)
    code, out, err = wmm(capsys, "view", str(tmp_path / "bad.npz"), "--html",
                         str(tmp_path / "bad.html"))  # fmt: skip
    assert code == 2 and out == "" and not (tmp_path / "bad.html").exists()
    one_error(err, "log: ")
    assert message in err


def test_a_log_beyond_the_viewers_float32_is_refused(tmp_path, capsys):
    """``x`` of 1e200 m: exit 0, a RuntimeWarning (overflow in the float32 cast) and a page whose
    robot stands at infinity."""
    arrays = saved_log(tmp_path, capsys)
    arrays["x"] = arrays["x"] + 1e200
    np.savez(tmp_path / "far.npz", **arrays)
    code, out, err = wmm(capsys, "view", str(tmp_path / "far.npz"), "--html",
                         str(tmp_path / "far.html"))  # fmt: skip
    assert code == 2 and out == "" and not (tmp_path / "far.html").exists()
    one_error(err, "logs[0]: has poses or joint positions beyond 1e+06 (m or rad)")


def test_a_fixed_camera_beyond_float32_is_refused(tmp_path, capsys):
    """``--camera fixed 1e300 0 0 0 0 0``: exit 0 and a page seen from infinity."""
    camera = ["--camera", "fixed", "1e300", "0", "0", "0", "0", "0"]
    code, _, err = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05", *camera,
                       "--html", str(tmp_path / "far.html"))  # fmt: skip
    assert code == 2 and not (tmp_path / "far.html").exists()
    one_error(err, "camera: fixed: X Y Z TX TY TZ must be within 1e+06 m")


def test_an_array_header_stating_more_than_the_file_holds_is_refused(tmp_path, capsys):
    """A 23 kB ``.npz`` whose ``x.npy`` header states 1e11 floats: numpy allocated 745 GiB before
    reading (a MemoryError traceback; a smaller claim took the memory on an overcommitting host).
    """
    import io
    import zipfile

    arrays = saved_log(tmp_path, capsys)
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**11,)}
    )
    with zipfile.ZipFile(tmp_path / "bad.npz", "w") as archive:
        for name, value in arrays.items():
            data = io.BytesIO()
            np.save(data, value)
            archive.writestr(f"{name}.npy", header.getvalue() + bytes(64) if name == "x" else
                             data.getvalue())  # fmt: skip
    code, out, err = wmm(capsys, "view", str(tmp_path / "bad.npz"), "--html",
                         str(tmp_path / "bad.html"))  # fmt: skip
    assert code == 2 and out == ""
    one_error(err, "log: ")
    assert "is not a readable .npz log" in err


@pytest.mark.parametrize("key", ["object/pose", "object/forces", "meta"])
def test_a_team_log_of_wrong_object_arrays_or_meta_is_refused(tmp_path, capsys, key):
    """TeamLog.load_npz checked only the robots' logs: a two-column ``object/pose`` or a 2-D
    ``object/forces`` loaded and made team_metrics raise ValueError / AxisError, a list as
    meta an AttributeError."""
    from multi.team_log import TeamLog

    code, _, _ = wmm(capsys, "team", "--duration", "0.05", "--log", str(tmp_path / "team.npz"))
    assert code == 0
    with np.load(tmp_path / "team.npz") as data:
        arrays = {name: data[name] for name in data.files}
    arrays[key] = np.array("[1]") if key == "meta" else arrays[key][..., :2]
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(InvalidParameter, match="^log: "):
        TeamLog.load_npz(tmp_path / "bad.npz")


# ----------------------------------------------------------------------------- paths (red team 2)
def test_a_nul_in_a_file_name_of_a_toml_file_is_named(tmp_path, capsys):
    """``[collisions] scene = "a\\u0000b.toml"``: a ``ValueError`` traceback from ``stat``."""
    (tmp_path / "run.toml").write_text(
        '[path]\nkind = "line"\n[collisions]\nscene = "a\\u0000b.toml"\n', encoding="utf-8"
    )
    code, out, err = wmm(capsys, "run", str(tmp_path / "run.toml"))
    assert code == 2 and out == ""
    one_error(err, "collisions.scene: the file name holds a NUL character")


def test_a_line_break_in_a_path_does_not_break_the_error_line(capsys):
    """``--package-dir $'a\\nb'`` printed a two-line error (so did --config, --arm...)."""
    code, _, err = wmm(capsys, "scenario", "2", "--duration", "0.05", "--package-dir", "a\nb")
    assert code == 2
    one_error(err, "--package-dir: a\\nb is not a folder")


def test_a_name_too_long_for_the_system_is_not_found_not_an_os_error(capsys):
    """Path.is_file raised ``OSError: File name too long``: from the API an OSError, from the
    command line a message that named no field (``wmm: error: aaa...: File name too long``)."""
    from wmm_pin.errors import URDFNotFound
    from wmm_pin.log import Log

    long = "a" * 5000
    with pytest.raises(URDFNotFound):
        WMM.from_urdf(long)
    with pytest.raises(InvalidParameter, match="^log: file not found"):
        Log.load_npz(long)
    for flag, start in (("--package-dir", "--package-dir: aaa"),
                        ("--base", "base URDF file not found: aaa"),
                        ("--path", "path.kind: file not found: aaa")):  # fmt: skip
        code, _, err = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05",
                           flag, long)  # fmt: skip
        assert code == 2
        one_error(err, start)


def test_a_file_name_too_long_in_an_experiment_file_is_named(tmp_path, capsys):
    """Finding a relative file name beside the experiment raised ``OSError`` (Path.is_file)."""
    from wmm_pin.experiments import load_experiment

    (tmp_path / "run.toml").write_text(f'[path]\nkind = "{"a" * 5000}.csv"\n', encoding="utf-8")
    assert load_experiment(tmp_path / "run.toml").get("path.kind").endswith(".csv")
    code, out, err = wmm(capsys, "run", str(tmp_path / "run.toml"))
    assert code == 2 and out == ""
    one_error(err, "path.kind: file not found: aaa")


# ------------------------------------------------------------------- long integers (red team 2)
def test_an_integer_of_thousands_of_digits_in_a_toml_file_is_named(tmp_path, capsys):
    """``seed = 111...1`` (5000 digits): int()'s ValueError traceback, in every TOML file."""
    (tmp_path / "run.toml").write_text("[sim]\nseed = " + "1" * 5000 + "\n", encoding="utf-8")
    code, out, err = wmm(capsys, "run", str(tmp_path / "run.toml"))
    assert code == 2 and out == ""
    one_error(err, "experiment: ")
    assert err.endswith(": an integer of too many digits to read\n")


def test_a_results_line_of_a_huge_integer_is_skipped(tmp_path, capsys):
    """``wmm sweep-report`` of a results.jsonl line with a 5000-digit index: a traceback."""
    from wmm_pin.sweep.results import read_results

    good = '{"id": "a", "status": "failed", "index": 0}\n'
    (tmp_path / "results.jsonl").write_text(
        good + '{"id": "b", "status": "ok", "index": ' + "1" * 5000 + "}\n", encoding="utf-8"
    )
    assert [r["id"] for r in read_results(tmp_path)] == ["a"]


# ----------------------------------------------------------------------------- robots (red team 2)
def test_a_locked_wheel_joint_is_refused_not_ignored(capsys):
    """``--lock left_wheel_joint=0``: exit 0 with the figures of the unlocked run, the wheel
    turning 3.4 rad in 3 s; the lock held it in the drawing's model only. (The API keeps
    taking ``robot.locked``, which lists the wheels, to load a written URDF back.)"""
    code, out, err = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05",
                         "--lock", "left_wheel_joint=0")  # fmt: skip
    assert code == 2 and out == ""
    one_error(err, "robot.locked['left_wheel_joint']: is a wheel joint: the base drives it")


def test_view_refuses_a_locked_wheel_joint_as_the_runs_do(tmp_path, capsys):
    """``wmm view LOG --urdf ROBOT --lock left_wheel_joint=0`` drew the run with exit 0: the
    replay takes its wheels' angles from the log, so the lock asked for nothing it did."""
    log = str(tmp_path / "run.npz")
    code, _, _ = wmm(capsys, "scenario", "1", "--duration", "0.05", "--log", log)
    assert code == 0
    page = tmp_path / "run.html"
    args = ("view", log, "--html", str(page), "--urdf", "paper_wmm")
    code, out, err = wmm(capsys, *args, "--lock", "left_wheel_joint=0")
    assert code == 2 and out == "" and not page.exists()
    one_error(err, "--lock['left_wheel_joint']: is a wheel joint: the base drives it")
    assert wmm(capsys, *args)[0] == 0 and page.exists()  # the same without the lock
    # and wmm inspect (found by the review) says the robot is not usable so
    code, out, _ = wmm(capsys, "inspect", "paper_wmm", "--lock", "left_wheel_joint=0.3")
    assert "locked['left_wheel_joint']: is a wheel joint: the base drives it" in out
    assert "status      not yet a usable WMM" in out


# ----------------------------------------------------------------------------- physics (red team 2)
def test_tens_of_thousands_of_casters_are_refused():
    """``[physics] casters`` of 20,000 spheres (a 440 kB file): 6.8 s for 0.11 s simulated, each
    sphere a floor contact MuJoCo checks every step; a few minutes of duration would run hours."""
    from wmm_pin.physics.options import PhysicsOptions

    assert len(PhysicsOptions(casters=[[0.2, 0.0, 0.03]] * 64).casters) == 64
    with pytest.raises(InvalidParameter, match="^casters: 65 given, at most 64"):
        PhysicsOptions(casters=[[0.2, 0.0, 0.03]] * 65)


# ============================================================================= red team 3
# ----------------------------------------------------------------------------- sweeps
def test_a_table_on_the_grid_is_each_run_s_own():
    """``[grid] sim = [{dt = 0.002}]`` with ``samples = 3``: the three runs shared the one table,
    so each run's ``sim.seed`` overwrote the others' and all three ran with the last seed while
    their ids and records named three (the same run three times, silently)."""
    from wmm_pin.experiments.sweep_file import sweep_from_tables
    from wmm_pin.sweep import run_id

    tables = {"experiment": {"scenario": {"name": "2"}}, "grid": {"sim": [{"dt": 0.002}]}}
    sweep = sweep_from_tables({**tables, "sweep": {"samples": 3}})
    rng = np.random.default_rng(0)  # the sweep's seed: one draw per run
    drawn = [int(rng.integers(0, 2**31 - 1)) for _ in range(3)]
    expected = [{"dt": 0.002, "seed": seed} for seed in drawn]
    assert [run.experiment["sim"] for run in sweep.runs] == expected
    assert [run.seed for run in sweep.runs] == drawn
    assert all(run.run_id == run_id(run.experiment) for run in sweep.runs)
    assert all(run.params == {"sim": {"dt": 0.002}} for run in sweep.runs)


@pytest.mark.parametrize(
    ("tables", "field", "reason"),
    [
        ({"grid": {"sim.seed": [1, 2, 3]}}, "sim.seed", "is set for each run by the sweep"),
        ({"random": {"sim.seed": [1, 2]}}, "sim.seed", "is set for each run by the sweep"),
        ({"grid": {"sim": [{"seed": 4}]}}, "sim.seed", "is set for each run by the sweep"),
        ({"experiment": {"scenario": {"name": "2"}, "sim": {"seed": 4}}}, "sim.seed",
         "is set for each run by the sweep"),
        ({"grid": {"sim.dt": [0.001, 0.002], "sim": [{"dt": 0.005}]}}, "sim.dt",
         "lies inside sim, which is varied too"),
        ({"grid": {"sim": [{"dt": 0.005}]}, "random": {"sim.slip": [0.0, 0.1]}}, "sim.slip",
         "lies inside sim, which is varied too"),
    ],
)  # fmt: skip
def test_sweep_values_the_runs_would_not_use_are_refused(tables, field, reason):
    """A ``sim.seed`` on the grid (or drawn, or in the base) was overwritten by each run's own
    seed: the records listed seeds 1, 2, 3 that no run used. A key inside a varied table
    (``sim.dt`` with ``sim``) was undone by it: two runs recorded dt 0.001 and 0.002 and both
    ran at 0.005 s."""
    from wmm_pin.experiments.sweep_file import sweep_from_tables

    with pytest.raises(InvalidParameter) as info:
        sweep_from_tables({"experiment": {"scenario": {"name": "2"}}, **tables})
    assert info.value.field == field and info.value.reason.startswith(reason)


def _fake_metrics(experiment):
    return {"time_to_1mm_s": 1.0, "time_to_1cm_s": 0.5}


def test_a_results_folder_of_an_unknown_sweep_is_refused(tmp_path, capsys):
    """A folder holding another sweep's ``results.jsonl`` but no ``sweep.json`` was taken: the
    new sweep's records went after the old ones and ``wmm sweep-report`` counted both sweeps
    as one (4 runs here for a sweep of 2)."""
    from concurrent.futures import ThreadPoolExecutor

    from wmm_pin.sweep import Sweep, read_results, run_sweep

    first, second = (Sweep.build({"scenario": {"name": name}}, grid={"gains.gamma_y": [4.0, 6.0]})
                     for name in ("1", "2"))  # fmt: skip
    with ThreadPoolExecutor(1) as pool:
        run_sweep(first, _fake_metrics, tmp_path, executor=pool)
        (tmp_path / "sweep.json").unlink()
        with pytest.raises(InvalidParameter, match="^out: .* holds results.jsonl records of 2 "
                           "runs not in this sweep, and no sweep.json"):  # fmt: skip
            run_sweep(second, _fake_metrics, tmp_path, executor=pool)
        assert [r["id"] for r in read_results(tmp_path)] == [r.run_id for r in first.runs]
        again = run_sweep(first, _fake_metrics, tmp_path, executor=pool)  # its own: resumed
    assert (again.skipped, again.ran) == (2, 0) and (tmp_path / "sweep.json").is_file()
    code, out, _ = wmm(capsys, "sweep-report", str(tmp_path), "--no-plots")
    assert code == 0 and out.startswith("runs 2  ok 2  failed 0")


@pytest.mark.parametrize("name", ["results.jsonl", "sweep.json"])
def test_a_results_folder_s_files_must_be_its_own_regular_files(tmp_path, name):
    """``results.jsonl`` as a link to a file elsewhere: the sweep's repair cut that file's last
    line (it had no line break) and appended the sweep's records to it; as a fifo (or
    ``sweep.json`` as one) the sweep hung for ever opening it."""
    from concurrent.futures import ThreadPoolExecutor

    from wmm_pin.sweep import Sweep, run_sweep

    sweep = Sweep.build({"scenario": {"name": "2"}}, grid={"gains.gamma_y": [4.0, 6.0]})
    precious = tmp_path / "precious.txt"
    precious.write_text("line 1\nline 2, no line break", encoding="utf-8")
    linked, piped = tmp_path / "linked", tmp_path / "piped"
    linked.mkdir(), piped.mkdir()
    (linked / name).symlink_to(precious)
    os.mkfifo(piped / name)
    with ThreadPoolExecutor(1) as pool, no_hang(10):
        for folder in (linked, piped):
            with pytest.raises(InvalidParameter, match=f"^out: .*{name} is a link or not a "):
                run_sweep(sweep, _fake_metrics, folder, executor=pool)
    assert precious.read_text(encoding="utf-8") == "line 1\nline 2, no line break"


def test_sweep_report_writes_no_figure_through_a_link(tmp_path, capsys):
    """``wmm sweep-report DIR`` (its figures go into DIR) of a folder from elsewhere whose
    ``convergence.png`` was a link wrote the figure over the file it pointed to."""
    from concurrent.futures import ThreadPoolExecutor

    pytest.importorskip("matplotlib")
    from wmm_pin.sweep import Sweep, run_sweep

    sweep = Sweep.build({"scenario": {"name": "2"}}, grid={"gains.gamma_y": [4.0, 6.0]})
    box = tmp_path / "box"
    with ThreadPoolExecutor(1) as pool:
        run_sweep(sweep, _fake_metrics, box, executor=pool)
    precious = tmp_path / "precious.txt"
    precious.write_text("keep me", encoding="utf-8")
    (box / "convergence.png").symlink_to(precious)
    code, out, err = wmm(capsys, "sweep-report", str(box))
    assert code == 2 and out == ""
    one_error(err, f"--plots: {box / 'convergence.png'} is a link or not a regular file")
    assert precious.read_text(encoding="utf-8") == "keep me"


# ----------------------------------------------------------------------------- EE paths
@pytest.mark.parametrize("back", [0.0, 0.1])
def test_a_waypoint_path_that_turns_back_on_itself_is_refused(back):
    """Waypoints A, B, A (or back part of the way): the spline's tangent reverses at B, a cusp.
    ``wmm track --path`` of it ran with exit 0, the reference velocity flipping from +0.2 to
    -0.2 m/s in no time with zero acceleration; the API's sample at the cusp was a
    ZeroDivisionError traceback (or a NaN reference, 0 / 0 for the tangent)."""
    from scipy.interpolate import CubicSpline

    from wmm_pin.ee_paths import SplinePath

    points = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [back, 0.0, 0.0]]
    knots = [0.0, 0.3, 0.6 - back]  # chord lengths
    rates = CubicSpline(knots, points, bc_type="natural").derivative()(np.linspace(*knots[::2]))
    assert np.min(rates[:, 0]) < 0.0 < np.max(rates[:, 0])  # dx/du changes sign, y and z
    assert not np.any(rates[:, 1:])  # stay 0: the velocity passes through zero, a cusp
    with pytest.raises(InvalidParameter, match="^waypoints: the path turns back on itself near "
                       "waypoint 1 "):  # fmt: skip
        SplinePath(points)


def test_a_hairpin_that_does_not_turn_back_is_kept():
    from wmm_pin.ee_paths import SplinePath

    path = SplinePath([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.1, 0.0]])
    polyline = np.array([path.point(s)[0] for s in np.linspace(0.0, path.length, 20001)])
    assert np.linalg.norm(np.diff(polyline, axis=0), axis=1).sum() == pytest.approx(path.length)


def test_a_waypoint_file_that_turns_back_is_one_line(tmp_path, capsys):
    (tmp_path / "back.csv").write_text("x,y,z\n0,0,0\n0.3,0,0\n0,0,0\n", encoding="utf-8")
    code, out, err = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05",
                         "--path", str(tmp_path / "back.csv"))  # fmt: skip
    assert code == 2 and out == ""
    one_error(err, "waypoints: the path turns back on itself near waypoint 1 ")


def test_more_waypoints_than_a_path_holds_are_refused(tmp_path):
    """1.3 million waypoints (a 16 MB file) took 40 s and 7.6 GB to build the spline's
    arc-length table, before the run."""
    from wmm_pin.ee_paths import MAX_WAYPOINTS, SplinePath, read_waypoints

    rows = "".join(f"{0.01 * i},{0.01 * (i % 2)},0\n" for i in range(MAX_WAYPOINTS + 1))
    (tmp_path / "many.csv").write_text(rows, encoding="utf-8")
    with pytest.raises(InvalidParameter, match=f"^waypoints: .*more than {MAX_WAYPOINTS} points"):
        read_waypoints(tmp_path / "many.csv")
    points = np.zeros((MAX_WAYPOINTS + 1, 3))
    points[:, 0] = np.arange(MAX_WAYPOINTS + 1)
    with pytest.raises(InvalidParameter, match=f"^waypoints: {MAX_WAYPOINTS + 1} points, more"):
        SplinePath(points)


@pytest.mark.parametrize(
    "rotation", [2.0 * np.eye(3), np.diag([1.0, 1.0, -1.0]), np.zeros((3, 3)), np.eye(2)]
)
def test_an_end_effector_orientation_that_is_not_a_rotation_is_refused(rotation):
    """``line(..., ee_rot=2 * I)`` or a reflection ran: with an orientation weight the tracker
    turned a Panda joint to 2.99 rad chasing an orientation no rotation has; zeros made the QP
    fail (a message about osqp); a 2 x 2 matrix was a ValueError traceback."""
    from wmm_pin.ee_paths import line

    with pytest.raises(InvalidParameter, match="^ee_rot: "):
        line([0.0, 0.0, 0.5], [0.3, 0.0, 0.5], ee_rot=rotation)
    c, s = math.cos(0.3), math.sin(0.3)  # a turn about z is kept, as given
    kept = line([0.0, 0.0, 0.5], [0.3, 0.0, 0.5], ee_rot=[[c, -s, 0.0], [s, c, 0.0], [0, 0, 1]])
    assert math.atan2(kept.at(1.0).rotation[1, 0], kept.at(1.0).rotation[0, 0]) == 0.3


# ----------------------------------------------------------------------------- robots (API)
@pytest.mark.parametrize(
    ("kind", "message"),
    [("reflection", "its rotation is not a rotation"), ("scaled", "its rotation is not a rotation"),
     ("last row", "the 4 x 4 matrix's last row is not 0, 0, 0, 1")],
)  # fmt: skip
def test_a_mount_placement_that_is_no_rigid_motion_is_refused(kind, message):
    """``WMM.mount(arm, mount=pin.SE3(diag(1, 1, -1), 0))`` mounted the arm as the identity did
    (the same end-effector point, the mirror dropped), with no word; a 4 x 4 matrix's last row
    was never read (``[5, 5, 5, 5]`` passed). A 4 x 4 matrix was checked, an SE3 was not."""
    import pinocchio as pin

    given = {"reflection": pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3)),
             "scaled": pin.SE3(2.0 * np.eye(3), np.zeros(3)),
             "last row": np.vstack([np.eye(4)[:3], [5.0, 5.0, 5.0, 5.0]])}[kind]  # fmt: skip
    with pytest.raises(InvalidParameter, match=f"^mount: {message}"):
        WMM.mount("compact_arm", mount=given)
    turn = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, 0.5), np.array([0.1, 0.0, 0.0]))
    assert WMM.mount("compact_arm", mount=turn).n_arm == 6  # a rigid motion is taken


# ----------------------------------------------------------------------------- the loops (API)
def test_a_negative_settle_is_refused_not_a_run_cut_short(paper_robot):
    """``simulate(..., settle=-5)`` ran 5 s less than the manoeuvre (5.69 s of its 10.69 s) and
    returned the log of a run stopped half-way, with no word."""
    from controllers.sliding_mode import SlidingModeTracker
    from wmm_pin.scenarios import scenario
    from wmm_pin.sim import simulate
    from wmm_pin.trajectory import PostureTrajectory

    table = scenario("2")
    trajectory = PostureTrajectory(paper_robot, table.start, table.goal)
    tracker = SlidingModeTracker(paper_robot)
    with pytest.raises(InvalidParameter, match="^settle: must be >= 0, got -5.0"):
        simulate(paper_robot, tracker, trajectory, settle=-5.0)
    log = simulate(paper_robot, tracker, trajectory, settle=0.0)
    assert log.t[-1] == pytest.approx(round(trajectory.duration / 1e-3) * 1e-3)


def _bar_teams():
    """Two teams of the same two robots carrying a bar along mirrored S-curves."""
    from multi import ObjectTrajectory, Payload, SCurvePath, Team
    from wmm_pin.kinematics import ee_position

    robots = [WMM.mount("compact_arm") for _ in range(2)]
    height = float(ee_position(robots[0], robots[0].ready_state())[2])
    return [Team(robots, Payload.bar(1.2), ObjectTrajectory(SCurvePath(5.0, bend), height,
                                                            turn=turn)) for bend, turn in
            ((0.6, math.pi / 2), (-0.6, 0.0))]  # fmt: skip


def test_a_coordinator_of_another_team_is_refused():
    """``simulate_team(team, DecentralisedCoordinator(other))`` carried the bar along the other
    team's path (to y = -1.44 m, unturned, where the team's own path ends at y = +1.44 m,
    turned by 90 degrees) and reported object errors of 0.1 mm against that path."""
    from multi import DecentralisedCoordinator
    from multi.team_sim import simulate_team
    from wmm_pin.errors import InvalidTeam

    teams = _bar_teams()
    with pytest.raises(InvalidTeam, match="^coordinator: is built for another team"):
        simulate_team(teams[0], DecentralisedCoordinator(teams[1]), duration=0.05)
    log = simulate_team(teams[0], DecentralisedCoordinator(teams[0]), duration=0.05)
    assert log.t[-1] == pytest.approx(0.05)


def test_a_team_start_that_is_not_a_state_is_named():
    """``simulate_team(..., initial_states=[1, 2])``: an AttributeError traceback (``simulate``
    names the same mistake)."""
    from multi import DecentralisedCoordinator
    from multi.team_sim import simulate_team
    from wmm_pin.errors import InvalidTeam

    team = _bar_teams()[0]
    with pytest.raises(InvalidTeam, match=r"^initial_states\[1\]: expected a State, got int"):
        simulate_team(team, DecentralisedCoordinator(team), initial_states=[team.start[0], 2])


# ----------------------------------------------------------------------------- outputs
def test_an_output_that_is_the_run_s_own_input_is_refused(tmp_path, capsys):
    """``wmm run exp.toml --json exp.toml`` replaced the experiment with its metrics, ``wmm view
    run.npz --html run.npz`` the log with the page, ``--json`` over the waypoint file the path
    (all with exit 0); ``--log X --json X`` kept one of the two."""
    (tmp_path / "exp.toml").write_text('[scenario]\nname = "1"\n[sim]\nduration = 0.05\n')
    (tmp_path / "path.csv").write_text("0,0,0\n0.1,0,0\n")
    exp, path, log = (str(tmp_path / name) for name in ("exp.toml", "path.csv", "run.npz"))
    assert wmm(capsys, "scenario", "1", "--duration", "0.05", "--log", log)[0] == 0
    cases = [
        (("run", exp, "--json", exp), f"--json: {exp} is the experiment file"),
        (("view", log, "--html", log), f"--html: {log} is the log file"),
        (("track", "--arm", "compact_arm", "--duration", "0.05", "--path", path, "--json", path),
         f"--json: {path} is the path.kind file"),
        (("run", exp, "--json", str(tmp_path / "a.npz"), "--log", str(tmp_path / "a")),
         f"--log: {tmp_path / 'a.npz'} is written by --json too"),
        # found by the review: through a folder not made yet, the page's own log, a figure
        (("run", exp, "--json", str(tmp_path / "sub" / ".." / "exp.toml")),
         f"--json: {tmp_path / 'sub' / '..' / 'exp.toml'} is the experiment file"),
        (("track", "--arm", "compact_arm", "--duration", "0.05", "--path", path, "--log",
          str(tmp_path / "new" / ".." / "path.csv")), "--log: "),
        (("run", exp, "--html", str(tmp_path / "p.html"), "--json", str(tmp_path / "p.npz")),
         f"--html (its log): {tmp_path / 'p.npz'} is written by --json too"),
        (("run", exp, "--plots", str(tmp_path / "figs"), "--json",
          str(tmp_path / "figs" / "fig6.png")), "--json: "),
        (("run", exp, "--html", "-"), "--html: needs a file name"),
    ]  # fmt: skip
    before = {name: (tmp_path / name).read_bytes() for name in ("exp.toml", "path.csv", "run.npz")}
    for args, start in cases:
        code, out, err = wmm(capsys, *args)
        assert code == 2 and out == ""
        one_error(err, start)
    assert {name: (tmp_path / name).read_bytes() for name in before} == before
    assert not (tmp_path / "a.npz").exists() and not (tmp_path / "p.npz").exists()
    assert not (tmp_path / "sub").exists() and not (tmp_path / "new").exists()


def test_sweep_report_json_over_the_results_is_refused(tmp_path, capsys):
    """``wmm sweep-report DIR --json DIR/results.jsonl`` wrote the summary over the results: the
    next report skipped every line as not JSON, the runs lost."""
    from concurrent.futures import ThreadPoolExecutor

    from wmm_pin.sweep import Sweep, read_results, run_sweep

    sweep = Sweep.build({"scenario": {"name": "2"}}, grid={"gains.gamma_y": [4.0, 6.0]})
    with ThreadPoolExecutor(1) as pool:
        run_sweep(sweep, _fake_metrics, tmp_path, executor=pool)
    for name, what in (("results.jsonl", "the results file"),
                       ("sweep.json", "the sweep description file")):  # fmt: skip
        code, out, err = wmm(capsys, "sweep-report", str(tmp_path), "--no-plots", "--json",
                             str(tmp_path / name))  # fmt: skip
        assert code == 2 and out == ""
        one_error(err, f"--json: {tmp_path / name} is {what}")
    # nor over a figure it writes (found by the review)
    code, out, err = wmm(capsys, "sweep-report", str(tmp_path), "--json",
                         str(tmp_path / "convergence.png"))  # fmt: skip
    assert code == 2 and out == ""
    one_error(err, f"--json: {tmp_path / 'convergence.png'} is written by convergence.png")
    assert len(read_results(tmp_path)) == 2


# ----------------------------------------------------------------------------- viewer
@pytest.mark.parametrize("host", ["a b", "-x", ""])
def test_a_bad_meshcat_host_is_refused_before_the_run(capsys, host):
    """``wmm track --view --host 'a b'`` ran the whole simulation and printed its figures, then
    failed; ``--host=-x`` reached the server's own argument parser as an option (its error,
    after the run)."""
    code, out, err = wmm(capsys, "track", "--arm", "compact_arm", "--duration", "0.05",
                         "--view", f"--host={host}")  # fmt: skip
    assert code == 2 and out == ""
    one_error(err, "--host: expected an interface address")


def test_a_meshcat_host_like_an_option_starts_no_server():
    from wmm_pin.viz.meshcat_server import MeshcatServer

    with pytest.raises(InvalidParameter, match="^host: expected an interface address"):
        MeshcatServer(host="--port=1")


def test_every_case_here_is_a_wmm_error():
    assert all(issubclass(e, WmmError) for e in (InvalidParameter, InvalidURDF, MeshRefused))
