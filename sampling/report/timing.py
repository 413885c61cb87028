"""Repeated timings, interleaved across the things compared, summarised with their spread.

Load on a shared machine drifts over seconds; timing every configuration once per round, round
after round, spreads that drift over all of them alike, where timing one configuration's repeats
back to back would hand the drift to whichever ran at the wrong moment. The spread (quartiles)
is reported with the median so that a difference smaller than it is not read as one.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

T = TypeVar("T")


@dataclass(frozen=True)
class Spread:
    """Summary of repeated timings, in seconds.

    Attributes:
        median, q1, q3: the median and the quartiles (linear interpolation between samples).
        min: the fastest sample.
        samples: how many samples.
    """

    median: float
    q1: float
    q3: float
    min: float
    samples: int

    @property
    def iqr(self) -> float:
        """q3 − q1."""
        return self.q3 - self.q1


def spread(samples: Sequence[float]) -> Spread:
    """The :class:`Spread` of ``samples`` (at least one).

    Raises:
        ValueError: no samples.
    """
    if len(samples) == 0:
        raise ValueError("samples: need at least one timing")
    q1, median, q3 = np.percentile(np.asarray(samples, np.float64), [25.0, 50.0, 75.0])
    return Spread(float(median), float(q1), float(q3), float(min(samples)), len(samples))


def same_work_agrees(a: Spread, b: Spread, tolerance: float = 0.15) -> bool:
    """Whether two timings of the same work agree: medians closer than the larger spread or ``tolerance``."""
    gap = abs(a.median - b.median)
    return gap < max(a.iqr, b.iqr) or gap < tolerance * min(a.median, b.median)


def interleaved(
    items: Sequence[T],
    run: Callable[[T], None],
    repeats: int,
    *,
    clocks: Sequence[Callable[[], float]] = (time.perf_counter,),
    after_each: Callable[[int, int], None] | None = None,
) -> list[list[list[float]]]:
    """Time ``run(item)`` ``repeats`` times per item, round-robin: every item once per round.

    Args:
        items: what to time, in the order each round runs them.
        run: does one item's work.
        repeats: rounds.
        clocks: seconds, each read before and after every item (e.g. wall clock and CPU time;
            injected by tests).
        after_each: called with (round, item index) after each timing, untimed (e.g. progress).

    Returns:
        Per clock, per item, its ``repeats`` durations in round order.

    Python's cyclic garbage collector is off while the rounds run (after one collection first), as
    ``timeit`` has it: a collection costs milliseconds and lands in whichever item happened to
    allocate past its threshold, a spread that belongs to no item.
    """
    times: list[list[list[float]]] = [[[] for _ in items] for _ in clocks]
    collecting = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        for r in range(repeats):
            for k, item in enumerate(items):
                t0 = [clock() for clock in clocks]
                run(item)
                t1 = [clock() for clock in clocks]
                for c in range(len(clocks)):
                    times[c][k].append(t1[c] - t0[c])
                if after_each is not None:
                    after_each(r, k)
    finally:
        if collecting:
            gc.enable()
    return times
