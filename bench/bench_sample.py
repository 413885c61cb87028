"""pytest-benchmark: texsim bilinear and trilinear against peers on the same workload, one run.

Run: ``pytest bench/bench_sample.py --benchmark-only``; ``python bench/perf_table.py`` writes the
ratio table to docs/performance.md.
"""

import pytest
import workloads

CASES = [(f, p, impl) for f in ("bilinear", "trilinear") for p in workloads.PATTERNS
         for impl in ("texsim", "warp builtin", "numpy", "cv2.remap", "torch grid_sample")
         if f == "bilinear" or impl in ("texsim", "warp builtin", "numpy")]  # fmt: skip


@pytest.mark.parametrize("filter_name,pat,impl", CASES, ids=["-".join(c) for c in CASES])
def test_lookup_throughput(benchmark, filter_name, pat, impl):
    impls = workloads.peers(filter_name, pat)
    if impl not in impls:
        pytest.skip(f"{impl} is not installed")
    fn = impls[impl]
    fn()  # warm-up: kernel compile and first-touch
    benchmark.extra_info["samples"] = workloads.SCREEN[0] * workloads.SCREEN[1]
    benchmark.pedantic(fn, rounds=5, iterations=1)
