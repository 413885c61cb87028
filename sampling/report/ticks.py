"""Where an axis or a colour bar puts its ticks: round values on linear scales, decades on log scales.

The rule is matplotlib's ``MaxNLocator(steps=[1, 2, 2.5, 5, 10])`` and its log locator's: the smallest
step of 1, 2, 2.5 or 5 times a power of ten that splits the range into at most ``count`` parts, and
on a log axis the decades, with 2 and 5 (or every digit) between them when the axis spans too few
decades for decades alone. Written here because the report draws without matplotlib (its import
alone costs more than the rest of a plot).
"""

from __future__ import annotations

import math

STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)
LABELLED_DIGITS = ((0.5, set(range(1, 10))), (1.3, {1, 2, 3, 5}), (2.5, {1, 2, 5}), (math.inf, {1}))
"""(span in decades below which, digits labelled) on a log axis."""


def linear_ticks(vmin: float, vmax: float, count: int = 5) -> list[float]:
    """Round values in [vmin, vmax]: multiples of the smallest nice step giving at most ``count`` intervals."""
    span = vmax - vmin
    if not (math.isfinite(span) and span > 0):
        return [vmin]
    raw = span / count
    decade = 10.0 ** math.floor(math.log10(raw))
    eps = 1e-9 * span
    for step in (s * decade for s in (*STEPS, 20.0, 25.0, 50.0, 100.0)):
        if step < raw * (1 - 1e-12):
            continue
        first, last = math.ceil((vmin - eps) / step), math.floor((vmax + eps) / step)
        ticks = [0.0 if k == 0 else k * step for k in range(first, last + 1)]
        if len(ticks) >= 2:
            return ticks
    return [vmin, vmax]


def log_ticks(vmin: float, vmax: float) -> list[tuple[float, bool]]:
    """(value, labelled) of a log axis over [vmin, vmax] (both > 0): decades, and digits between them.

    Every decade is labelled; under 2.5 decades of span the 2s and 5s between them too, under 1.3 the
    3s as well, under half a decade every digit (so an axis always has a few labelled ticks).
    """
    lo, hi = math.log10(vmin), math.log10(vmax)
    span = hi - lo
    labelled_digits = next(d for limit, d in LABELLED_DIGITS if span < limit)
    out = []
    for d in range(math.floor(lo), math.ceil(hi) + 1):
        for digit in range(1, 10):
            v = digit * 10.0**d
            if vmin * (1 - 1e-9) <= v <= vmax * (1 + 1e-9):
                out.append((v, digit in labelled_digits))
    return out


def plain(v: float) -> str:
    """A tick value written plainly: 20, 0.05, 1e-05 only when very small or large."""
    return f"{v:g}"
