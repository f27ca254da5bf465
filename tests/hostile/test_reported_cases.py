"""The holes of issue 11 (a red-team pass over the commands and the API), one test each.

Each test reproduces a reported case and checks the one-line named error (or the correct
result) that replaces the crash, the traceback or the silent wrong answer.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from wmm_pin import WMM, State, WmmError, urdf_path
from wmm_pin.cli import main
from wmm_pin.errors import InvalidURDF
from wmm_pin.log import Log

SHORT = ["--duration", "0.05"]


def wmm(capsys, *args: str) -> tuple[int, str, str]:
    """Run ``wmm`` in this process: exit status, standard output, standard error."""
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse's own errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def one_error(err: str, start: str) -> None:
    assert err.count("\n") == 1 and err.startswith("wmm: error: " + start), err


def chain_urdf(links: int, kind: str = "fixed", star: bool = False) -> str:
    text = urdf_path("paper_wmm").read_text()
    limit = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    limit = limit if kind != "fixed" else ""
    parts = []
    for i in range(links):
        parent = "ee_link" if star or i == 0 else f"x{i - 1}"
        parts.append(f'<link name="x{i}"/><joint name="xj{i}" type="{kind}"><parent link='
                     f'"{parent}"/><child link="x{i}"/>{limit}</joint>')  # fmt: skip
    return text.replace("</robot>", "".join(parts) + "</robot>")


# ----------------------------------------------------------------------------- 3, 4: sizes
def test_a_chain_of_4000_fixed_links_is_refused_not_a_segfault(tmp_path):
    """``pin.buildModelFromXML`` overflowed the C++ stack (exit status 139)."""
    path = tmp_path / "chain.urdf"
    path.write_text(chain_urdf(4000))
    code = "from wmm_pin import WMM; import sys; WMM.from_urdf(sys.argv[1], 'ee_link')"
    result = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                            text=True, timeout=120)  # fmt: skip
    assert result.returncode == 1 and "InvalidURDF" in result.stderr
    assert "4007 links, over the limit of 1000" in result.stderr  # 7 of the paper robot's


def test_deep_chains_many_joints_and_huge_trees_are_named_errors():
    with pytest.raises(InvalidURDF, match="a chain of more than 200 joints"):
        WMM.from_urdf_string(chain_urdf(300), "ee_link")
    with pytest.raises(InvalidURDF, match="304 movable joints, over the limit of 64"):
        WMM.from_urdf_string(chain_urdf(300, "revolute", star=True), "ee_link")
    with pytest.raises(InvalidURDF, match="20007 links, over the limit of 1000"):
        WMM.from_urdf_string(chain_urdf(20000, star=True), "ee_link")


def test_a_wide_tree_within_the_limits_loads():
    robot = WMM.from_urdf_string(chain_urdf(900, star=True), "ee_link")
    assert robot.info.parent_joint("x899").name == "xj899" and robot.n_arm == 2


def test_an_absurd_frame_rate_is_refused_before_the_run(tmp_path, capsys):
    """``--fps 1e9`` tried to allocate 35.8 GiB."""
    code, out, err = wmm(capsys, "scenario", "2", *SHORT, "--fps", "1e9", "--html",
                         str(tmp_path / "x.html"))  # fmt: skip
    assert code == 2 and out == ""  # refused before the run: no summary line
    one_error(err, "fps: must be in (0, 240.0], got 1000000000.0")
    from wmm_pin.errors import InvalidParameter
    from wmm_pin.viz.animation import frame_times

    with pytest.raises(InvalidParameter, match="^fps: .* more than 200000 frames"):
        frame_times(1e6, 30.0)


# ----------------------------------------------------------------------------- 5: start = goal
def test_a_posture_experiment_whose_start_is_its_goal_stays_there(tmp_path, capsys):
    """It warned of 0/0, drove the arm into its limits and ended 0.545 m off, exit 0."""
    path = tmp_path / "same.toml"
    posture = "ee = [1.0, 0.5]\nphi = 0.0\nq = [0.3, 0.2]\n"
    path.write_text(f"[start]\n{posture}[goal]\n{posture}[sim]\nduration = 0.5\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code, out, err = wmm(capsys, "run", str(path), "--json", "-")
    metrics = json.loads(out[out.index("{") :])
    assert code == 0 and "Warning" not in err and err.startswith("same: 500 steps")
    assert metrics["final_ee_error_m"] < 1e-9 and metrics["max_pos_error_m"] < 1e-9


# ----------------------------------------------------------------------------- 7: non-finite
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["scenario", "2", "--disturbance", "1e308", "1e308"], "--disturbance[0]: must be within"),
        (["scenario", "2", "--initial-error", "1e300", "0", "0"], "--initial-error[0]: must be"),
        (["team", "--stiffness", "1e300"], "--stiffness: must be within 1e+09"),
    ],
)
def test_inputs_that_overflow_are_refused(capsys, args, message):
    """They ran to the end with NaN/inf figures, ``null`` in the JSON, and exit 0."""
    code, out, err = wmm(capsys, *args, *SHORT, "--json", "-")
    assert code == 2 and out == ""
    one_error(err, message)


def test_a_run_with_non_finite_figures_exits_non_zero(capsys, monkeypatch):
    """The backstop: figures are checked before anything is written."""
    from wmm_pin.experiments import scenario as runner

    real = runner.metrics

    def broken(log):
        return {**real(log), "final_ee_error_m": math.inf}

    monkeypatch.setattr(runner, "metrics", broken)
    code, out, err = wmm(capsys, "scenario", "2", *SHORT, "--json", "-")
    assert code == 2 and "{" not in out
    one_error(err, "the run's figures are not finite (final_ee_error_m)")


def test_wmm_view_of_a_log_with_nan_poses_writes_nothing(tmp_path, capsys, paper_robot):
    from test_files_confined import still_log

    log = still_log(paper_robot)
    arrays = log.arrays()
    arrays["x"] = np.array([0.0, math.nan, 0.0])
    Log.from_arrays(arrays).save_npz(tmp_path / "nan.npz")
    code, _, err = wmm(capsys, "view", str(tmp_path / "nan.npz"), "--urdf", "paper_wmm", "--html",
                       str(tmp_path / "out.html"))  # fmt: skip
    assert code == 2 and not (tmp_path / "out.html").exists()
    one_error(err, "logs[0]: has non-finite times, poses or joint positions")


# ----------------------------------------------------------------------------- 8: file contents
@pytest.mark.parametrize(
    "text",
    [
        "root:x:0:0:root:/root:/bin/bash\ndaemon:*:20228:0:99999:7:::\n",
        "# a .env file\nSECRET_KEY=hunter2-do-not-print\nOTHER=1\n",
        "x,y,z\n0,0,0\n1,2,SECRET_hunter2\n",
    ],
)
def test_error_messages_quote_no_line_of_the_file(tmp_path, capsys, text):
    """``track --path /etc/shadow`` printed "not numbers: ['daemon:*:...']"."""
    path = tmp_path / "secret.csv"
    path.write_text(text)
    code, _, err = wmm(capsys, "track", "--arm", "paper", "--path", str(path), *SHORT)
    assert code == 2 and err.count("\n") == 1
    for secret in ("daemon", "root:x", "hunter2", "SECRET"):
        assert secret not in err


# ----------------------------------------------------------------------------- 9: output paths
def output_cases(tmp_path: Path) -> list[tuple[list[str], str]]:
    folder = tmp_path / "adir"
    folder.mkdir()
    long_name = str(tmp_path / ("a" * 300 + ".json"))
    return [
        (["--json", str(folder)], f"--json: {folder} is a folder"),
        (["--json", "/proc/x.json"], "--json: /proc/x.json is in a system folder"),
        (["--json", "/dev/full"], "--json: /dev/full is not a regular file"),
        (["--json", long_name], "--json: has a name longer than 255 characters"),
        (["--json", ""], "--json: is an empty path"),
        (["--log", ""], "--log: is an empty path"),
        (["--log", str(folder) + ".npz/x/" + "b" * 300], "--log: has a name longer than 255"),
        (["--plots", str(tmp_path / "file.txt")], "--plots: "),
        (["--html", str(folder)], f"--html: {folder} is a folder"),
    ]


def test_unwritable_outputs_are_refused_before_the_run(tmp_path, capsys):
    """They raised a raw OSError after the run's work was done, or wrote nothing with exit 0."""
    (tmp_path / "file.txt").write_text("a file, not a folder")
    for flags, message in output_cases(tmp_path):
        code, out, err = wmm(capsys, "scenario", "2", *SHORT, *flags)
        assert code == 2 and out == "", flags  # before the run: no summary
        one_error(err, message)


