"""bench/mainjob.py, the main job's budget benchmark: its machinery works (a dry run, no budget checked)."""

import os
import subprocess
import sys

BENCH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "bench", "mainjob.py")


def test_the_benchmark_runs_fresh_processes_and_prints_their_stages(tmp_path):
    got = subprocess.run([sys.executable, BENCH, "--dry", "--cases", "c,d"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=1200)  # fmt: skip
    assert got.returncode == 0, got.stdout + got.stderr
    lines = got.stdout.splitlines()
    for case in ("c", "d"):
        run = next(ln for ln in lines if ln.strip().startswith(f"({case}) run 1:"))
        assert "s wall" in run and "s CPU" in run and "ground truth" in run and "renders" in run, run
        assert any(ln.startswith(f"({case}) median") and "dry run" in ln for ln in lines), lines


def test_an_unknown_case_is_refused():
    got = subprocess.run([sys.executable, BENCH, "--cases", "x"], capture_output=True, text=True)
    assert got.returncode == 2 and "--cases: unknown x" in got.stderr
