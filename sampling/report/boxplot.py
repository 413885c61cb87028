"""Box plots drawn as SVG: one row per name, one panel per figure, the rows shared across panels.

Each box spans q1–q3 of a row's values, a line marks the median, whiskers reach the minimum and
the maximum; hovering a box gives its numbers. A panel whose values span more than
:data:`LOG_SPAN` (largest over smallest) gets a log axis. Drawn by hand like the report's other
plots (sampling.report.plots), with their ticks, fonts and grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

import numpy as np

from sampling.report.labels import CHAR_W, LABEL_FONT
from sampling.report.plots import MONO, SANS, x_grid
from sampling.report.ticks import linear_ticks, log_ticks, plain

LOG_SPAN = 20.0
"""Largest over smallest value above which a panel's axis is logarithmic."""
PANEL_W = 190
PANEL_GAP = 18
ROW_H = 22
BOX_H = 12
TOP = 26  # room for the panels' titles
BOTTOM = 26  # ... for the tick labels
TICK_FONT_W = 6.4  # px per character of an 11 px tick label, generously (the sans font's digits)


@dataclass
class Panel:
    """One figure's values per row.

    Attributes:
        title: above the panel.
        values: per row its values (any length; none: an empty row).
        unit: appended to the numbers in the hover text.
    """

    title: str
    values: Sequence[np.ndarray]
    unit: str = ""


@dataclass
class _Scale:
    """A panel's x axis: values in [lo, hi] onto pixel columns [x0, x0 + w]."""

    lo: float
    hi: float
    log: bool
    x0: float
    w: float

    @classmethod
    def of(cls, values: np.ndarray, x0: float, w: float) -> _Scale:
        """Linear over ``values`` (finite), or log over their positive ones where those span > LOG_SPAN."""
        positive = values[values > 0]
        if positive.size and positive.max() / positive.min() > LOG_SPAN:
            lo, hi = float(positive.min()), float(positive.max())
            pad = 0.05 * math.log10(hi / lo)
            return cls(lo / 10**pad, hi * 10**pad, True, x0, w)
        lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)
        pad = 0.05 * (hi - lo) if hi > lo else 0.1 * abs(hi) or 1.0
        return cls(lo - pad, hi + pad, False, x0, w)

    def px(self, v: float) -> float:
        if self.log:
            return self.x0 + self.w * math.log10(v / self.lo) / math.log10(self.hi / self.lo)
        return self.x0 + self.w * (v - self.lo) / (self.hi - self.lo)

    def ticks(self) -> list[tuple[float, bool]]:
        """(value, labelled) per tick; labels that would touch the previous one dropped."""
        ticks = log_ticks(self.lo, self.hi) if self.log else [(v, True) for v in linear_ticks(self.lo, self.hi, 5)]
        out, right = [], -math.inf
        for v, labelled in ticks:
            half = len(plain(v)) * TICK_FONT_W / 2
            keep = labelled and self.px(v) - half > right + 4
            right = self.px(v) + half if keep else right
            out.append((v, keep))
        return out


def _stats(v: np.ndarray) -> tuple[float, ...]:
    return tuple(float(q) for q in np.quantile(v, (0.0, 0.25, 0.5, 0.75, 1.0)))


def box_plot_svg(names: Sequence[str], panels: Sequence[Panel], colours: Sequence[str], title: str,
                 noun: str = "values") -> tuple[str, int, int]:  # fmt: skip
    """The box plots as an SVG document; (text, width, height) in CSS pixels.

    Args:
        names: the rows' names, top to bottom (set left of the first panel).
        panels: the figures, left to right; each has one array of values per name.
        colours: each row's box fill (CSS colours, one per name).
        title: the document's accessible name.
        noun: what a row's values are, for the hover text ("5 tasks").
    """
    left = 8 + max((len(n) for n in names), default=1) * CHAR_W + 8
    width = int(math.ceil(left + len(panels) * (PANEL_W + PANEL_GAP)))
    h = ROW_H * max(len(names), 1)
    height = TOP + h + BOTTOM
    out = [f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' viewBox='0 0 {width} {height}' "
           f"font-family='{SANS}' fill='#222' role='img' aria-label='{escape(title)}'>",
           f"<rect width='{width}' height='{height}' fill='white'/>",
           f"<g font-family='{MONO}' font-size='{LABEL_FONT}' text-anchor='end'>"]  # fmt: skip
    out += [f"<text x='{left - 6:.1f}' y='{TOP + ROW_H * (k + 0.5) + 3.5:.1f}'>{escape(n)}</text>"
            for k, n in enumerate(names)]  # fmt: skip
    out.append("</g>")
    for j, panel in enumerate(panels):
        x0 = left + j * (PANEL_W + PANEL_GAP)
        shown = [np.asarray(v, np.float64)[np.isfinite(v)] for v in panel.values]
        scale = _Scale.of(np.concatenate([*shown, np.zeros(0)]), x0, PANEL_W)
        if scale.log:  # a log axis has no place for values <= 0
            shown = [v[v > 0] for v in shown]
        out.append(f"<text x='{x0 + PANEL_W / 2:.1f}' y='{TOP - 9}' text-anchor='middle' font-size='12'>"
                   f"{escape(panel.title)}{' (log)' if scale.log else ''}</text>")  # fmt: skip
        out.append(f"<rect x='{x0:.1f}' y='{TOP}' width='{PANEL_W}' height='{h}' fill='white' stroke='#333'/>")
        out += x_grid(scale.ticks(), scale.px, TOP, h)
        for k, (name, v) in enumerate(zip(names, shown, strict=True)):
            if v.size:
                out.append(_box(scale, TOP + ROW_H * (k + 0.5), _stats(v), colours[k],
                                f"{name}, {panel.title}", panel.unit, f"{v.size} {noun}"))  # fmt: skip
    out.append("</svg>")
    return "\n".join(out), width, height


def _box(scale: _Scale, y: float, stats: tuple[float, ...], colour: str, what: str, unit: str, count: str) -> str:
    lo, q1, med, q3, hi = (scale.px(v) for v in stats)
    numbers = ", ".join(f"{k} {v:.4g}{unit}" for k, v in zip(("min", "q1", "median", "q3", "max"), stats, strict=True))
    b = BOX_H / 2
    return (f"<g><title>{escape(what)}: {numbers} ({count})</title>"
            f"<path d='M{lo:.1f} {y:.1f}H{q1:.1f}M{q3:.1f} {y:.1f}H{hi:.1f}M{lo:.1f} {y - b / 2:.1f}v{b:.1f}"
            f"M{hi:.1f} {y - b / 2:.1f}v{b:.1f}' stroke='#333' fill='none'/>"
            f"<rect x='{q1:.1f}' y='{y - b:.1f}' width='{max(q3 - q1, 1.0):.1f}' height='{BOX_H}' fill='{colour}' "
            "fill-opacity='0.35' stroke='#333'/>"
            f"<line x1='{med:.1f}' y1='{y - b:.1f}' x2='{med:.1f}' y2='{y + b:.1f}' stroke='#000' stroke-width='2'/>"
            "</g>")  # fmt: skip
