"""Sweeps: building, streaming to JSON lines, resuming, failing runs, Dask against the pool."""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from wmm_pin import InvalidParameter
from wmm_pin.experiments import run_point
from wmm_pin.experiments.sweep_file import load_sweep
from wmm_pin.sweep import (
    RESULTS_FILE,
    Sweep,
    SweepInterrupted,
    read_results,
    run_id,
    run_sweep,
    summarize,
)

SWEEP_FLAGS = ["--scenario", "2", "--initial-error-range", "0.3", "0.3", "0.3",
               "--disturbance", "0.05", "0.1", "--dt", "0.005", "--seed", "11"]  # fmt: skip


def wmm(*args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "wmm_pin.cli", *args],
        capture_output=True, text=True, timeout=300, **kwargs,
    )  # fmt: skip


def lines(folder):
    return [json.loads(line) for line in (folder / RESULTS_FILE).read_text().splitlines()]


def fake_run(experiment):
    """Cheap stand-in: fails when asked to, else echoes a number from the experiment."""
    gain = experiment["gains"]["gamma_y"]
    if gain < 0:
        raise RuntimeError("negative gain")
    e = experiment["scenario"]["initial_error"]
    return {"time_to_1mm_s": None if gain > 5 else 1.0 + e[0], "time_to_1cm_s": 1.0}


BASE = {"scenario": {"name": "2"}, "sim": {"dt": 0.002}}


def dying_run(experiment):
    """Kills its worker process on the first grid point (as an out-of-memory kill would)."""
    if experiment["gains"]["gamma_y"] < 0:
        os._exit(1)
    return fake_run(experiment)


def fake_sweep(samples=3, gains=(-1.0, 4.0, 6.0)):
    return Sweep.build(
        BASE,
        grid={"gains.gamma_y": list(gains)},
        ranges={"scenario.initial_error": [[-0.1, 0.1], [-0.2, 0.0], [0.0, 0.0]]},
        samples=samples,
        seed=5,
    )