def test_log_without_a_suffix_says_the_file_it_writes(tmp_path, capsys):
    code, out, _ = wmm(capsys, "scenario", "2", *SHORT, "--log", str(tmp_path / "adir"))
    assert code == 0 and out.strip().endswith(f"wrote {tmp_path / 'adir.npz'}")
    assert (tmp_path / "adir.npz").is_file()


def test_deeply_nested_and_bom_toml(tmp_path, capsys):
    """5,000-deep arrays raised RecursionError; a BOM got only "Invalid statement"."""
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    code, _, err = wmm(capsys, "run", str(deep))
    assert code == 2
    one_error(err, f"experiment: {deep}: arrays or tables nested too deeply")
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b'\xef\xbb\xbf[scenario]\nname = "2"\n[sim]\nduration = 0.05\n')
    code, out, _ = wmm(capsys, "run", str(bom))
    assert code == 0 and out.startswith("Scenario 2: 50 steps")


def test_waypoint_files_of_huge_numbers_or_binary_bytes(tmp_path, capsys):
    huge, binary = tmp_path / "huge.csv", tmp_path / "binary.csv"
    huge.write_text("0,0,0\n1e300,0,0\n2,0,0\n")
    binary.write_bytes(b"0,0,0\n\xff\xfe\x00\x01\n")
    code, _, err = wmm(capsys, "track", "--arm", "paper", "--path", str(huge), *SHORT)
    assert code == 2
    one_error(err, "waypoints: must be finite and within 1e+06 m")
    code, _, err = wmm(capsys, "track", "--arm", "paper", "--path", str(binary), *SHORT)
    assert code == 2
    one_error(err, f"path.kind: {binary}: not UTF-8 text")


