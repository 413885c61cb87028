"""Where the report's memory-traffic stage goes: texel traces vs the cache simulation vs the rest, per configuration.

``python bench/cache_stage.py [--scene default] [--size 640x400] [--filters NAMES]`` records the
scene's lookups once, then for each configuration of ``texsim compare`` (``--filters`` as there;
its default set, ``DEFAULT_FILTERS``, by default; ``all`` for every one) times, in CPU time
(``time.process_time``, which other processes on a shared machine inflate less than the wall
clock), building the frame's texel traces
(``frame_traces``: each lookup re-run with stats, then its trace kernel) and pricing them under the
default cache model (``FrameTraces.cost``: the address and LRU passes); with ``--profile`` it also
prints cProfile's top entries of the whole stage.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="default")
    p.add_argument("--size", default="640x400")
    p.add_argument("--filters", default=None)
    p.add_argument("--profile", action="store_true")
    args = p.parse_args()

    from sampling.report import select_configs
    from sampling.report.configs import DEFAULT_FILTERS
    from sampling.report.cost import DEFAULT_MODEL, frame_traces
    from sampling.report.replay import record_lookups, with_materials
    from sampling.scene import render

    w, h = (int(v) for v in args.size.lower().split("x"))
    base = render(args.scene, filter="bilinear", size=(w, h))
    plain = record_lookups(base)
    configs = [c for c in select_configs(args.filters or ",".join(DEFAULT_FILTERS)) if c.derivatives == "exact"]
    encoded = {}

    def batches_of(config):
        if config.texel_format is None:
            return plain
        if config.texel_format not in encoded:
            encoded[config.texel_format] = with_materials(plain, base.scene.with_texel_format(config.texel_format))
        return encoded[config.texel_format]

    for config in configs:  # compile and warm up
        frame_traces(batches_of(config), config.sampler, w * h, config.seamless).cost(DEFAULT_MODEL, (h, w))
    print(f"{args.scene} {w}x{h}, {len(configs)} configurations, load average {os.getloadavg()[0]:.1f}; CPU s")
    total_t = total_s = 0.0
    rows = 0
    prof = cProfile.Profile() if args.profile else None
    for config in configs:
        if prof:
            prof.enable()
        t0 = time.process_time()
        traces = frame_traces(batches_of(config), config.sampler, w * h, config.seamless)
        t1 = time.process_time()
        traces.cost(DEFAULT_MODEL, (h, w))
        t2 = time.process_time()
        if prof:
            prof.disable()
        n = sum(t.rows for t in traces.traces)
        rows += n
        total_t, total_s = total_t + t1 - t0, total_s + t2 - t1
        print(f"{config.name:28s} traces {t1 - t0:6.3f}  simulate {t2 - t1:6.3f}  rows {n / 1e6:6.2f} M")
    print(f"{'all':28s} traces {total_t:6.3f}  simulate {total_s:6.3f}  rows {rows / 1e6:6.2f} M "
          f"({rows / max(total_s, 1e-9) / 1e6:.1f} M accesses/s simulated)")  # fmt: skip
    if prof:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


if __name__ == "__main__":
    main()
