"""What residency adds to texsim compare, at 640x400 on the default scene (docs/residency.md).

1. The resident-tile figures of each default configuration, as the report's memory-traffic stage
   finds them: the address pass's weighted-texel flags and their reduction per tile
   (``flagged_tile_keys``). Per texture of each configuration the traffic is simulated with and
   without the flags, interleaved, the best of ``--repeats`` each; CPU seconds of the difference,
   summed, warm, one thread.
2. The residency study (``residency_study``: 3 filters x 5 budgets): wall and CPU seconds, warm.

    python bench/residency_cost.py [--size 640x400] [--repeats 3] [--no-study]
"""

import argparse
import time
import warnings

import numpy as np

from sampling._launch import launch_threads
from sampling.cost.cache import simulate_rows
from sampling.report.configs import available_configs
from sampling.report.cost import DEFAULT_MODEL, TrafficJob, _texture_groups, pixel_rows
from sampling.report.replay import record_lookups, replay_frame
from sampling.report.residency import flagged_tile_keys, residency_layout, tile_bytes
from sampling.report.residency_study import residency_study
from sampling.scene import render


def default_configs():
    try:  # the default set, once the report defines one
        from sampling.report.configs import default_configs as chosen

        return chosen()
    except ImportError:
        return [c for c in available_configs() if c.texel_format is None and c.derivatives == "exact"]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="640x400")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-study", action="store_true", help="only the resident figures' cost")
    args = parser.parse_args()
    w, h = map(int, args.size.split("x"))
    warnings.simplefilter("ignore")
    base = render("default", filter="bilinear", size=(w, h))
    batches = record_lookups(base)
    configs = default_configs()
    added, simulated = [], []
    for c in configs:
        frame = replay_frame(batches, c.sampler, c.seamless)
        job = TrafficJob(batches, c.sampler, c.seamless, (frame.lod, frame.texels))
        extra = base_s = 0.0
        for _, group in _texture_groups(job.batches, job.overrides, job.seamless, DEFAULT_MODEL, (h, w)):
            stats = [tuple(np.asarray(a).reshape(-1)[b.request.pixels] for a in job.lookup_stats)
                     if lk.reports_stats else None for b, lk in group]  # fmt: skip
            rows = pixel_rows([(b.request.pixels, lk.rows(st)) for (b, lk), st in zip(group, stats, strict=True)],
                              w * h)  # fmt: skip
            if not rows.rows:
                continue
            model = DEFAULT_MODEL
            layout = residency_layout(rows.level_sizes, rows.faces, rows.sat_entry_bytes, None, model.texel_format)
            best = {True: [], False: []}
            with launch_threads(1):
                for _ in range(args.repeats + 1):  # the first of each: warm-up
                    for weigh in (True, False):
                        t = time.process_time()
                        sim = simulate_rows(rows, model, image_shape=(h, w), weigh=weigh)
                        if weigh:
                            tile_bytes(layout, flagged_tile_keys(layout, sim.weighted))
                        best[weigh].append(time.process_time() - t)
            extra += min(best[True][1:]) - min(best[False][1:])
            base_s += min(best[False][1:])
        added.append(extra)
        simulated.append(base_s)
    print(f"resident figures: {len(configs)} configurations, {sum(added):.3f} s CPU added in all to "
          f"{sum(simulated):.3f} s of cache simulation (max {max(added) * 1e3:.0f} ms for one)")
    if args.no_study:
        return
    truth = np.zeros((h, w, 3))
    residency_study(batches, truth, filters=("trilinear",), shares=(0.5,))  # warm: kernels compiled
    t, c = time.perf_counter(), time.process_time()
    study = residency_study(batches, truth)
    print(f"residency study at {w}x{h}: {time.perf_counter() - t:.1f} s wall, {time.process_time() - c:.1f} s CPU, "
          f"{len(study['rows'])} rows")


if __name__ == "__main__":
    main()