def test_sweep_report_of_records_of_the_wrong_types(tmp_path, capsys):
    (tmp_path / "results.jsonl").write_text(
        '{"id": "a", "status": "ok", "metrics": {"time_to_1mm_s": "x"}, "params": 5}\n'
        '{"id": "b", "status": 3, "metrics": [1], "index": "z"}\n'
        '{"id": "c", "status": "ok", "experiment": {"sim": 7}, "metrics": {"time_to_1mm_s": 1,'
        ' "time_to_1cm_s": 2}}\n'
    )
    code, out, err = wmm(capsys, "sweep-report", str(tmp_path), "--json", "-")
    summary = json.loads(out[out.index("{") :])
    assert code == 0 and summary["runs"] == 1 and summary["converged_1mm"] == 1  # "c" only


@pytest.mark.parametrize("data", [b"", b"PK\x03\x04", b"not a zip at all"])
def test_empty_and_truncated_npz_logs(tmp_path, data):
    from wmm_pin.errors import InvalidParameter

    path = tmp_path / "log.npz"
    path.write_bytes(data)
    with pytest.raises(InvalidParameter, match="^log: "):
        Log.load_npz(path)


@pytest.mark.parametrize(
    ("q", "field"),
    [
        (np.array([1 + 2j, 0]), "q"),
        (np.zeros((2, 1)), "q"),
        ([10**400, 0], "q"),
    ],
)
def test_states_of_complex_nested_or_overflowing_numbers(q, field):
    """``State(q=complex)`` dropped the imaginary part; a 2-D ``q`` was flattened."""
    from wmm_pin.errors import InvalidState

    with pytest.raises(InvalidState, match=f"^{field}: expected a one-dimensional vector"):
        State(0.0, 0.0, 0.0, q)
    with pytest.raises(InvalidState, match="^x: "):
        State(10**400, 0.0, 0.0, [0.0, 0.0])


