"""The main job's budgets: ``texsim compare`` from nothing, with warm kernels, and with both caches warm.

Each case runs ``texsim compare`` (the default scene and configuration set) in fresh processes,
``--runs`` times, with its own cache folders (a fresh ``XDG_CACHE_HOME``, which Warp's kernel cache
and texsim's truth cache both live under, and ``TEXSIM_CACHE_DIR`` / ``WARP_CACHE_PATH`` pointing
inside it), and compares the median wall-clock time with the budget:

- (a) from nothing: empty Warp kernel cache, empty truth cache (<= 120 s);
- (b) Warp kernels cached, truth cache empty (<= 45 s);
- (c) both warm (<= 15 s);
- (d) ``--size 160x100``, both warm (<= 5 s).

"From nothing" here means empty caches in the installed virtual environment: creating the
environment (``pip install -e .``, about 50 s on the 2-core machine) is not timed unless
``--venv`` is given, which builds a fresh one per run of (a) and adds its seconds to the line.
Every run prints its wall and CPU seconds (user + sys of the process and its workers) and the
stages ``TEXSIM_STAGES=1`` reports, and checks its results.json: the medians of the rank time
(``settings.timing.rank_key``) order nearest_mipmap_nearest < bilinear < trilinear < aniso16-gl <
ewa, each one's q3 below the next one's q1, and the floor (``settings.timing.floor_s``) is at most
10 % of trilinear's ``time_s``. The exit status is 1 when a median is over its budget or a check
fails in any run at the default size ((a) to (c); (d)'s 160x100 frames are printed, not checked:
there a frame's fixed cost, not the filter, sets the times).
``--dry`` runs each case once on a tiny image (the plane, 32x24) and checks only that the
machinery works (what tests/test_mainjob.py runs).

    python bench/mainjob.py                 # all four, median of 3
    python bench/mainjob.py --cases c,d --runs 5
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field

CASES = {
    "a": ("from nothing (empty Warp and truth caches)", 120.0),
    "b": ("Warp kernels cached, truth cache empty", 45.0),
    "c": ("both caches warm", 15.0),
    "d": ("--size 160x100, both caches warm", 5.0),
}
STAGES = re.compile(r"^stages \(s\): (.*)$", re.M)
COMPILE = re.compile(r"^compile: .*$", re.M)


@dataclass
class Run:
    """One ``texsim compare`` process: its seconds and what it printed about its stages."""

    wall_s: float
    cpu_s: float
    stages: dict[str, float] = field(default_factory=dict)
    compile_line: str = ""
    venv_s: float = 0.0
    checks: list[tuple[str, bool]] = field(default_factory=list)


def _env(root: str, warp_dir: str, truth_dir: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update(XDG_CACHE_HOME=root, WARP_CACHE_PATH=warp_dir, TEXSIM_CACHE_DIR=truth_dir, TEXSIM_STAGES="1")
    return env


def _stages(text: str) -> dict[str, float]:
    found = STAGES.findall(text)
    out: dict[str, float] = {}
    for item in found[-1].split(", ") if found else []:
        name, _, value = item.rpartition(" ")
        try:
            out[name] = float(value)
        except ValueError:
            continue
    # the per-configuration renders as one figure: 17 lines of them say little
    renders = [k for k in out if k.startswith("render ")]
    if renders:
        out["renders"] = sum(out.pop(k) for k in renders)
    return out


def compare_once(args: list[str], env: dict[str, str], workdir: str, python: str = sys.executable) -> Run:
    """Run ``texsim compare ARGS`` in a fresh process; its seconds, CPU seconds and stages."""
    out = os.path.join(workdir, "report")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    got = subprocess.run([python, "-m", "sampling.cli", "compare", *args, "--out", out], env=env, cwd=workdir,
                         capture_output=True, text=True)  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if got.returncode != 0:
        raise SystemExit(f"texsim compare {' '.join(args)} failed ({got.returncode}):\n{got.stderr[-3000:]}")
    text = got.stderr.replace("\r", "\n")
    line = COMPILE.findall(text)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with open(os.path.join(out, "results.json"), encoding="utf-8") as fh:
        results = json.load(fh)
    return Run(wall, cpu, _stages(text), line[-1] if line else "", checks=timing_checks(results))


def timing_checks(results: dict) -> list[tuple[str, bool]]:
    """The time axis's checks on one run's results.json: the ordering beyond spreads, the floor's share."""
    from replay_timing import FLOOR_BOUND, checks  # bench/, this script's folder

    timing = results["settings"]["timing"]
    rows = {r["name"]: r for r in results["results"]}
    out = checks(rows, timing.get("rank_key", "time_s"))
    if timing.get("floor_s") is not None and "trilinear" in rows:
        share = timing["floor_s"] / rows["trilinear"]["time_s"]
        out.append((f"floor {timing['floor_s'] * 1e3:.2f} ms = {share:.1%} of trilinear's time_s "
                    f"(<= {FLOOR_BOUND:.0%})", share <= FLOOR_BOUND))  # fmt: skip
    return out


