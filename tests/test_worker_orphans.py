"""Worker processes end when the run that started them dies, however it dies (here: SIGKILL)."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

SCRIPT = """
import json, os, sys, time
from multiprocessing import resource_tracker

from sampling.report.metrics import ScoreWorkers
from sampling.report.workers import end_with_parent, spawn_context

def idle(parent_pid):  # a Process target as KernelWarmer's: end_with_parent first
    end_with_parent(parent_pid)
    time.sleep(600)

def main():
    scores = ScoreWorkers(2)
    ctx = spawn_context()
    warmer = ctx.Process(target=idle, args=(os.getpid(),), daemon=True)
    warmer.start()
    deadline = time.monotonic() + 120
    while len(scores._pool._processes) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    pids = [*scores._pool._processes, warmer.pid, resource_tracker._resource_tracker._pid]
    with open(sys.argv[1] + ".part", "w") as fh:  # the test reads the file as soon as it exists: whole
        json.dump(pids, fh)
    os.replace(sys.argv[1] + ".part", sys.argv[1])
    time.sleep(600)

if __name__ == "__main__":
    main()
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended (its reaper is not us)
    except FileNotFoundError:
        return False


def test_score_workers_and_the_resource_tracker_end_when_the_run_is_killed(tmp_path):
    script, ready = tmp_path / "run.py", tmp_path / "pids.json"
    script.write_text(textwrap.dedent(SCRIPT))
    proc = subprocess.Popen([sys.executable, str(script), str(ready)], start_new_session=True)
    try:
        deadline = time.monotonic() + 180
        while not ready.exists():
            assert proc.poll() is None and time.monotonic() < deadline, "the run never started its workers"
            time.sleep(0.1)
        pids = json.loads(ready.read_text())
        assert len(pids) == 4 and all(_alive(p) for p in pids), pids
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        deadline = time.monotonic() + 30
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [p for p in pids if _alive(p)]
        assert left == [], f"still running 30 s after the run was killed: {left} of {pids}"
    finally:
        for pid in json.loads(ready.read_text()) if ready.exists() else []:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
