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


def test_the_dry_run_names_this_environments_own_kernel_cache():
    import warp as wp

    sys.path.insert(0, os.path.dirname(BENCH))
    try:
        from mainjob import own_kernel_cache
    finally:
        sys.path.pop(0)
    env = dict(os.environ, WARP_CACHE_PATH=own_kernel_cache())
    code = "import warp as w; w.config.log_level = w.LOG_ERROR; w.init(); print(w.config.kernel_cache_dir)"
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert got.stdout.strip().splitlines()[-1] == os.path.realpath(wp.config.kernel_cache_dir)
