"""Time the scene ground truth of ``texsim compare`` at its default size: empty cache, then warm cache.

``python bench/truth_time.py [--size 640x400] [--scene default] [--strata 64] [--repeats 2]`` prints,
per run, the seconds, sub-samples, sub-samples per second, the share of pixels that reached the target
before the cap, and the seconds of a cache hit. The cache lives in a temporary folder, so the user's is
untouched. Each cold run is a fresh computation (``cache=False``) after one untimed compile run on a
tiny image; the figures go in docs/performance.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="640x400")
    p.add_argument("--scene", default="default")
    p.add_argument("--strata", type=int, default=None, help="max strata per axis (TruthSettings default if omitted)")
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args()
    os.environ["TEXSIM_CACHE_DIR"] = tempfile.mkdtemp(prefix="texsim-truth-bench-")

    from sampling._launch import cpu_threads
    from sampling.report.truth import TruthSettings, scene_truths
    from sampling.scene import render

    w, h = (int(v) for v in args.size.lower().split("x"))
    settings = TruthSettings() if args.strata is None else TruthSettings(max_strata=args.strata)
    scene_truths(render(args.scene, filter="bilinear", size=(16, 10)), settings, cache=False)  # compile
    base = render(args.scene, filter="bilinear", size=(w, h))
    print(f"{args.scene} {w}x{h}, {settings}, {cpu_threads()} threads")
    cold = []
    for k in range(args.repeats):
        t0 = time.perf_counter()
        box, gauss = scene_truths(base, settings, cache=(k == 0))  # the first run also fills the cache
        cold.append(time.perf_counter() - t0)
        print(
            f"  cold: {cold[-1]:6.2f} s  {box.samples / 1e6:7.1f} M sub-samples"
            f"  {box.samples / max(box.seconds, 1e-9) / 1e6:5.2f} M/s"
            f"  box stopped early {box.early_share:.1%}  gaussian {gauss.early_share:.1%}"
            f"  (a fixed truth at the cap: {box.samples_cap / 1e6:.0f} M)"
        )
    warm = []
    for _ in range(3):
        t0 = time.perf_counter()
        hit = scene_truths(base, settings)
        warm.append(time.perf_counter() - t0)
        assert hit[0].cached
    print(f"  median cold {statistics.median(cold):.2f} s, warm (cache hit) {statistics.median(warm) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
