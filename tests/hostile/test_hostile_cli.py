"""Hostile command lines: generated output paths, flag values and ``.npz`` logs.

Every case must end in exit status 0 with finite figures, or exit 2 with one line
``wmm: error: ...``; a ``.npz`` must load as a log or raise a :class:`WmmError`. Counts are
printed at the end of the run with the other hostile suites.
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
from collections import Counter

import numpy as np
import pytest
from _hostile import CASES, examples, no_hang
from hypothesis import given, settings
from hypothesis import strategies as st
from test_hostile_input import HOSTILE_NUMBERS, SETTINGS

from wmm_pin import WmmError
from wmm_pin.cli import main
from wmm_pin.log import Log

RUN = ["scenario", "2", "--duration", "0.01"]


def run_cli(capsys, args: list[str]) -> tuple[int, str, str]:
    try:
        code = main(args)
    except SystemExit as exc:  # argparse refuses the flag itself
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def check_outcome(code: int, out: str, err: str, counts: Counter) -> None:
    if code == 0:
        if out.lstrip().startswith("{"):
            figures = json.loads(out[out.index("{") :])
            assert all(
                math.isfinite(v) or k == "tv_w_over_tv_wd"
                for k, v in figures.items()
                if isinstance(v, float)
            ), figures
        counts["exit 0"] += 1
        return
    assert code == 2, (code, err)
    lines = err.strip().splitlines()
    assert lines and (lines[-1].startswith("wmm: error: ") or "usage:" in err), err
    assert "Traceback" not in err, err
    if lines[-1].startswith("wmm: error: "):
        assert len(lines) == 1, err
    counts["exit 2"] += 1


# ----------------------------------------------------------------------------- output paths
@st.composite
def output_path(draw, root: str):
    """An output flag and a path: folders, devices, /proc, long or empty names, missing folders."""
    flag = draw(st.sampled_from(["--json", "--log", "--plots", "--html"]))
    shape = draw(st.sampled_from(["folder", "file", "missing_parent", "deep_missing", "long",
                                  "empty", "blank", "dev_full", "dev_null", "proc", "root_file",
                                  "dot", "trailing_slash", "file_parent"]))  # fmt: skip
    if flag == "--plots" and shape in ("folder", "missing_parent", "deep_missing", "dot",
                                       "trailing_slash", "file"):  # fmt: skip
        flag = "--json"  # figures that can be written take seconds: the other flags check it
    long_part = "n" * draw(st.integers(200, 400))
    paths = {
        "folder": f"{root}/adir",
        "file": f"{root}/out.x",
        "missing_parent": f"{root}/new/out.x",
        "deep_missing": f"{root}/a/b/c/out.x",
        "long": f"{root}/{long_part}",
        "empty": "",
        "blank": "   ",
        "dev_full": "/dev/full",
        "dev_null": "/dev/null",
        "proc": "/proc/x.json",
        "root_file": "/proc/self/status",
        "dot": ".",
        "trailing_slash": f"{root}/adir/",
        "file_parent": f"{root}/a_file/out.x",
    }
    return flag, paths[shape]


def test_generated_output_paths(tmp_path_factory, capsys):
    counts = CASES.setdefault("out-paths", Counter())
    root = tmp_path_factory.mktemp("outputs")
    (root / "adir").mkdir()
    (root / "a_file").write_text("x")
    cwd = os.getcwd()

    @settings(max_examples=examples(20), **SETTINGS)
    @given(output_path(str(root)))
    def case(flag_path):
        flag, path = flag_path
        os.chdir(root)
        try:
            with no_hang(60):
                code, out, err = run_cli(capsys, [*RUN, flag, path])
        finally:
            os.chdir(cwd)
        check_outcome(code, out, err, counts)
        if code == 2:
            assert "Scenario 2:" not in out, "the run went ahead of a bad output path"

    case()
    assert counts["exit 2"] > 0 and counts["exit 0"] > 0


# ----------------------------------------------------------------------------- flag values
NUMBER_FLAGS = {
    "--dt": 1, "--duration": 1, "--slip": 1, "--disturbance": 2, "--initial-error": 3,
    "--control-period": 1, "--fps": 1, "--replay-speed": 1, "--port": 1, "--ticks": 1,
    "--encoder-noise": 1,
}  # fmt: skip
VALUES = [*HOSTILE_NUMBERS, "1e-300", "1e300", "-1e300", "1e9"]
#: Values each flag takes in a normal run (half the draws).
GOOD = {"--dt": "0.002", "--duration": "0.02", "--slip": "0.05", "--disturbance": "0.01",
        "--initial-error": "0.1", "--control-period": "0.004", "--fps": "10",
        "--replay-speed": "2", "--port": "7100", "--ticks": "512",
        "--encoder-noise": "0.001"}  # fmt: skip


@st.composite
def flag_values(draw):
    args = []
    for _ in range(draw(st.integers(1, 2))):
        flag = draw(st.sampled_from(sorted(NUMBER_FLAGS)))
        good = draw(st.booleans())
        args += [flag, *(GOOD[flag] if good else draw(st.sampled_from(VALUES))
                         for _ in range(NUMBER_FLAGS[flag]))]  # fmt: skip
    if draw(st.booleans()):
        args.append("--odometry")
    return args


def test_generated_flag_values(capsys):
    counts = CASES.setdefault("cli-flags", Counter())

    @settings(max_examples=examples(25), **SETTINGS)
    @given(flag_values())
    def case(args):
        full = ["scenario", "2", "--duration", "0.01", *args, "--json", "-"]
        with no_hang():
            code, out, err = run_cli(capsys, full)
        check_outcome(code, out, err, counts)

    case()
    assert counts["exit 2"] > 0 and counts["exit 0"] > 0


# ----------------------------------------------------------------------------- .npz logs
@pytest.fixture(scope="module")
def log_bytes(paper_robot) -> bytes:
    from test_files_confined import still_log

    buffer = io.BytesIO()
    np.savez_compressed(buffer, **still_log(paper_robot).arrays())
    return buffer.getvalue()


@st.composite
def mutated_npz(draw, data: bytes):
    op = draw(st.sampled_from(["truncate", "flip", "drop", "retype", "reshape", "garbage"]))
    if op == "truncate":
        return data[: draw(st.integers(0, len(data) - 1))]
    if op == "flip":
        i = draw(st.integers(0, len(data) - 1))
        return data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1 :]
    arrays = dict(np.load(io.BytesIO(data), allow_pickle=False))
    name = draw(st.sampled_from(sorted(arrays)))
    if op == "drop":
        del arrays[name]
    elif op == "retype":
        arrays[name] = np.array(draw(st.sampled_from(["text", "1e999", ""])))
    elif op == "reshape":
        arrays[name] = np.zeros(draw(st.sampled_from([(0,), (7,), (3, 0), (2, 2, 2)])))
    else:
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w") as archive:
            archive.writestr(name + ".npy", os.urandom(draw(st.integers(0, 64))))
        return buffer.getvalue()
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def test_mutated_npz_logs(tmp_path_factory, log_bytes, paper_robot):
    from wmm_pin.viz.animation import check_logs

    counts = CASES.setdefault("npz-logs", Counter())
    folder = tmp_path_factory.mktemp("npz")

    @settings(max_examples=examples(60), **SETTINGS)
    @given(mutated_npz(log_bytes))
    def case(data):
        path = folder / "log.npz"
        path.write_bytes(data)
        try:
            with no_hang():
                log = Log.load_npz(path)
                check_logs([paper_robot], [log])
        except WmmError as exc:
            assert str(exc).strip()
            counts[type(exc).__name__] += 1
        else:
            counts["valid"] += 1

    case()
    assert counts["InvalidParameter"] > 0
