"""Accesses per second of ``simulate_cache`` against the number of ways, up to fully associative 1 GiB and unbounded.

``python bench/cache_ways.py [--size 512] [--repeats 5]`` times whole ``simulate_cache`` calls (setup
included) on bench/cache_throughput.py's trilinear-like trace (8 reads a pixel) on one thread, for
caches from 32 KB 2-way to 1 GiB fully associative (2^23 ways of 128-byte lines) and an unbounded
one, the configurations interleaved round-robin. It reports CPU time (``time.process_time``), which
the other work on a shared machine inflates less than the wall clock, as median and min..max
accesses per second, and the misses, which can only fall as the cache grows (LRU inclusion).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))

MODELS = {  # name: (size_bytes, ways); 128-byte lines, tiled rgba8
    "32 KB 2-way": (32 << 10, 2),
    "32 KB fully assoc. (256 ways)": (32 << 10, 256),
    "1 MB 16-way": (1 << 20, 16),
    "1 MB fully assoc. (8192 ways)": (1 << 20, 8192),
    "64 MB fully assoc. (2^19 ways)": (64 << 20, 1 << 19),
    "1 GiB fully assoc. (2^23 ways)": (1 << 30, 1 << 23),
    "1 GiB direct-mapped (2^23 sets)": (1 << 30, 1),
    "unbounded": (None, None),
}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=512, help="image side in pixels (8 accesses a pixel)")
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    os.environ["TEXSIM_THREADS"] = "1"  # one thread: CPU time is then the simulation's own
    from cache_throughput import trilinear_like_trace

    from sampling._warp import init_warp
    from sampling.cost import CacheModel, simulate_cache

    init_warp()
    trace = trilinear_like_trace(args.size)
    shape = (args.size, args.size)
    models = {name: CacheModel(size_bytes=size, ways=ways) for name, (size, ways) in MODELS.items()}
    misses = {name: simulate_cache(trace, m, image_shape=shape).misses for name, m in models.items()}  # warm-up
    times = {name: [] for name in models}
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    for _ in range(args.repeats):
        for name, model in models.items():
            t0 = time.process_time()
            simulate_cache(trace, model, image_shape=shape)
            times[name].append(time.process_time() - t0)
    print(f"{trace.rows / 1e6:.2f} M accesses, {args.repeats} repeats, 1 thread, CPU time; "
          f"load average after: {os.getloadavg()[0]:.2f}")  # fmt: skip
    for name, ts in times.items():
        rates = sorted(trace.rows / t / 1e6 for t in ts)
        print(f"{name:34s} {statistics.median(rates):6.1f} M accesses/s (spread {rates[0]:.1f}..{rates[-1]:.1f})  "
              f"misses {misses[name]}")  # fmt: skip


if __name__ == "__main__":
    main()
