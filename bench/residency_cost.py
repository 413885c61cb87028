"""What residency adds to texsim compare, at 640x400 on the default scene (docs/residency.md).

1. The resident-tile figures of each default configuration, from the traces the memory traffic
   computes anyway (``frame_residency``): CPU seconds summed over the configurations, warm.
2. The residency study (``residency_study``: 3 filters x 5 budgets): wall and CPU seconds, warm.

    python bench/residency_cost.py [--configs all]
"""

import argparse
import time
import warnings

import numpy as np

from sampling.report.configs import available_configs
from sampling.report.cost import frame_traces
from sampling.report.replay import record_lookups
from sampling.report.residency import frame_residency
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
    args = parser.parse_args()
    w, h = map(int, args.size.split("x"))
    warnings.simplefilter("ignore")
    base = render("default", filter="bilinear", size=(w, h))
    batches = record_lookups(base)
    configs = default_configs()
    traces = {c.name: frame_traces(batches, c.sampler, w * h, seamless=c.seamless) for c in configs}
    frame_residency(next(iter(traces.values())), "rgba8")  # warm: the marking kernel compiled
    cpu = []
    for c in configs:
        t = time.process_time()
        frame_residency(traces[c.name], "rgba8")
        cpu.append(time.process_time() - t)
    print(f"resident figures: {len(configs)} configurations, {sum(cpu):.3f} s CPU in all "
          f"(max {max(cpu) * 1e3:.0f} ms for one)")
    truth = np.zeros((h, w, 3))
    residency_study(batches, truth, filters=("trilinear",), shares=(0.5,))  # warm: kernels compiled
    t, c = time.perf_counter(), time.process_time()
    study = residency_study(batches, truth)
    print(f"residency study at {w}x{h}: {time.perf_counter() - t:.1f} s wall, {time.process_time() - c:.1f} s CPU, "
          f"{len(study['rows'])} rows")


if __name__ == "__main__":
    main()