def _fresh_venv(root: str) -> tuple[str, float]:
    """A new virtual environment with texsim installed (editable) from this checkout; its python and seconds."""
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    t0 = time.perf_counter()
    venv = os.path.join(root, "venv")
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    python = os.path.join(venv, "bin", "python")
    subprocess.run([python, "-m", "pip", "install", "-q", "-e", repo], check=True)
    return python, time.perf_counter() - t0


def own_kernel_cache() -> str:
    """What ``WARP_CACHE_PATH`` must name for this environment's own Warp kernel cache (``--dry``'s (b) to (d)).

    Warp keeps its kernels in a folder named for its version inside ``WARP_CACHE_PATH`` (or its
    default cache root), so that is the folder's parent, not the folder.
    """
    code = ("import os, warp as w; w.config.log_level = w.LOG_ERROR; w.init(); d = w.config.kernel_cache_dir; "
            "print(os.path.dirname(d) if os.path.basename(d) == w.config.version else d)")  # fmt: skip
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return got.stdout.strip().splitlines()[-1]


def run_case(case: str, runs: int, compare_args: list[str], base: str, venv: bool = False,
             warp_warm: str | None = None) -> list[Run]:  # fmt: skip
    """``runs`` processes of one case, each with the cache state the case names.

    ``warp_warm``: the warm kernel cache of (b) to (d) (None: a fresh one, filled by an untimed run).
    """
    size_args = ["--size", "160x100"] if case == "d" and "--size" not in compare_args else []
    args = [*compare_args, *size_args]
    shared = os.path.join(base, "shared")  # the warm caches of (b), (c) and (d)
    warp_warm, truth_warm = warp_warm or os.path.join(shared, "warp"), os.path.join(shared, "texsim")
    out = []
    if case in ("b", "c", "d"):  # untimed: fill the caches these cases start from
        work = tempfile.mkdtemp(dir=base)
        compare_once(args, _env(shared, warp_warm, truth_warm), work)
    for k in range(runs):
        root = tempfile.mkdtemp(dir=base, prefix=f"{case}{k}-")
        warp_dir = os.path.join(root, "warp") if case == "a" else warp_warm
        truth_dir = os.path.join(root, "texsim") if case in ("a", "b") else truth_warm
        python, venv_s = _fresh_venv(root) if venv and case == "a" else (sys.executable, 0.0)
        run = compare_once(args, _env(root, warp_dir, truth_dir), root, python)
        run.venv_s = venv_s
        out.append(run)
        stages = ", ".join(f"{name} {s:.1f}" for name, s in run.stages.items())
        extra = f" (+ venv {venv_s:.1f} s)" if venv_s else ""
        print(f"  ({case}) run {k + 1}: {run.wall_s:.1f} s wall{extra}, {run.cpu_s:.1f} s CPU; {stages}")
        if run.compile_line:
            print(f"      {run.compile_line}")
        for what, ok in run.checks:
            print(f"      {'ok  ' if ok else 'FAIL'} {what}")
        sys.stdout.flush()
    return out


def main(argv: list[str] | None = None) -> int:
    """Measure the chosen cases; print each run and the medians against the budgets; 1 if one fails."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cases", default="a,b,c,d", help="which of a, b, c, d (default all)")
    p.add_argument("--runs", type=int, default=3, help="fresh processes per case (default 3; the median counts)")
    p.add_argument("--venv", action="store_true", help="(a) builds a fresh virtual environment per run, timed apart")
    p.add_argument("--dry", action="store_true", help="one run per case on a 32x24 plane: proves the machinery only")
    p.add_argument("--keep", action="store_true", help="keep the temporary cache folders")
    args = p.parse_args(argv)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    bad = [c for c in cases if c not in CASES]
    if bad:
        p.error(f"--cases: unknown {', '.join(bad)}; valid: {', '.join(CASES)}")
    compare_args = ["--scene", "plane", "--size", "32x24", "--repeats", "1", "--truth-strata", "16"] if args.dry else []
    runs = 1 if args.dry else args.runs
    base = tempfile.mkdtemp(prefix="texsim-mainjob-")
    load = os.getloadavg()[0]
    print(f"texsim compare {' '.join(compare_args) or '(defaults)'}; {os.cpu_count()} CPUs, load average "
          f"{load:.1f} at the start{' (DRY: tiny image, budgets not checked)' if args.dry else ''}")  # fmt: skip
    failed = []
    try:
        for case in cases:
            what, budget = CASES[case]
            print(f"({case}) {what}: budget {budget:g} s")
            got = run_case(case, runs, compare_args, base, args.venv, own_kernel_cache() if args.dry else None)
            median = statistics.median(r.wall_s for r in got)
            cpu = statistics.median(r.cpu_s for r in got)
            ok = args.dry or median <= budget
            print(f"({case}) median {median:.1f} s wall, {cpu:.1f} s CPU: "
                  f"{'dry run' if args.dry else 'within' if ok else 'OVER'} budget {budget:g} s")  # fmt: skip
            if not ok:
                failed.append(case)
            if not args.dry and case != "d" and not all(ok for r in got for _, ok in r.checks):
                failed.append(f"{case} (time-axis checks)")
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    if failed:
        print(f"over budget or failed: {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
