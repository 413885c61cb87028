"""The report's time axis on its own: the scene's recorded lookups replayed per filter, several runs.

Usage: ``python bench/replay_timing.py [--scene default] [--size 640x400] [--repeats 5] [--runs 3]
[--filters ORDERED] [--threads 2]``.

Each run is what ``texsim compare`` does for its time axis (the same ``record_lookups`` and
``time_replays`` of report/replay_timing.py, without the ground truth): every filter's first replay
untimed, then ``--repeats`` rounds, round-robin over the filters. It prints every run's medians and
quartiles, whether the orderings ``docs/performance.md`` states held in each run (on CPU time, what
``time_s`` is, and on the wall clock, ``wall_s``), and a markdown table of the runs.

The checks, on CPU time, in every run (exit status 1 when one fails): the medians order
nearest_mipmap_nearest < bilinear < trilinear < aniso16-gl < ewa with each one's q3 below the
next one's q1 (beyond their spreads), and the floor (``settings.timing.floor_s``: the same replay
with a kernel that reads the inputs and writes a constant) is at most 10 % of trilinear's median.
The default filters are those five; the wall-clock orderings are printed, not checked.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

ORDER = ("nearest_mipmap_nearest", "bilinear", "trilinear", "aniso16-gl", "ewa")
FLOOR_BOUND = 0.10  # of trilinear's median time
SAME_WORK = ("trilinear", "cube-clamped")


def one_run(scene_name: str, size: tuple[int, int], filters: str, repeats: int) -> dict:
    from sampling.report import select_configs
    from sampling.report.replay import record_lookups, replay_frame
    from sampling.report.replay_timing import time_replays
    from sampling.report.runner import OVERHEAD_LOOKUPS
    from sampling.scene import render
    from sampling.scene.render import resolve_scene

    scene = resolve_scene(scene_name).with_resolution(*size)
    configs = select_configs(filters)
    base = render(scene, filter="bilinear")
    batches = record_lookups(base)
    tiny = record_lookups(base, limit=OVERHEAD_LOOKUPS)
    for c in configs:
        replay_frame(batches, c.sampler, c.seamless)
    t0 = time.perf_counter()
    floor: dict[str, float] = {}
    numbers = time_replays(configs, batches, tiny, repeats, floor_out=floor)
    from sampling.scene.materials import Textured

    textured = [name for name, m in scene.materials.items() if isinstance(m, Textured)]
    rows = {c.name: n for c, n in zip(configs, numbers, strict=True)}
    return {"seconds": time.perf_counter() - t0, "rows": rows, "textured": textured, "floor": floor}


def checks(rows: dict, key: str = "time_s") -> list[tuple[str, bool]]:
    """The orderings docs/performance.md states, on the ``key`` timings (``time_s``: CPU, ``wall_s``: wall clock)."""
    from sampling.report.timing import Spread, same_work_agrees

    out = []
    present = [n for n in ORDER if n in rows]
    if len(present) > 1:
        pairs = list(zip(present, present[1:], strict=False))
        overlap = [(a, b) for a, b in pairs if not rows[a][f"{key}_q3"] < rows[b][f"{key}_q1"]]
        what = f"{key}: " + " < ".join(present) + " beyond q1-q3"
        if overlap:  # name the pairs whose spreads meet, with their figures
            what += "; not beyond: " + ", ".join(f"{a} {_cell(rows[a], key)} / {b} {_cell(rows[b], key)}"
                                                 for a, b in overlap)  # fmt: skip
        out.append((what, not overlap))
    if all(n in rows for n in SAME_WORK):
        a, b = (Spread(rows[n][key], rows[n][f"{key}_q1"], rows[n][f"{key}_q3"], 0.0, 0) for n in SAME_WORK)
        out.append((f"{key}: {SAME_WORK[0]} ≈ {SAME_WORK[1]} (spread or 15 %)", same_work_agrees(a, b)))
    return out


def _cell(row: dict, key: str = "time_s") -> str:
    """``key``'s median and quartiles in ms: ``14.0 [13.4-16.4]``."""
    return f"{row[key] * 1e3:.1f} [{row[f'{key}_q1'] * 1e3:.1f}-{row[f'{key}_q3'] * 1e3:.1f}]"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="default")
    ap.add_argument("--size", default="640x400")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--filters", default=",".join(ORDER))
    ap.add_argument("--threads", default=None, help="TEXSIM_THREADS for the lookups (default: every core)")
    args = ap.parse_args()
    if args.threads:
        os.environ["TEXSIM_THREADS"] = args.threads
    from sampling._warp import init_warp
    from sampling.commands.render import parse_size
    from sampling.report.runner import DEFAULT_REPEATS

    init_warp()
    repeats = args.repeats or DEFAULT_REPEATS
    size = parse_size(args.size)
    runs = []
    failed = False
    for k in range(args.runs):
        got = one_run(args.scene, size, args.filters, repeats)
        runs.append(got)
        print(f"run {k + 1}: {got['seconds']:.1f} s of timing; load average {os.getloadavg()[0]:.1f}")
        cpu = checks(got["rows"])
        floor = got["floor"]
        if "trilinear" in got["rows"] and floor:
            share = floor["floor_s"] / got["rows"]["trilinear"]["time_s"]
            cpu.append((f"floor {floor['floor_s'] * 1e3:.2f} ms [{floor['floor_s_q1'] * 1e3:.2f}-"
                        f"{floor['floor_s_q3'] * 1e3:.2f}] = {share:.1%} of trilinear's time_s (<= 10 %)",
                        share <= FLOOR_BOUND))  # fmt: skip
        failed |= not all(ok for _, ok in cpu)
        for name, ok in cpu + checks(got["rows"], "wall_s"):
            print(f"  {'held' if ok else 'FAILED'}: {name}")
        if all(n in got["rows"] for n in SAME_WORK):
            a, b = (sum(got["rows"][n]["time_s_by_material"].get(m, 0.0) for m in got["textured"]) for n in SAME_WORK)
            cube = [got["rows"][n]["time_s"] * 1e3 - v * 1e3 for n, v in zip(SAME_WORK, (a, b), strict=True)]
            print(
                f"  {SAME_WORK[0]} / {SAME_WORK[1]}: 2D lookups {a * 1e3:.1f} / {b * 1e3:.1f} ms "
                f"({abs(a - b) / min(a, b):.0%} apart); cube and irradiance {cube[0]:.1f} / {cube[1]:.1f} ms"
            )
    names = list(runs[0]["rows"])
    print(f"\n{args.scene} at {size[0]}x{size[1]}, {repeats} repeats, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs; CPU ms: median [q1-q3] per run; wall ms, ns/px, overhead ms: run 1\n")  # fmt: skip
    head = " | ".join(f"run {k + 1}" for k in range(len(runs)))
    print(f"| filter | {head} | wall | ns/px | overhead |")
    print("|---|" + "---|" * (len(runs) + 3))
    for n in names:
        cells = " | ".join(_cell(r["rows"][n]) for r in runs)
        first = runs[0]["rows"][n]
        print(f"| {n} | {cells} | {first['wall_s'] * 1e3:.1f} | {first['ns_per_pixel']:.0f} | "
              f"{first['overhead_s'] * 1e3:.1f} |")  # fmt: skip
    floors = " | ".join(f"{r['floor']['floor_s'] * 1e3:.1f} [{r['floor']['floor_s_q1'] * 1e3:.1f}-"
                        f"{r['floor']['floor_s_q3'] * 1e3:.1f}]" for r in runs if r["floor"])  # fmt: skip
    print(f"| floor | {floors} | | | |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
