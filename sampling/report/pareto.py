"""The Pareto front of time against error, allowing for the noise of the timings.

A timing is a spread, not a number: its interleaved repeats span [q1, q3] around the median. A
configuration is dominated only when another is at least as accurate *and* faster beyond both
spreads (the other's q3 below this one's q1); a difference inside the spreads decides nothing, so
configurations whose times overlap all stay on the front unless one is strictly more accurate
and clearly faster. Without quartiles (a single repeat) the spread is the median alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Timing:
    """A configuration's time spread and error.

    Attributes:
        median: median seconds.
        q1, q3: first and third quartile seconds (``q1 <= median <= q3``).
        error: the error measure (lower is better); NaN never dominates and is never on the front.
    """

    median: float
    q1: float
    q3: float
    error: float


def timing_of(row: dict, error_key: str = "rmse", time_key: str = "time_s") -> Timing:
    """A results row's timing, quartiles falling back to the median where the row has none.

    ``time_key``: ``time_s`` (the whole frame) or ``time_s_textured``; its quartiles are
    ``<time_key>_q1`` and ``<time_key>_q3``.
    """
    median = float(row[time_key])
    q1 = row.get(f"{time_key}_q1")
    q3 = row.get(f"{time_key}_q3")
    q1 = median if q1 is None else float(q1)
    q3 = median if q3 is None else float(q3)
    err = row.get(error_key)
    return Timing(median, min(q1, median), max(q3, median), math.nan if err is None else float(err))


def dominates(a: Timing, b: Timing) -> bool:
    """Whether ``a`` dominates ``b``: at least as accurate and faster beyond both spreads."""
    if math.isnan(a.error) or math.isnan(b.error):
        return False
    return a.error <= b.error and a.q3 < b.q1


def noise_aware_front(timings: Sequence[Timing]) -> list[int]:
    """Indices of the configurations no other dominates, ordered by median time then error."""
    front = [
        i
        for i, t in enumerate(timings)
        if not math.isnan(t.error) and not any(dominates(o, t) for j, o in enumerate(timings) if j != i)
    ]
    return sorted(front, key=lambda i: (timings[i].median, timings[i].error))


def front_of_rows(rows: Sequence[dict], error_key: str = "rmse", time_key: str = "time_s") -> list[int]:
    """:func:`noise_aware_front` of results rows (``time_key`` and its quartiles, ``error_key``)."""
    return noise_aware_front([timing_of(r, error_key, time_key) for r in rows])


def cheapest_within(
    rows: Sequence[dict], error_key: str = "rmse", tolerance: float = 0.10, time_key: str = "time_s"
) -> int | None:
    """Index of the fastest (median) row whose error is within ``tolerance`` of the best error."""
    errs = [(i, r.get(error_key)) for i, r in enumerate(rows)]
    errs = [(i, float(e)) for i, e in errs if e is not None and math.isfinite(float(e))]
    if not errs:
        return None
    best = min(e for _, e in errs)
    close = [i for i, e in errs if e <= best * (1.0 + tolerance)]
    return min(close, key=lambda i: (float(rows[i][time_key]), float(rows[i][error_key])))
