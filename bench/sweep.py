"""Scaling of ``texsim sweep``: one 12-task sweep on a LocalCluster of 1 worker and of 2, timed.

Usage: ``python bench/sweep.py [--rounds 2] [--out bench/sweep-scaling.json]``.

The sweep is 2 scenes x 3 procedural textures x 2 sizes (12 tasks, a few filters each). A first
run fills the truth cache and Warp's kernel cache, so the timed runs differ only in their worker
count; each timed run is a fresh ``texsim sweep`` process into a fresh folder (cluster start-up and
the workers' imports included, as a user sees them), 1 and 2 workers alternating, ``--rounds``
times. Reported: each run's wall-clock seconds, the medians, their ratio (2 workers / 1), and the
load average before and after, since other processes on the machine lengthen wall-clock times.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

SWEEP = ["--scenes", "plane,spheres", "--textures", "procedural:checkerboard:256,procedural:noise:128,"
         "procedural:zoneplate:256", "--sizes", "96x64,128x80", "--filters", "bilinear,trilinear,aniso4-gl,ewa",
         "--derivatives", "exact", "--repeats", "3", "--truth-strata", "32"]  # fmt: skip


def sweep(workers: int, out: str) -> float:
    """Wall-clock seconds of one ``texsim sweep`` with ``workers`` local workers."""
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "sampling.cli", "sweep", *SWEEP, "--workers", str(workers), "--out", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "sweep-scaling.json"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        warm = sweep(2, os.path.join(tmp, "warm"))
        print(f"warm-up (truths, kernels): {warm:.1f} s", file=sys.stderr)
        load_before = os.getloadavg()
        times: dict[int, list[float]] = {1: [], 2: []}
        for k in range(args.rounds):
            for workers in (1, 2) if k % 2 == 0 else (2, 1):
                times[workers].append(sweep(workers, os.path.join(tmp, f"r{k}w{workers}")))
                print(f"round {k}: {workers} worker(s) {times[workers][-1]:.1f} s", file=sys.stderr)
        load_after = os.getloadavg()
    med = {w: statistics.median(t) for w, t in times.items()}
    result = {"tasks": 12, "sweep": SWEEP, "seconds": times, "median_s": med, "ratio_2_over_1": med[2] / med[1],
              "load_average_before": load_before, "load_average_after": load_after,
              "cores": os.cpu_count()}  # fmt: skip
    with open(args.out, "w") as fh:
        json.dump(result, fh, indent=1)
    print(f"1 worker {med[1]:.1f} s, 2 workers {med[2]:.1f} s: ratio {med[2] / med[1]:.2f} "
          f"(load {load_before[0]:.1f} -> {load_after[0]:.1f}); {args.out}")  # fmt: skip


if __name__ == "__main__":
    main()
