"""How far a memory-traffic figure from sampled screen-tile rows lands from the full simulation's.

``python bench/cache_sampling.py [--scene default] [--size 640x400] [--every 4] [--warm 1]`` traces
each listed configuration's frame once, then prices it under the default model twice: the whole
frame, and only every ``--every``-th row of 8x8 screen tiles, each measured row simulated from a
cold cache after ``--warm`` tile rows above it that fill the cache but are not counted (the
warm-up's misses are exact to subtract: LRU is causal, so the warm-up rows miss the same whether
or not the measured row follows). It prints both B/px and the sampled figure's error. With
``--every 1`` every row is measured, so the error is the warm-up's alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings

import numpy as np

FILTERS = "nearest,bilinear,trilinear,cubic,aniso4-gl,aniso16-gl,feline16,ewa,sat,stochastic-ewa"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="default")
    p.add_argument("--size", default="640x400")
    p.add_argument("--every", type=int, default=4)
    p.add_argument("--warm", type=int, default=1)
    p.add_argument("--filters", default=FILTERS)
    args = p.parse_args()
    warnings.simplefilter("ignore")

    from sampling.cost import simulate_cache
    from sampling.report import select_configs
    from sampling.report.cost import DEFAULT_MODEL, frame_traces
    from sampling.report.replay import record_lookups
    from sampling.scene import render

    w, h = (int(v) for v in args.size.lower().split("x"))
    plain = record_lookups(render(args.scene, filter="bilinear", size=(w, h)))
    measured = [r for r in range(args.warm, h // 8) if r % args.every == args.every // 2]

    def rows_of(trace, tile_rows):
        keep = np.isin((trace.sample // w) // 8, tile_rows)
        fields = {f: getattr(trace, f)[keep] for f in ("sample", "level", "x", "y", "face", "weight")}
        return dataclasses.replace(trace, **fields, grid_shape=None)

    for config in (c for c in select_configs(args.filters) if c.derivatives == "exact"):
        traces = frame_traces(plain, config.sampler, w * h, config.seamless)
        full = sampled = 0
        for trace, fmt in zip(traces.traces, traces.formats, strict=True):
            model = DEFAULT_MODEL if fmt is None else dataclasses.replace(DEFAULT_MODEL, texel_format=fmt)
            full += simulate_cache(trace, model, image_shape=(h, w)).misses
            for r in measured:
                warm = list(range(r - args.warm, r))
                both = simulate_cache(rows_of(trace, [*warm, r]), model, image_shape=(h, w)).misses
                sampled += both - simulate_cache(rows_of(trace, warm), model, image_shape=(h, w)).misses
        full_bpp = full * DEFAULT_MODEL.line_bytes / (w * h)
        sampled_bpp = sampled * DEFAULT_MODEL.line_bytes / (len(measured) * 8 * w)
        print(f"{config.name:16s} full {full_bpp:8.3f} B/px  sampled {sampled_bpp:8.3f}  "
              f"error {100 * (sampled_bpp / full_bpp - 1):+6.2f} %", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
