"""Timing a comparison's filters: every configuration's replay of the recorded lookups, round-robin.

The replays (``report/replay.py``) are timed in interleaved rounds (``report/timing.py``) on two
clocks, this process's CPU time over all threads and the wall clock; docs/performance.md says what
``time_s`` measures and why.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from sampling.lookup.floor import floor_lookups
from sampling.report.configs import FilterConfig
from sampling.report.progress import WorkProgress
from sampling.report.replay import LookupBatch
from sampling.report.timing import interleaved, spread


def time_replays(
    configs: list[FilterConfig],
    batches: list[LookupBatch] | dict[str, list[LookupBatch]],
    tiny: list[LookupBatch] | dict[str, list[LookupBatch]],
    repeats: int,
    clock: Callable[[], float] = time.perf_counter,
    work: WorkProgress | None = None,
    cpu_clock: Callable[[], float] = time.process_time,
    floor_out: dict[str, float] | None = None,
) -> list[dict[str, Any]]:
    """Time every configuration's replay of ``batches`` (and of ``tiny``, its fixed cost), round-robin.

    Each round replays, for every configuration in turn, each material's batch (timed one by one),
    then the tiny batches (timed together). ``batches`` and ``tiny`` may map LOD sources to their
    batches: each configuration then replays its ``derivatives`` source's (the same pixels). A
    configuration's time in a round is the sum over its materials. Every replay is read on two
    clocks: this process's CPU time over all threads (``cpu_clock``), which is what the filtering
    costs and which other processes competing for the cores do not lengthen, and the wall clock
    (``clock``), which is what the frame took here.

    With ``floor_out`` each round also replays the first configuration's batches inside
    :func:`~sampling.lookup.floor.floor_lookups` (the same calls, a kernel that reads the inputs and
    writes a constant), after one untimed replay of it, and ``floor_out`` receives ``floor_s``,
    ``floor_s_q1``, ``floor_s_q3``: CPU seconds per frame, on ``time_s``'s clock.

    Returns:
        Per configuration, its results.json timing entries, CPU seconds: ``time_s`` (median),
        ``time_s_min``, ``time_s_q1``, ``time_s_q3``, ``overhead_s`` (median of the tiny replays),
        ``ns_per_pixel``, ``lookups``, ``time_s_by_material`` (medians); wall-clock seconds:
        ``wall_s`` (median), ``wall_s_q1``, ``wall_s_q3``.
    """
    def of_source(group, config: FilterConfig) -> list[LookupBatch]:
        return group[config.lookups_key] if isinstance(group, dict) else group

    items: list[tuple[FilterConfig, list[LookupBatch]]] = []
    for config in configs:
        items += [(config, [b]) for b in of_source(batches, config)] + [(config, of_source(tiny, config))]
    first = of_source(batches, configs[0]) if configs else []
    per_config = len(first) + 1
    if floor_out is not None and first:
        items.append((None, first))

    def run(item) -> None:
        config, group = item
        if config is None:
            with floor_lookups():
                for batch in group:
                    batch.replay({}, True)
            return
        for batch in group:
            batch.replay(config.sampler, config.seamless)

    if floor_out is not None and first:
        run(items[-1])  # the floor's kernel and buffers made untimed, as the callers' first replays make theirs
    started = clock()

    def after_each(r: int, k: int) -> None:
        if work is None:
            return
        if r == 0 and k == len(items) - 1:  # the first round measured: the others cost as much
            work.plan("timing", (clock() - started) * repeats)
        work.fraction((r * len(items) + k + 1) / (repeats * len(items)))

    wall, cpu = interleaved(items, run, repeats, clocks=(clock, cpu_clock), after_each=after_each)
    lookups = sum(b.lookups for b in first)
    if floor_out is not None and first:
        floor = spread(cpu[-1])
        floor_out.update(floor_s=floor.median, floor_s_q1=floor.q1, floor_s_q3=floor.q3)
    out = []
    for c in range(len(configs)):
        mine = slice(c * per_config, (c + 1) * per_config - 1)
        total = spread([sum(round_) for round_ in zip(*cpu[mine], strict=True)])
        wall_total = spread([sum(round_) for round_ in zip(*wall[mine], strict=True)])
        overhead = spread(cpu[(c + 1) * per_config - 1]).median
        out.append({
            "time_s": total.median,
            "time_s_min": total.min,
            "time_s_q1": total.q1,
            "time_s_q3": total.q3,
            "overhead_s": overhead,
            "ns_per_pixel": max(0.0, total.median - overhead) / max(lookups, 1) * 1e9,
            "lookups": lookups,
            "time_s_by_material": {b.name: spread(t).median for b, t in zip(first, cpu[mine], strict=True)},
            "_rounds_by_material": {b.name: list(t) for b, t in zip(first, cpu[mine], strict=True)},
            "wall_s": wall_total.median,
            "wall_s_q1": wall_total.q1,
            "wall_s_q3": wall_total.q3,
        })
    return out
