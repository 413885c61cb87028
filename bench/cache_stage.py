"""Where the report's memory-traffic stage goes, per configuration, as ``texsim compare`` runs it.

``python bench/cache_stage.py [--scene default] [--size 640x400] [--filters NAMES] [--repeats 3]``
records the scene's lookups once and renders each configuration of ``texsim compare`` (``--filters``
as there; its default set, ``DEFAULT_FILTERS``, by default; ``all`` for every one), then times the
stage two ways, interleaved: as the report runs it (``frames_traffic``: every configuration's
textures as tasks on one worker thread per core, each with the render's λ and texel counts), and
configuration after configuration (``frame_traffic`` with the same counts and one memo, each
launch split over the cores). It prints each configuration's CPU time in the second way
(``time.process_time``, which other processes on a shared machine inflate less than the wall
clock) and both ways' wall and CPU seconds per repeat, with the load average; with ``--profile``
also cProfile's top entries of the last sequential repeat.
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
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--profile", action="store_true")
    args = p.parse_args()
    import warnings

    warnings.simplefilter("ignore")  # the report's caveats, not this benchmark's
    from sampling.report import select_configs
    from sampling.report.configs import DEFAULT_FILTERS
    from sampling.report.cost import DEFAULT_MODEL, TrafficJob, frame_traffic, frames_traffic
    from sampling.report.replay import record_lookups, replay_frame, with_materials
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

    frames = {c.name: replay_frame(batches_of(c), c.sampler, c.seamless) for c in configs}

    def stage(prof=None, per_config=None):
        memo: dict = {}
        for config in configs:
            frame = frames[config.name]
            t0 = time.process_time()
            if prof:
                prof.enable()
            frame_traffic(batches_of(config), config.sampler, (h, w), DEFAULT_MODEL, seamless=config.seamless,
                          lookup_stats=(frame.lod, frame.texels), memo=memo)  # fmt: skip
            if prof:
                prof.disable()
            if per_config is not None:
                per_config[config.name] = time.process_time() - t0

    def tasks():
        jobs = [TrafficJob(batches_of(c), c.sampler, c.seamless, (frames[c.name].lod, frames[c.name].texels))
                for c in configs]  # fmt: skip
        frames_traffic(jobs, (h, w), DEFAULT_MODEL)

    stage()  # compile and warm up
    tasks()
    print(f"{args.scene} {w}x{h}, {len(configs)} configurations")
    prof = None
    for k in range(args.repeats):
        per_config: dict[str, float] = {}
        prof = cProfile.Profile() if args.profile and k == args.repeats - 1 else None
        for way in ("tasks", "sequential"):
            load = os.getloadavg()[0]
            t0, c0 = time.perf_counter(), time.process_time()
            if way == "tasks":
                tasks()
            else:
                stage(prof, per_config)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            print(f"{way:10s} stage: wall {wall:.2f} s, CPU {cpu:.2f} s (load average {load:.1f} before, "
                  f"{os.getloadavg()[0]:.1f} after)", flush=True)  # fmt: skip
        if k == 0:
            for name, sec in per_config.items():
                print(f"  {name:28s} {sec:6.3f} CPU s")
    if prof:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


if __name__ == "__main__":
    main()
