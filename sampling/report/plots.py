"""The report's plots, time (or memory traffic) against RMSE, log-log, drawn as SVG.

Each point is a configuration: its median time with the interquartile range of the interleaved
repeats as a horizontal bar, against its RMSE; the noise-aware Pareto front (sampling.report.pareto)
is ringed (not joined: with spreads it need not be monotone). Colours are the filter families,
markers the LOD sources; hovering a point gives its numbers.

The SVG is written here rather than by matplotlib with adjustText placing the labels: importing the
two and placing the labels of three plots took about 5 s of CPU, several times what the rest of a
default report takes, where these few dozen marks take milliseconds, stay sharp at any zoom and
carry their numbers. The labels go where they cover the least (sampling.report.labels).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

from sampling._files import atomic_write_text
from sampling.report.labels import LABEL_FONT, MARKER_R, Box, place_labels
from sampling.report.pareto import timing_of
from sampling.report.ticks import log_ticks, plain

PANELS = (("rmse", "box pixel filter"), ("rmse_gaussian", "Gaussian pixel filter"))
SOURCE_MARKERS = {"exact": "o", "coarse": "v", "fine": "s", "cone": "^", "cone_aniso": "D"}
"""The marker of each LOD source (colours are the filter families)."""
FAMILY_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                  "#bcbd22", "#17becf")  # fmt: skip
"""Colours of the filter families in the order they first appear (matplotlib's tab10)."""
TIME_AXES = {
    "time_s_textured": "textured surfaces' lookups",
    "time_s": "whole frame's lookups",
}
"""What the x axis of a time plot measures, per time key (``settings.timing.rank_key``)."""

WIDTH = 650
PLOT = (66, 34, 570, 400)  # the axes' box: left, top, width, height (px)
RING_R = 7.5
LEGEND_COLUMNS = 4
LEGEND_ROW = 18
LEGEND_MARK_W = 13 + 8  # a legend entry's mark and the gap after its text (px)
LEGEND_CHAR_W = 6.3  # px per character of an 11 px legend text, generously
MONO = "DejaVu Sans Mono, Menlo, Consolas, Liberation Mono, monospace"
SANS = "system-ui, DejaVu Sans, Helvetica, Arial, sans-serif"


@dataclass
class Point:
    """One configuration on a plot.

    Attributes:
        x, y: the value on each axis (both > 0).
        name: the label.
        colour: CSS colour.
        marker: one of :data:`SOURCE_MARKERS`' values.
        x_lo, x_hi: the horizontal bar's ends (None: no bar).
        ring: on the Pareto front.
        tip: the hover text.
    """

    x: float
    y: float
    name: str
    colour: str
    marker: str = "o"
    x_lo: float | None = None
    x_hi: float | None = None
    ring: bool = False
    tip: str = ""


@dataclass
class Polyline:
    """A line through values on a plot, drawn under the points, with a dot at each vertex.

    Attributes:
        xy: the vertices' (x, y) values (both > 0), in drawing order.
        colour: CSS colour.
        width: stroke width in pixels.
        opacity: stroke opacity.
        dots: draw each vertex as a small dot.
        tip: the hover text.
    """

    xy: Sequence[tuple[float, float]]
    colour: str = "#8c8c8c"
    width: float = 0.8
    opacity: float = 0.7
    dots: bool = True
    tip: str = ""


@dataclass
class LogAxes:
    """Log-log axes mapped onto :data:`PLOT` (pixels grow right and down)."""

    x0: float
    x1: float
    y0: float
    y1: float
    box: tuple[int, int, int, int] = PLOT

    @classmethod
    def around(cls, xs: Sequence[float], ys: Sequence[float], pad: float = 0.07) -> LogAxes:
        """Axes spanning ``xs`` and ``ys`` with ``pad`` of each log span either side."""

        def span(vs):
            lo, hi = math.log10(min(vs)), math.log10(max(vs))
            extra = max(hi - lo, 0.3) * pad + (0.15 if hi == lo else 0.0)
            return 10 ** (lo - extra), 10 ** (hi + extra)

        return cls(*span(xs), *span(ys))

    def px(self, x: float) -> float:
        """Pixel column of ``x``."""
        left, _, w, _ = self.box
        return left + w * (math.log10(x) - math.log10(self.x0)) / (math.log10(self.x1) - math.log10(self.x0))

    def py(self, y: float) -> float:
        """Pixel row of ``y``."""
        _, top, _, h = self.box
        return top + h * (math.log10(self.y1) - math.log10(y)) / (math.log10(self.y1) - math.log10(self.y0))


def _marker(x: float, y: float, kind: str, colour: str) -> str:
    r = MARKER_R
    fill = f"fill='{colour}'"
    if kind == "s":
        return f"<rect x='{x - r:.1f}' y='{y - r:.1f}' width='{2 * r:.1f}' height='{2 * r:.1f}' {fill}/>"
    corners = {"v": ((-1.15, -0.8), (1.15, -0.8), (0, 1.2)), "^": ((-1.15, 0.8), (1.15, 0.8), (0, -1.2)),
               "D": ((0, -1.3), (1.3, 0), (0, 1.3), (-1.3, 0))}.get(kind)  # fmt: skip
    if corners is None:
        return f"<circle cx='{x:.1f}' cy='{y:.1f}' r='{r}' {fill}/>"
    pts = " ".join(f"{x + a * r:.1f},{y + b * r:.1f}" for a, b in corners)
    return f"<polygon points='{pts}' {fill}/>"


def x_grid(ticks: Sequence[tuple[float, bool]], px, top: float, h: float) -> list[str]:
    """Vertical grid lines, ticks below the axes and the labelled ticks' values.

    Args:
        ticks: (value, labelled) per tick (:func:`sampling.report.ticks.log_ticks`).
        px: value -> pixel column.
        top: the axes' top row in pixels.
        h: their height in pixels.
    """
    out = []
    for v, labelled in ticks:
        x = px(v)
        out.append(f"<line x1='{x:.1f}' y1='{top}' x2='{x:.1f}' y2='{top + h}' stroke='#000' "
                   f"stroke-opacity='{0.22 if labelled else 0.09}'/>")  # fmt: skip
        out.append(f"<line x1='{x:.1f}' y1='{top + h}' x2='{x:.1f}' y2='{top + h + (5 if labelled else 3)}' "
                   "stroke='#333'/>")  # fmt: skip
        if labelled:
            out.append(f"<text x='{x:.1f}' y='{top + h + 17}' text-anchor='middle' font-size='11'>{plain(v)}</text>")
    return out


def _axes_marks(ax: LogAxes, xlabel: Sequence[str], ylabel: str, title: str) -> list[str]:
    """Grid, ticks with plain labels, axis labels and title."""
    left, top, w, h = ax.box
    out = [f"<rect x='{left}' y='{top}' width='{w}' height='{h}' fill='white' stroke='#333' stroke-width='1'/>"]
    out += x_grid(log_ticks(ax.x0, ax.x1), ax.px, top, h)
    for v, labelled in log_ticks(ax.y0, ax.y1):
        y = ax.py(v)
        out.append(f"<line x1='{left}' y1='{y:.1f}' x2='{left + w}' y2='{y:.1f}' stroke='#000' "
                   f"stroke-opacity='{0.22 if labelled else 0.09}'/>")  # fmt: skip
        out.append(f"<line x1='{left - (5 if labelled else 3)}' y1='{y:.1f}' x2='{left}' y2='{y:.1f}' stroke='#333'/>")
        if labelled:
            out.append(f"<text x='{left - 7}' y='{y + 4:.1f}' text-anchor='end' font-size='11'>{plain(v)}</text>")
    for k, line in enumerate(xlabel):
        out.append(f"<text x='{left + w / 2}' y='{top + h + 36 + 15 * k}' text-anchor='middle' font-size='12'>"
                   f"{escape(line)}</text>")  # fmt: skip
    out.append(f"<text transform='translate(15 {top + h / 2}) rotate(-90)' text-anchor='middle' font-size='12'>"
               f"{escape(ylabel)}</text>")  # fmt: skip
    out.append(f"<text x='{WIDTH / 2}' y='20' text-anchor='middle' font-size='13'>{escape(title)}</text>")
    return out


def _legend_mark(x: float, y: float, marker: str, colour: str) -> str:
    """A legend entry's mark: a marker, the front's ring (``ring``), a thin line (``line``) or a bold ringed one."""
    if marker == "ring":
        return f"<circle cx='{x:.1f}' cy='{y}' r='{RING_R}' fill='none' stroke='#000'/>"
    if marker in ("line", "front"):
        width, ring = (0.8, "") if marker == "line" else (2.0, _legend_mark(x, y, "ring", colour))
        return (f"<line x1='{x - 10:.1f}' y1='{y}' x2='{x + 10:.1f}' y2='{y}' stroke='{colour}' "
                f"stroke-width='{width}'/>{ring}")  # fmt: skip
    return _marker(x, y, marker, colour)


def _polyline(ax: LogAxes, line: Polyline) -> str:
    pts = " ".join(f"{ax.px(x):.1f},{ax.py(y):.1f}" for x, y in line.xy)
    out = [f"<g><title>{escape(line.tip)}</title>" if line.tip else "<g>",
           f"<polyline points='{pts}' fill='none' stroke='{line.colour}' stroke-width='{line.width}' "
           f"stroke-opacity='{line.opacity}' stroke-linejoin='round'/>"]  # fmt: skip
    if line.dots:
        out += [f"<circle cx='{ax.px(x):.1f}' cy='{ax.py(y):.1f}' r='1.6' fill='{line.colour}' "
                f"fill-opacity='{line.opacity}'/>" for x, y in line.xy]  # fmt: skip
    return "".join(out) + "</g>"


def scatter_svg(points: Sequence[Point], xlabel: Sequence[str], ylabel: str, title: str,
                legend: Sequence[tuple[str, str, str]], ring_legend: bool,
                lines: Sequence[Polyline] = ()) -> tuple[str, int, int]:  # fmt: skip
    """The plot as an SVG document; (text, width, height) in CSS pixels.

    Args:
        points: what to draw (values > 0).
        xlabel: the x axis label's lines.
        ylabel: the y axis label.
        title: above the axes.
        legend: (colour, marker, text) per legend entry; marker a :data:`SOURCE_MARKERS` value, or
            ``ring``, ``line`` (a thin line) or ``front`` (a bold line through a ring).
        ring_legend: add the Pareto front's ring to the legend.
        lines: polylines drawn under the points (the axes span their vertices too).
    """
    xs = [p.x for p in points] + [p.x_lo for p in points if p.x_lo] + [p.x_hi for p in points if p.x_hi]
    vertices = [v for line in lines for v in line.xy]
    xs += [x for x, _ in vertices]
    ax = LogAxes.around(xs or [1.0], [p.y for p in points] + [y for _, y in vertices] or [1.0])
    entries = [("#000", "ring", "Pareto front")] * ring_legend + list(legend)
    left, top, w, h = ax.box
    legend_top = top + h + 36 + 15 * len(xlabel) + 12
    # as many columns as the longest entry leaves room for, at most LEGEND_COLUMNS
    widest = max((LEGEND_MARK_W + LEGEND_CHAR_W * len(text) for _, _, text in entries), default=0.0)
    columns = max(1, min(LEGEND_COLUMNS, int((WIDTH - 24) // max(widest, 1.0))))
    height = legend_top + LEGEND_ROW * -(-len(entries) // columns) + 6
    out = [f"<svg xmlns='http://www.w3.org/2000/svg' width='{WIDTH}' height='{height}' viewBox='0 0 {WIDTH} {height}' "
           f"font-family='{SANS}' fill='#222' role='img' aria-label='{escape(title)}'>",
           f"<rect width='{WIDTH}' height='{height}' fill='white'/>"]  # fmt: skip
    out += _axes_marks(ax, xlabel, ylabel, title)
    centres = [(ax.px(p.x), ax.py(p.y)) for p in points]
    obstacles = [Box(ax.px(x) - 2, ax.py(y) - 2, ax.px(x) + 2, ax.py(y) + 2) for x, y in vertices]
    for p, (x, y) in zip(points, centres, strict=True):
        obstacles.append(Box(x - MARKER_R - 1, y - MARKER_R - 1, x + MARKER_R + 1, y + MARKER_R + 1))
        if p.x_lo is not None and p.x_hi is not None:
            obstacles.append(Box(ax.px(p.x_lo), y - 2.5, ax.px(p.x_hi), y + 2.5))
        if p.ring:
            obstacles.append(Box(x - RING_R, y - RING_R, x + RING_R, y + RING_R))
    area = Box(left + 2, top + 2, left + w - 2, top + h - 2)
    labels = place_labels(centres, [p.name for p in points], obstacles, area)
    out += [_polyline(ax, line) for line in lines]
    for placed, (x, y) in zip(labels, centres, strict=True):  # leader lines under the points
        if placed.leader:
            tx, ty = placed.box.nearest(x, y)
            out.append(f"<line x1='{x:.1f}' y1='{y:.1f}' x2='{tx:.1f}' y2='{ty:.1f}' stroke='#999' "
                       "stroke-width='0.7'/>")
    for p, (x, y) in zip(points, centres, strict=True):
        out.append(f"<g><title>{escape(p.tip or p.name)}</title>")
        if p.x_lo is not None and p.x_hi is not None and p.x_hi > p.x_lo:
            a, b = ax.px(p.x_lo), ax.px(p.x_hi)
            out.append(f"<path d='M{a:.1f} {y:.1f}H{b:.1f}M{a:.1f} {y - 2.5:.1f}v5M{b:.1f} {y - 2.5:.1f}v5' "
                       f"stroke='{p.colour}' stroke-width='1' fill='none'/>")  # fmt: skip
        out.append(_marker(x, y, p.marker, p.colour))
        if p.ring:
            out.append(f"<circle cx='{x:.1f}' cy='{y:.1f}' r='{RING_R}' fill='none' stroke='#000' stroke-width='1'/>")
        out.append("</g>")
    out.append(f"<g font-family='{MONO}' font-size='{LABEL_FONT}'>")
    for p, placed in zip(points, labels, strict=True):
        b = placed.box
        out.append(f"<text x='{b.x0 + 1:.1f}' y='{b.y1 - 3.5:.1f}'>{escape(p.name)}</text>")
    out.append("</g>")
    col_w = WIDTH / columns
    for k, (colour, marker, text) in enumerate(entries):
        x = 24 + col_w * (k % columns)
        y = legend_top + LEGEND_ROW * (k // columns) + 6
        out.append(f"{_legend_mark(x, y, marker, colour)}<text x='{x + 13:.1f}' y='{y + 4}' font-size='11'>"
                   f"{escape(text)}</text>")  # fmt: skip
    out.append("</svg>")
    return "\n".join(out), WIDTH, height


def point_styles(rows: Sequence[dict], ok: Sequence[int]) -> tuple[list[tuple[str, str]], list[tuple[str, str, str]]]:
    """(colour, marker) per row of ``ok``, and the legend: one entry per filter family and LOD source."""
    families = list(dict.fromkeys(r["family"] for r in rows))
    colours = {f: FAMILY_COLOURS[k % len(FAMILY_COLOURS)] for k, f in enumerate(families)}
    styles, legend = [], {}
    for i in ok:
        fam, source = rows[i]["family"], rows[i].get("derivatives", "exact")
        style = (colours[fam], SOURCE_MARKERS.get(source, "o"))
        styles.append(style)
        legend[(families.index(fam), source)] = (*style, fam if source == "exact" else f"{fam}, LOD: {source}")
    return styles, [legend[k] for k in sorted(legend, key=lambda k: (k[0], str(k[1])))]


def write_svg(path: str, svg: tuple[str, int, int]) -> tuple[str, int, int]:
    """Write ``svg`` (text, width, height) to ``path`` atomically; return it."""
    atomic_write_text(path, svg[0] + "\n")
    return svg


def time_error_plot(
    path: str, rows: Sequence[dict], error_key: str, front: Sequence[int], time_kind: str = "time",
    time_key: str = "time_s",
) -> tuple[str, int, int]:
    """Write one truth's plot to ``path`` (SVG); return (the SVG, its width, its height in pixels).

    One plot per truth (not two panels of one) so that a narrow screen stacks them.

    Args:
        path: the SVG file to write (atomically).
        rows: results rows (``name``, ``family``, ``time_s``, optional ``time_s_q1``/``time_s_q3``, ``error_key``).
        error_key: ``"rmse"`` (box truth) or ``"rmse_gaussian"``.
        front: indices of the Pareto front against that truth.
        time_kind: what the times are (e.g. "CPU time (all threads)"), for the axis label.
        time_key: which time the x axis shows (``time_s_textured``: the textured surfaces' lookups).
    """
    t = [timing_of(r, error_key, time_key) for r in rows]
    ok = [i for i, x in enumerate(t) if x.error == x.error and x.error > 0 and x.median > 0]
    styles, legend = point_styles(rows, ok)
    on_front = set(front)
    points = [
        Point(t[i].median * 1e3, t[i].error, rows[i]["name"], colour, marker, t[i].q1 * 1e3, t[i].q3 * 1e3,
              i in on_front, f"{rows[i]['name']}: {t[i].median * 1e3:.3g} ms (q1–q3 {t[i].q1 * 1e3:.3g}–"
              f"{t[i].q3 * 1e3:.3g}), RMSE {t[i].error:.4g}" + (", on the Pareto front" if i in on_front else ""))
        for i, (colour, marker) in zip(ok, styles, strict=True)
    ]  # fmt: skip
    xlabel = (f"{TIME_AXES.get(time_key, time_key)}: {time_kind} per frame",
              "(ms; median, bars: q1–q3 of repeats; log)")  # fmt: skip
    title = f"time against RMSE: ground truth with the {dict(PANELS)[error_key]}"
    return write_svg(path, scatter_svg(points, xlabel, "RMSE (linear, display range; log)", title, legend, True))


def traffic_error_plot(path: str, rows: Sequence[dict], model: str) -> tuple[str, int, int]:
    """Write the DRAM-bytes-per-pixel against RMSE (box truth) plot to ``path`` (SVG); return it and its size.

    Rows without a traffic figure (filters without a texel trace) are left out.
    """
    ok = [i for i, r in enumerate(rows) if r.get("dram_bytes_per_pixel") and (r.get("rmse") or 0) > 0]
    styles, legend = point_styles(rows, ok)
    points = [
        Point(rows[i]["dram_bytes_per_pixel"], rows[i]["rmse"], rows[i]["name"], colour, marker,
              tip=f"{rows[i]['name']}: {rows[i]['dram_bytes_per_pixel']:.3g} B/px, RMSE {rows[i]['rmse']:.4g}")
        for i, (colour, marker) in zip(ok, styles, strict=True)
    ]  # fmt: skip
    xlabel = ("DRAM bytes per pixel, all texture lookups (log)", model)
    title = "memory traffic against RMSE: ground truth with the box pixel filter"
    return write_svg(path, scatter_svg(points, xlabel, "RMSE (linear, display range; log)", title, legend, False))