# ----------------------------------------------------------------------------- building
def test_build_is_deterministic_and_within_the_ranges():
    first, second = fake_sweep(), fake_sweep()
    assert len(first) == 9
    assert [r.run_id for r in first.runs] == [r.run_id for r in second.runs]
    assert [r.params for r in first.runs] == [r.params for r in second.runs]
    for run in first.runs:
        xe, ye, phie = run.params["scenario.initial_error"]
        assert -0.1 <= xe <= 0.1 and -0.2 <= ye <= 0.0 and phie == 0.0
        assert run.experiment["sim"]["seed"] == run.seed
        assert run.experiment["gains"]["gamma_y"] == run.params["gains.gamma_y"]
        assert run.run_id == run_id(run.experiment)  # the id is the experiment's content
    assert {r.params["gains.gamma_y"] for r in first.runs} == {-1.0, 4.0, 6.0}
    assert len({r.seed for r in first.runs}) == 9
    assert BASE == {"scenario": {"name": "2"}, "sim": {"dt": 0.002}}  # not mutated
    assert fake_sweep(gains=(4.0, 6.0)).digest() != first.digest()


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"samples": 0}, "samples"),
        ({"ranges": {"sim.slip": [0.5, 0.1]}}, "sim.slip"),
        ({"ranges": {"sim.slip": "wide"}}, "sim.slip"),
        ({"grid": {"gains.gamma_y": []}}, "gains.gamma_y"),
        ({"grid": {"sim..dt": [1]}}, "sim..dt"),
        ({"grid": {"sim.dt.x": [1]}}, "sim.dt.x"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_sweeps_name_the_field(kwargs, field):
    base = {"sim": {"dt": 0.002}}
    with pytest.raises(InvalidParameter, match=f"^{field.replace('.', '[.]')}"):
        Sweep.build(base, **kwargs)


# ----------------------------------------------------------------------------- running
def test_results_stream_failures_are_recorded_and_resume_skips_done_runs(tmp_path):
    sweep = fake_sweep()
    with cf.ThreadPoolExecutor(2) as pool:
        outcome = run_sweep(sweep, fake_run, tmp_path, executor=pool)
    assert (outcome.total, outcome.ran, outcome.failed) == (9, 9, 3)
    records = lines(tmp_path)
    assert sorted(r["index"] for r in records) == list(range(9))
    failed = [r for r in records if r["status"] == "failed"]
    assert {r["params"]["gains.gamma_y"] for r in failed} == {-1.0}
    assert all("negative gain" in r["error"] for r in failed)
    # started again: nothing to do, nothing appended
    calls = []

    def counting(experiment):
        calls.append(experiment)
        return fake_run(experiment)

    with cf.ThreadPoolExecutor(2) as pool:
        again = run_sweep(sweep, counting, tmp_path, executor=pool)
    assert (again.skipped, again.ran, calls) == (9, 0, [])
    assert len(lines(tmp_path)) == 9
    with cf.ThreadPoolExecutor(2) as pool:
        retried = run_sweep(sweep, counting, tmp_path, executor=pool, retry_failed=True)
    assert retried.ran == 3 and len(calls) == 3


def test_a_dead_worker_stops_the_sweep_without_recording_runs_that_never_ran(tmp_path):
    sweep = fake_sweep(samples=2, gains=(4.0, 6.0, -1.0))  # the dying runs come last
    with pytest.raises(SweepInterrupted, match="start the sweep again"):
        run_sweep(sweep, dying_run, tmp_path, workers=2)
    records = lines(tmp_path)
    assert all(r["status"] == "ok" for r in records) and len(records) <= 4
    outcome = run_sweep(sweep, fake_run, tmp_path, workers=2)  # resumed with a working function
    assert outcome.skipped == len(records) and outcome.ran == 6 - len(records)
    assert outcome.failed == 2


def test_a_truncated_last_line_is_dropped_and_that_run_redone(tmp_path):
    sweep = fake_sweep(samples=1)
    with cf.ThreadPoolExecutor(1) as pool:
        run_sweep(sweep, fake_run, tmp_path, executor=pool)
    path = tmp_path / RESULTS_FILE
    text = path.read_text()
    path.write_text(text[: len(text) - 20])  # killed in the middle of the last line
    assert len(read_results(tmp_path)) == 2
    with cf.ThreadPoolExecutor(1) as pool:
        outcome = run_sweep(sweep, fake_run, tmp_path, executor=pool)
    assert (outcome.skipped, outcome.ran) == (2, 1)
    assert sorted(r["index"] for r in lines(tmp_path)) == [0, 1, 2]


def test_a_folder_of_another_sweep_is_refused(tmp_path):
    with cf.ThreadPoolExecutor(1) as pool:
        run_sweep(fake_sweep(samples=1), fake_run, tmp_path, executor=pool)
        with pytest.raises(InvalidParameter, match="^out: .*different sweep"):
            run_sweep(fake_sweep(samples=2), fake_run, tmp_path, executor=pool)


def test_summary_counts_match_the_records(tmp_path):
    sweep = fake_sweep()
    with cf.ThreadPoolExecutor(2) as pool:
        run_sweep(sweep, fake_run, tmp_path, executor=pool)
    summary = summarize(read_results(tmp_path))
    # independent count: gamma_y = 4 converges to 1 mm, 6 only to 1 cm, -1 fails
    assert (summary["runs"], summary["failed"]) == (9, 3)
    assert summary["converged_1mm_fraction"] == pytest.approx(3 / 9)
    assert summary["converged_1cm_fraction"] == pytest.approx(6 / 9)
    times = sorted(1.0 + r.params["scenario.initial_error"][0] for r in sweep.runs
                   if r.params["gains.gamma_y"] == 4.0)  # fmt: skip
    assert summary["time_to_1mm_s_median"] == pytest.approx(times[1])


def test_summary_distributions_are_over_the_successful_runs():
    # independent: numpy's percentile of the values written, non-finite and missing ones dropped
    peaks = [0.5, 1.5, 2.5, 0.25, float("inf"), None]
    records = [
        {"id": str(i), "index": i, "status": "ok", "metrics": {"peak_w": p, "peak_v": 0.7}}
        for i, p in enumerate(peaks)
    ] + [{"id": "x", "index": 9, "status": "failed", "metrics": None}]
    summary = summarize(records)
    finite = [0.5, 1.5, 2.5, 0.25]
    assert summary["peak_w"] == {
        "runs": 4,
        "median": pytest.approx(float(np.median(finite))),
        "p95": pytest.approx(float(np.percentile(finite, 95))),
        "max": 2.5,
    }
    assert summary["peak_v"]["max"] == 0.7 and summary["peak_v"]["runs"] == 6
    assert summary["tv_w_over_tv_wd"] is None  # no run recorded it


def failing_above_five(experiment):
    """A run that fails for gamma_y > 5 (valid in a file: the failure comes at run time)."""
    if experiment["gains"]["gamma_y"] > 5:
        raise RuntimeError("diverged")
    return {"time_to_1mm_s": 1.0, "time_to_1cm_s": 1.0}


def test_a_sweep_with_failed_runs_exits_nonzero(tmp_path, monkeypatch, capsys):
    """The results keep every run; the exit status tells a script that some failed."""
    import wmm_pin.experiments
    from wmm_pin.cli import main

    monkeypatch.setattr(wmm_pin.experiments, "run_point", failing_above_five)  # forked workers
    path = tmp_path / "sweep.toml"
    path.write_text(
        '[sweep]\nsamples = 1\n[experiment.scenario]\nname = "2"\n'
        '[grid]\n"gains.gamma_y" = [4.0, 6.0, 7.0]\n'
    )
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 1
    err = capsys.readouterr().err
    assert "sweep: 2 of 3 runs failed" in err, err
    records = lines(tmp_path / "out")
    assert sorted(r["status"] for r in records) == ["failed", "failed", "ok"]
    # resumed: nothing to run, the failures are still there (the review's case)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 1
    assert "sweep: 2 of 3 runs failed" in capsys.readouterr().err
    path.write_text(path.read_text().replace("6.0, 7.0", "3.0"))  # only runs that succeed
    assert main(["sweep", str(path), "--out", str(tmp_path / "ok"), "--workers", "1"]) == 0


# ----------------------------------------------------------------------------- real runs
def test_run_point_is_a_scenario_run():
    metrics = run_point({"scenario": {"name": "2"}, "sim": {"dt": 0.002, "duration": 1.0}})
    assert metrics["steps"] == 500 and metrics["max_pos_error_m"] == pytest.approx(
        (0.2**2 + 0.6**2) ** 0.5, rel=1e-9
    )


@pytest.fixture(scope="module")
def pool_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("pool")
    result = wmm("sweep", *SWEEP_FLAGS, "--samples", "20", "--workers", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "20 run now (0 failed)" in result.stdout
    return out


def test_sweep_report(pool_results, tmp_path):
    report = tmp_path / "report.json"
    result = wmm("sweep-report", str(pool_results), "--json", str(report))
    assert result.returncode == 0, result.stderr
    summary = json.loads(report.read_text())
    records = lines(pool_results)
    assert summary["runs"] == 20 and summary["failed"] == 0
    converged = [r for r in records if r["metrics"]["time_to_1mm_s"] is not None]
    assert summary["converged_1mm_fraction"] == len(converged) / 20
    converged = [r for r in records if r["metrics"]["time_to_1cm_s"] is not None]
    assert summary["converged_1cm_fraction"] == len(converged) / 20
    assert f"converged to 1 cm: {len(converged)} (" in result.stdout
    # the text gives each metric's spread over the runs, computed here from the records
    peaks = np.array([r["metrics"]["peak_w"] for r in records])
    rows = [line.split() for line in result.stdout.splitlines()]
    row = next(r for r in rows if r[:1] == ["peak_w"])
    assert row[1] == "20"
    np.testing.assert_allclose(
        [float(v) for v in row[2:5]],
        [np.median(peaks), np.percentile(peaks, 95.0), peaks.max()],
        rtol=1e-3,
    )
    for name in ("convergence.png", "time_to_1mm.png"):
        assert (pool_results / name).stat().st_size > 10_000
    # the amplitudes drawn lie in the ranges asked for
    for r in records:
        a_v, a_w = r["experiment"]["sim"]["disturbance"]
        assert 0 <= a_v <= 0.05 and 0 <= a_w <= 0.1


def test_dask_cluster_gives_the_pool_results(pool_results, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:  # fmt: skip
        result = wmm("sweep", *SWEEP_FLAGS, "--samples", "20", "--scheduler",
                     cluster.scheduler_address, "--out", str(tmp_path))  # fmt: skip
    assert result.returncode == 0, result.stderr

    def by_id(folder):
        return {r["id"]: r for r in lines(folder)}

    pool, dask = by_id(pool_results), by_id(tmp_path)
    assert pool.keys() == dask.keys() and len(pool) == 20
    for key, record in pool.items():
        assert record["seed"] == dask[key]["seed"]
        assert record["params"] == dask[key]["params"]
        pool_metrics = {k: v for k, v in record["metrics"].items() if k != "wall_s"}
        dask_metrics = {k: v for k, v in dask[key]["metrics"].items() if k != "wall_s"}
        assert pool_metrics == dask_metrics  # bit for bit


def test_killed_sweep_restarts_without_redoing_finished_runs(tmp_path):
    args = [sys.executable, "-m", "wmm_pin.cli", "sweep", *SWEEP_FLAGS, "--samples", "24",
            "--duration", "4", "--workers", "2", "--out", str(tmp_path)]  # fmt: skip
    process = subprocess.Popen(
        args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    results = tmp_path / RESULTS_FILE
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if results.is_file() and results.read_text().count("\n") >= 8:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the sweep wrote no results")
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the sweep and its pool, at once
        process.wait(timeout=30)
    before = read_results(tmp_path)
    assert 8 <= len(before) < 24
    result = wmm("sweep", *SWEEP_FLAGS, "--samples", "24", "--duration", "4", "--workers", "2",
                 "--out", str(tmp_path))  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f"{len(before)} already done, {24 - len(before)} run now" in result.stdout
    after = lines(tmp_path)
    ids = [r["id"] for r in after]
    assert len(ids) == len(set(ids)) == 24  # every run once: none redone
    assert [r["id"] for r in after[: len(before)]] == [r["id"] for r in before]


def test_sweep_file(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        "[sweep]\nsamples = 2\nseed = 3\n"
        '[experiment.scenario]\nname = "2"\n[experiment.sim]\ndt = 0.002\nduration = 0.5\n'
        '[grid]\n"gains.gamma_y" = [4.0, 6.0]\n'
        '[random]\n"sim.disturbance" = [[0.0, 0.05], [0.0, 0.1]]\n'
    )
    sweep = load_sweep(path)
    assert len(sweep) == 4
    out = tmp_path / "out"
    result = wmm("sweep", str(path), "--out", str(out), "--workers", "1")
    assert result.returncode == 0, result.stderr
    assert sorted(r["params"]["gains.gamma_y"] for r in lines(out)) == [4.0, 4.0, 6.0, 6.0]


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[sweep]\nsample = 3\n", "sweep.sample"),
        ("[sweeps]\n", "sweeps"),
        ('[grid]\n"gains.gama_y" = [1.0]\n', "gains.gama_y"),
        ('[random]\n"sim.slip" = [1.0, 1.5]\n', "sim.slip"),
        ('[grid]\n"sim.dt" = [0.002, -1.0]\n', "sim.dt"),
        ("[experiment.sim]\ndt = nan\n", "sim.dt"),
        ("[experiment\n", "sweep"),
        ('[grid]\n"robots" = ["x"]\n', "robots"),
    ],
)
def test_bad_sweep_files_name_the_field(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidParameter, match=f"^{field.replace('.', '[.]')}"):
        load_sweep(path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--scenario", "2", "--workers", "0"], "--workers"),
        (["--scenario", "2", "--samples", "0"], "samples"),
        (["--scenario", "2", "--disturbance", "-1", "0"], "--disturbance"),
        (["--scenario", "2", "--dt", "nan"], "sim.dt"),
        (["--scenario", "2", "--encoder-noise", "0.01"], "sim.encoder_noise"),
        (["--scenario", "2", "--odometry-ticks", "0"], "sim.odometry_ticks"),
        ([], "give a sweep file or --scenario"),
        (["missing.toml"], "file not found"),
        (
            ["--scenario", "2", "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"],
            "--scheduler",
        ),
    ],
)
def test_bad_sweep_arguments(tmp_path, capsys, args, message):
    from wmm_pin.cli import main

    assert main(["sweep", *args, "--out", str(tmp_path / "o")]) == 2
    assert message in capsys.readouterr().err


def test_interrupted_sweep_stops_cleanly_and_resumes(tmp_path):
    args = [sys.executable, "-m", "wmm_pin.cli", "sweep", *SWEEP_FLAGS, "--samples", "24",
            "--duration", "4", "--workers", "2", "--out", str(tmp_path)]  # fmt: skip
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = tmp_path / RESULTS_FILE
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if results.is_file() and results.read_text().count("\n") >= 4:
            break
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)  # Ctrl-C: the sweep's own process only
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and "interrupted" in stderr
    before = lines(tmp_path)  # every line whole
    assert 4 <= len(before) < 24
    result = wmm("sweep", *SWEEP_FLAGS, "--samples", "24", "--duration", "4", "--workers", "2",
                 "--out", str(tmp_path))  # fmt: skip
    assert result.returncode == 0, result.stderr
    ids = [r["id"] for r in lines(tmp_path)]
    assert len(ids) == len(set(ids)) == 24


