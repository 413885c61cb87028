"""texsim sweep surviving a worker killed mid-task and a disk that fills mid-sweep: the damage is
recorded or reported in one line, and a rerun of the same command completes the sweep with no row
lost or duplicated."""

import errno
import json
import os
import subprocess
import sys
import time

import psutil
import pytest
from sweep_rows import results, rows

from sampling.cli import main
from sampling.sweep import store

# Up to 3 tasks, each writes its report as it runs: one phase, no reruns for reports.


def _argv(out, tasks):
    textures = ",".join(f"procedural:checkerboard:{s}" for s in (16, 24, 32)[:tasks])
    return ["sweep", "--scenes", "plane", "--textures", textures, "--sizes", "16x16", "--filters", "bilinear",
            "--derivatives", "exact", "--repeats", "1", "--truth-strata", "16", "--out", str(out)]  # fmt: skip


@pytest.fixture(scope="module")
def scheduler():
    """A scheduler whose one worker is a thread of this process: the reruns skip a worker's start-up."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


@pytest.fixture
def one_thread(monkeypatch):
    # a task sets TEXSIM_THREADS to its worker's threads when unset: here the worker is this process
    monkeypatch.setenv("TEXSIM_THREADS", "1")


def _mtimes(out):
    return {f.name: f.stat().st_mtime_ns for f in results(out)}


def _rerun_completes(out, tasks, scheduler, kept, capfd):
    """Rerun the sweep; it runs only the tasks whose results are not complete and loses none."""
    capfd.readouterr()
    assert main([*_argv(out, tasks), "--scheduler", scheduler]) == 0
    err = capfd.readouterr().err
    assert f"{tasks} tasks, {len(kept)} already done, {tasks - len(kept)} to run" in err, err
    got = rows(out)
    assert len(got) == tasks and len({(r["task_id"], r["name"]) for r in got}) == tasks
    assert all((out / "results" / name).stat().st_mtime_ns == ns for name, ns in kept.items())
    assert not list((out / "failures").iterdir())
    assert [t["state"] for t in json.loads((out / "sweep.json").read_text())["tasks"]] == ["done"] * tasks


def test_a_worker_killed_mid_task_fails_its_tasks_in_one_line_and_a_rerun_completes_the_rest(
    tmp_path, scheduler, one_thread, capfd
):
    out, tasks = tmp_path / "out", 2
    # Dask retries a dead worker's task on another (3 deaths by default); with no retry allowed the
    # kill must surface as the sweep's recorded failure of every task that worker held.
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    proc = subprocess.Popen([sys.executable, "-m", "sampling.cli", *_argv(out, tasks), "--workers", "1"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not (out / "results").is_dir() or not results(out):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()
            time.sleep(0.05)
        workers = [p for p in psutil.Process(proc.pid).children(recursive=True)
                   if any("spawn_main" in part for part in p.cmdline())]  # fmt: skip
        assert len(workers) == 1, workers
        workers[0].kill()  # SIGKILL: the worker cannot say goodbye
        _, stderr = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    failures = [json.loads(f.read_text()) for f in (out / "failures").glob("*.json")]
    kept = _mtimes(out)
    assert len(failures) == 1 and len(kept) == 1, stderr.decode()  # the task it ran when it died
    assert proc.returncode == 1  # the exit status counts the failed tasks
    for failure in failures:
        assert failure["error"].startswith("KilledWorker") and "\n" not in failure["error"], failure
    assert f"1 of {tasks} tasks failed" in stderr.decode()
    assert "Dask dashboard: http://127.0.0.1:" in stderr.decode()  # the local cluster's, printed
    _rerun_completes(out, tasks, scheduler, kept, capfd)


def test_a_full_disk_stops_the_sweep_in_one_line_naming_out_and_a_rerun_resumes(
    tmp_path, scheduler, one_thread, monkeypatch, capfd
):
    out, tasks = tmp_path / "out", 3
    real = store.atomic_write
    parquet = []

    def fills_on_the_second_result(path, write, suffix=""):
        if suffix == ".parquet":
            parquet.append(path)
        if suffix != ".parquet" or len(parquet) != 2:
            return real(path, write, suffix)

        def half_then_full(tmp):  # what pyarrow raises when the disk fills under it, half a file written
            write(tmp)
            with open(tmp, "r+b") as fh:
                fh.truncate(os.path.getsize(tmp) // 2)
            raise OSError(errno.ENOSPC, "Error writing bytes to file. Detail: [errno 28] No space left on device")

        return real(path, half_then_full, suffix)

    monkeypatch.setattr(store, "atomic_write", fills_on_the_second_result)
    capfd.readouterr()
    assert main([*_argv(out, tasks), "--scheduler", scheduler]) == 2
    err = capfd.readouterr().err
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    assert "Traceback" not in err, err
    assert last.startswith(f"texsim: error: --out {out}: No space left on device") and "1 of 3 tasks" in last, last
    kept = _mtimes(out)
    assert len(kept) == 1 and not [f for f in os.listdir(out / "results") if f.startswith(".")]
    assert not list((out / "failures").iterdir())  # the disk's failure is not the task's
    monkeypatch.setattr(store, "atomic_write", real)
    _rerun_completes(out, tasks, scheduler, kept, capfd)