@pytest.mark.parametrize(
    ("returned", "message"),
    [
        (None, "command: the controller returned a NoneType, not a Command"),
        ("wrong length", "command.qdot: has 3 entries, the robot has 2 joints"),
    ],
)
def test_controllers_that_return_garbage(paper_robot, returned, message):
    from wmm_pin import Command
    from wmm_pin.scenarios import SCENARIOS
    from wmm_pin.sim import SimulationError, simulate
    from wmm_pin.trajectory import PostureTrajectory

    class Garbage:
        diagnostic_names = ()

        def reset(self, state, reference):
            pass

        def command(self, t, state, reference):
            return None if returned is None else Command(0.1, 0.0, np.zeros(3))

    traj = PostureTrajectory(paper_robot, SCENARIOS["2"].start, SCENARIOS["2"].goal)
    with pytest.raises(SimulationError, match=message):
        simulate(paper_robot, Garbage(), traj, dt=0.01, duration=0.05)


def test_a_base_step_that_overflows_is_a_named_error(paper_robot):
    """``--disturbance 1e308`` reached ``math.sin(inf)``: "math domain error"."""
    from wmm_pin import Command
    from wmm_pin.plant import KinematicPlant
    from wmm_pin.sim import SimOptions

    plant = KinematicPlant(paper_robot, SimOptions(saturate_wheels=False))
    plant.reset(paper_robot.neutral_state())
    with pytest.raises(WmmError, match="^command: is non-finite or drove the state so"):
        plant.step(Command(1e308, 1e308, np.zeros(2)), 1e10)


# ----------------------------------------------------------------------------- 10: smaller
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["scenario", "2", "--dt", "100"], "dt: 100 s is longer than the run (0.05 s)"),
        (["scenario", "2", "--ticks", "100"], "--ticks: needs --odometry"),
        (["track", "--arm", "panda", "--robot", "tiago"], "--robot: give --robot (a whole"),
        (["sweep", "--scenario", "2", "--samples", "1", "--connect-timeout", "-1",
          "--scheduler", "tcp://127.0.0.1:1"], "--connect-timeout: must be a positive"),
        (["sweep", "--scenario", "2", "--samples", "1", "--connect-timeout", "1e300",
          "--scheduler", "tcp://127.0.0.1:1"], "--connect-timeout: must be a positive"),
        (["team", "--robots", "0"], "--robots: must be from 2 to 64, got 0"),
        (["scenario", "2", "--package-dir", "/nonexistent/dir"], "--package-dir: /nonexistent"),
    ],
)  # fmt: skip
def test_flags_that_were_ignored_or_misreported(tmp_path, capsys, args, message):
    code, out, err = wmm(capsys, *args, *SHORT, *(["--out", str(tmp_path)] if "sweep" in args
                                                  else []))  # fmt: skip
    assert code == 2
    one_error(err, message)


def test_a_nan_mass_is_a_named_error_without_cxx_noise(tmp_path, capfd):
    text = urdf_path("paper_wmm").read_text()
    text = text.replace('<mass value="', '<mass value="nan" old="', 1)
    assert 'value="nan"' in text
    with pytest.raises(InvalidURDF, match="inertial mass value: not finite"):
        WMM.from_urdf_string(text)
    assert capfd.readouterr().err == ""


def test_the_readme_names_the_replay_speed_flag():
    readme = (Path(__file__).parents[2] / "README.md").read_text()
    assert "--speed " not in readme and "--replay-speed" in readme