# ----------------------------------------------------------------------------- hostile hands
def children_of(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as handle:
                    fields = handle.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                found.append(int(entry))
    return found


def gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs Linux /proc")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_pool_workers_die_with_the_sweep(tmp_path, signum):
    """Workers stayed alive for 33 s (SIGTERM) and 78 s (SIGKILL) after their sweep died."""
    args = [sys.executable, "-m", "wmm_pin.cli", "sweep", *SWEEP_FLAGS, "--samples", "8",
            "--duration", "30", "--workers", "2", "--out", str(tmp_path)]  # fmt: skip
    process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while len(workers) < 2 and time.monotonic() < deadline:
            workers = children_of(process.pid)
            time.sleep(0.1)
        assert len(workers) >= 2, "the pool did not start"
        time.sleep(0.5)  # the workers are running runs
        process.send_signal(signum)  # the sweep only, not its process group
        process.wait(timeout=30)
        deadline = time.monotonic() + 5
        while not all(gone(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert all(gone(w) for w in workers), "a worker outlived its sweep"
    finally:
        for pid in [process.pid, *workers]:
            if not gone(pid):
                os.kill(pid, signal.SIGKILL)


def test_a_second_sweep_on_a_busy_folder_is_refused(tmp_path):
    """Two sweeps on one folder both ran every run (12 records for 6 ids)."""
    import threading

    started, release = threading.Event(), threading.Event()

    def slow_run(experiment):
        started.set()
        release.wait(10)
        return fake_run(experiment)

    sweep = fake_sweep(samples=2, gains=(4.0,))
    with cf.ThreadPoolExecutor(1) as pool:
        first = threading.Thread(target=run_sweep, args=(sweep, slow_run, tmp_path),
                                 kwargs={"executor": pool})  # fmt: skip
        first.start()
        assert started.wait(10)
        try:
            with pytest.raises(InvalidParameter, match="^out: .* is in use by another sweep"):
                run_sweep(sweep, fake_run, tmp_path, executor=pool)
        finally:
            release.set()
            first.join(10)
    assert len(lines(tmp_path)) == 2  # each run once
    assert run_sweep(sweep, fake_run, tmp_path, executor=cf.ThreadPoolExecutor(1)).skipped == 2


def test_more_workers_than_runs_or_cores_allow(tmp_path, monkeypatch):
    """``--workers 100`` on a one-run sweep started 100 processes."""
    sizes = []

    class Recording(cf.ProcessPoolExecutor):
        def __init__(self, max_workers=None, **kwargs):
            sizes.append(max_workers)
            super().__init__(max_workers, **kwargs)

    monkeypatch.setattr(cf, "ProcessPoolExecutor", Recording)
    cores = os.cpu_count() or 1
    with pytest.raises(InvalidParameter, match=f"^workers: {4 * cores + 1} is more than 4 per"):
        run_sweep(fake_sweep(samples=1, gains=(4.0,)), fake_run, tmp_path, workers=4 * cores + 1)
    outcome = run_sweep(fake_sweep(samples=1, gains=(4.0,)), fake_run, tmp_path, workers=4)
    assert outcome.ran == 1 and sizes == [1]  # one run: one process, not four
