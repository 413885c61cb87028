"""Scaling of ``texsim sweep``: one 12-task sweep on a LocalCluster of 1 worker and of 2, timed.

Usage: ``python bench/sweep.py [--rounds 3] [--sizes 320x200,640x400] [--out bench/sweep-scaling.json]``.

The sweep is 2 scenes x 3 procedural textures x 2 sizes (12 tasks, four filters each; ``--sizes``,
by default a corpus's 320x200 and 640x400), without ``--reports``, so it also runs the best,
median and worst cases again for their reports, as a user's sweep does. A first run fills the
truth cache and Warp's kernel cache, so the timed runs differ only in their worker count; each
timed run is a fresh ``texsim sweep`` process into a fresh folder (cluster start-up and the
workers' imports included, as a user sees them), 1 and 2 workers alternating, ``--rounds`` times.

Printed and written: per run its wall-clock seconds, the CPU seconds of the sweep and its workers
(user + sys), and the 1-minute load average before it; per worker count the median and the spread
(min to max); the ratio of the medians (2 workers / 1, required <= 0.6). The wall-clock ratio means
something only on an otherwise idle machine: Linux groups each login session's processes
(autogroup) and shares the cores between the groups, so on a machine other sessions keep busy a
second worker adds little CPU to the sweep: "cores busy" (CPU seconds / wall seconds) then stays
near the 1-worker run's instead of doubling. The CPU seconds also show whether the second worker
adds work (its own start-up: Python, Dask, texsim and Warp imports, kernel loads).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

SIZES = "320x200,640x400"
"""The sizes a corpus is swept at (docs/sweep.md). Tiny images (``--sizes 96x64,128x80``) measure
mostly the fixed costs that do not halve: start-up, the index page, each phase's last task."""


def sweep_args(sizes: str) -> list[str]:
    """The bench sweep's ``texsim sweep`` arguments at ``sizes`` (two of them: 12 tasks)."""
    return ["--scenes", "plane,spheres", "--textures", "procedural:checkerboard:256,procedural:noise:128,"
            "procedural:zoneplate:256", "--sizes", sizes, "--filters", "bilinear,trilinear,aniso4-gl,ewa",
            "--derivatives", "exact", "--repeats", "3", "--truth-strata", "32"]  # fmt: skip
TASKS = 12
REQUIRED = 0.6
BUSY = 0.5
"""Load average per core above which the machine counts as busy and the wall-clock ratio as inconclusive."""


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def sweep(args: list[str], workers: int, out: str) -> dict:
    """One ``texsim sweep`` with ``workers`` local workers: wall and CPU seconds, load before it."""
    load = os.getloadavg()[0]
    cpu0, t0 = _children_cpu(), time.perf_counter()
    cmd = [sys.executable, "-m", "sampling.cli", "sweep", *args, "--workers", str(workers), "--out", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # the sweep waits for its worker processes, so their CPU is in its own children's usage
    return {"wall_s": time.perf_counter() - t0, "cpu_s": _children_cpu() - cpu0, "load_before": load}


def _summary(runs: list[dict], key: str) -> dict:
    values = [r[key] for r in runs]
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="timed runs per worker count (default 3)")
    ap.add_argument("--sizes", default=SIZES, help=f"two image sizes, WxH,WxH (default {SIZES})")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "sweep-scaling.json"))
    args = ap.parse_args()
    if len(args.sizes.split(",")) != 2:
        ap.error("--sizes: give two sizes (2 scenes x 3 textures x 2 sizes = 12 tasks)")
    argv = sweep_args(args.sizes)
    cores = len(os.sched_getaffinity(0))
    runs: dict[int, list[dict]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        warm = sweep(argv, 2, os.path.join(tmp, "warm"))
        print(f"warm-up (truths, kernels): {warm['wall_s']:.1f} s", file=sys.stderr)
        for k in range(args.rounds):
            for workers in (1, 2) if k % 2 == 0 else (2, 1):
                run = sweep(argv, workers, os.path.join(tmp, f"r{k}w{workers}"))
                runs[workers].append(run)
                print(f"round {k}: {workers} worker(s): {run['wall_s']:6.1f} s wall, {run['cpu_s']:6.1f} s CPU "
                      f"({run['cpu_s'] / run['wall_s']:.2f} cores busy), load {run['load_before']:.1f} before",
                      file=sys.stderr)  # fmt: skip
    wall = {w: _summary(r, "wall_s") for w, r in runs.items()}
    cpu = {w: _summary(r, "cpu_s") for w, r in runs.items()}
    ratio = wall[2]["median"] / wall[1]["median"]
    loads = [r["load_before"] for rs in runs.values() for r in rs]
    busy = max(loads) > BUSY * cores
    result = {"tasks": TASKS, "sweep": argv, "cores": cores, "runs": runs, "wall_s": wall, "cpu_s": cpu,
              "ratio_2_over_1": ratio, "required": REQUIRED, "load_average_range": [min(loads), max(loads)],
              "machine_busy": busy}  # fmt: skip
    with open(args.out, "w") as fh:
        json.dump(result, fh, indent=1)
    for w in (1, 2):
        print(f"{w} worker(s): wall median {wall[w]['median']:.1f} s (min {wall[w]['min']:.1f}, max "
              f"{wall[w]['max']:.1f}), CPU median {cpu[w]['median']:.1f} s "
              f"({cpu[w]['median'] / wall[w]['median']:.2f} cores busy)")  # fmt: skip
    verdict = "meets" if ratio <= REQUIRED else "misses"
    print(f"ratio 2 workers / 1 worker (medians): {ratio:.2f}, {verdict} <= {REQUIRED}; load average "
          f"{min(loads):.1f} to {max(loads):.1f} on {cores} cores"
          + (" -- machine busy: the ratio is inconclusive, rerun on an idle machine" if busy else ""))  # fmt: skip
    print(f"written: {args.out}")


if __name__ == "__main__":
    main()
