"""The report's plots, time (or memory traffic) against RMSE, log-log, drawn as SVG.

Each point is a configuration: its median time with the interquartile range of the interleaved
repeats as a horizontal bar, against its RMSE; the noise-aware Pareto front (sampling.report.pareto)
is ringed (not joined: with spreads it need not be monotone). Colours are the filter families,
markers the LOD sources; hovering a point gives its numbers.

The SVG is written here rather than by matplotlib with adjustText placing the labels: importing the
two and placing the labels of three plots took about 5 s of CPU, several times what the rest of a
default report takes, where these few dozen marks take milliseconds, stay sharp at any zoom and
carry their numbers. The labels are set in a monospace font, so their boxes are known without a
font's metrics, and placed greedily (:func:`place_labels`): the most crowded points first, each
label at the nearest of a ring of candidate positions that overlaps no label, marker or bar already
there, with a leader line when it had to move away from its point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

import numpy as np

from sampling._files import atomic_write_text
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
LABEL_FONT = 10  # px, monospace: a character is 0.6 em wide in every common monospace font
CHAR_W = 0.6 * LABEL_FONT
MARKER_R = 3.5
RING_R = 7.5
LEGEND_COLUMNS = 4
LEGEND_ROW = 18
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


@dataclass
class Box:
    """An axis-aligned rectangle in pixels."""

    x0: float
    y0: float
    x1: float
    y1: float

    def nearest(self, x: float, y: float) -> tuple[float, float]:
        """The point of the box nearest to (x, y)."""
        return min(max(x, self.x0), self.x1), min(max(y, self.y0), self.y1)


@dataclass
class Placed:
    """Where a label went: its box and whether it needs a leader line to its point."""

    box: Box
    leader: bool = False


# 16 directions, up-right first (a tie goes to the reading position), at growing distances
_DIRECTIONS = sorted(((math.cos(a), -math.sin(a)) for a in (k * math.pi / 8 for k in range(16))),
                     key=lambda d: abs(math.atan2(-d[1], d[0]) - math.pi / 8))  # fmt: skip
_RADII = (2.0, 8.0, 16.0, 28.0, 44.0, 64.0, 90.0, 120.0)
_OVERLAP_LABEL = 50.0  # cost of a pixel of label over label, in pixels of distance from the point
_OVERLAP_MARK = 20.0  # ... of label over a marker, ring or bar


def label_size(name: str) -> tuple[float, float]:
    """(width, height) in pixels of ``name`` as a label."""
    return len(name) * CHAR_W + 2.0, LABEL_FONT + 3.0


def _overlaps(boxes: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Area each of ``boxes`` (N, 4: x0, y0, x1, y1) shares with all of ``others`` (M, 4) together."""
    if len(others) == 0:
        return np.zeros(len(boxes))
    b, o = boxes[:, None, :], others[None, :, :]
    w = np.minimum(b[..., 2], o[..., 2]) - np.maximum(b[..., 0], o[..., 0])
    h = np.minimum(b[..., 3], o[..., 3]) - np.maximum(b[..., 1], o[..., 1])
    return (np.maximum(w, 0.0) * np.maximum(h, 0.0)).sum(axis=1)


def place_labels(centres: Sequence[tuple[float, float]], names: Sequence[str], obstacles: Sequence[Box],
                 area: Box) -> list[Placed]:  # fmt: skip
    """A box for each label, near its point, overlapping as little as it can.

    Each label, the most crowded points' first, takes the candidate position of least cost: its
    distance from the point plus a price per pixel it covers of labels already placed and of
    ``obstacles``; candidates lie on rings of growing radius around the point (box side or corner
    nearest the point at that distance) and must lie inside ``area``.

    Args:
        centres: the points' pixel positions.
        names: their labels.
        obstacles: what labels should not cover (markers, rings, bars).
        area: where labels must stay (the axes' box).
    """
    n = len(centres)
    if n == 0:
        return []
    xy = np.asarray(centres, np.float64)
    crowd = (np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) < 60).sum(axis=1)
    marks = np.array([[o.x0, o.y0, o.x1, o.y1] for o in obstacles], np.float64).reshape(-1, 4)
    radii = np.repeat(np.asarray(_RADII), len(_DIRECTIONS))
    dx, dy = (np.tile(np.asarray(c), len(_RADII)) for c in zip(*_DIRECTIONS, strict=True))
    placed: list[Placed | None] = [None] * n
    taken = np.zeros((0, 4))
    for i in sorted(range(n), key=lambda k: (-crowd[k], centres[k][0])):
        (cx, cy), (w, h) = centres[i], label_size(names[i])
        # the box's side (or corner) nearest the point sits the radius plus the marker's from it
        x0 = cx + dx * (MARKER_R + radii) + (dx - 1) * w / 2
        y0 = cy + dy * (MARKER_R + radii) + (dy - 1) * h / 2
        boxes = np.stack([x0, y0, x0 + w, y0 + h], axis=1)
        cost = radii + _OVERLAP_LABEL * _overlaps(boxes, taken) + _OVERLAP_MARK * _overlaps(boxes, marks)
        inside = (x0 >= area.x0) & (y0 >= area.y0) & (x0 + w <= area.x1) & (y0 + h <= area.y1)
        if inside.any():
            k = int(np.argmin(np.where(inside, cost, np.inf)))  # the first of equal costs: nearest, up-right
            best = Placed(Box(*boxes[k]), bool(radii[k] > 8.0))
        else:  # no room inside the axes at all: right of the point
            best = Placed(Box(cx + MARKER_R + 2, cy - h / 2, cx + MARKER_R + 2 + w, cy + h / 2))
        placed[i] = best
        taken = np.vstack([taken, [[best.box.x0, best.box.y0, best.box.x1, best.box.y1]]])
    return [p for p in placed if p is not None]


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


def _axes_marks(ax: LogAxes, xlabel: Sequence[str], ylabel: str, title: str) -> list[str]:
    """Grid, ticks with plain labels, axis labels and title."""
    left, top, w, h = ax.box
    out = [f"<rect x='{left}' y='{top}' width='{w}' height='{h}' fill='white' stroke='#333' stroke-width='1'/>"]
    for v, labelled in log_ticks(ax.x0, ax.x1):
        x = ax.px(v)
        out.append(f"<line x1='{x:.1f}' y1='{top}' x2='{x:.1f}' y2='{top + h}' stroke='#000' "
                   f"stroke-opacity='{0.22 if labelled else 0.09}'/>")  # fmt: skip
        out.append(f"<line x1='{x:.1f}' y1='{top + h}' x2='{x:.1f}' y2='{top + h + (5 if labelled else 3)}' "
                   "stroke='#333'/>")  # fmt: skip
        if labelled:
            out.append(f"<text x='{x:.1f}' y='{top + h + 17}' text-anchor='middle' font-size='11'>{plain(v)}</text>")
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


def scatter_svg(points: Sequence[Point], xlabel: Sequence[str], ylabel: str, title: str,
                legend: Sequence[tuple[str, str, str]], ring_legend: bool) -> tuple[str, int, int]:  # fmt: skip
    """The plot as an SVG document; (text, width, height) in CSS pixels.

    Args:
        points: what to draw (values > 0).
        xlabel: the x axis label's lines.
        ylabel: the y axis label.
        title: above the axes.
        legend: (colour, marker, text) per legend entry.
        ring_legend: add the Pareto front's ring to the legend.
    """
    xs = [p.x for p in points] + [p.x_lo for p in points if p.x_lo] + [p.x_hi for p in points if p.x_hi]
    ax = LogAxes.around(xs or [1.0], [p.y for p in points] or [1.0])
    entries = [("#000", "ring", "Pareto front")] * ring_legend + list(legend)
    left, top, w, h = ax.box
    legend_top = top + h + 36 + 15 * len(xlabel) + 12
    height = legend_top + LEGEND_ROW * -(-len(entries) // LEGEND_COLUMNS) + 6
    out = [f"<svg xmlns='http://www.w3.org/2000/svg' width='{WIDTH}' height='{height}' viewBox='0 0 {WIDTH} {height}' "
           f"font-family='{SANS}' fill='#222' role='img' aria-label='{escape(title)}'>",
           f"<rect width='{WIDTH}' height='{height}' fill='white'/>"]  # fmt: skip
    out += _axes_marks(ax, xlabel, ylabel, title)
    centres = [(ax.px(p.x), ax.py(p.y)) for p in points]
    obstacles = []
    for p, (x, y) in zip(points, centres, strict=True):
        obstacles.append(Box(x - MARKER_R - 1, y - MARKER_R - 1, x + MARKER_R + 1, y + MARKER_R + 1))
        if p.x_lo is not None and p.x_hi is not None:
            obstacles.append(Box(ax.px(p.x_lo), y - 2.5, ax.px(p.x_hi), y + 2.5))
        if p.ring:
            obstacles.append(Box(x - RING_R, y - RING_R, x + RING_R, y + RING_R))
    area = Box(left + 2, top + 2, left + w - 2, top + h - 2)
    labels = place_labels(centres, [p.name for p in points], obstacles, area)
    for placed, (x, y) in zip(labels, centres, strict=True):  # leader lines under everything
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
    col_w = WIDTH / LEGEND_COLUMNS
    for k, (colour, marker, text) in enumerate(entries):
        x = 24 + col_w * (k % LEGEND_COLUMNS)
        y = legend_top + LEGEND_ROW * (k // LEGEND_COLUMNS) + 6
        mark = (f"<circle cx='{x:.1f}' cy='{y}' r='{RING_R}' fill='none' stroke='#000'/>" if marker == "ring"
                else _marker(x, y, marker, colour))  # fmt: skip
        out.append(f"{mark}<text x='{x + 13:.1f}' y='{y + 4}' font-size='11'>{escape(text)}</text>")
    out.append("</svg>")
    return "\n".join(out), WIDTH, height


def _styles(rows: Sequence[dict], ok: Sequence[int]) -> tuple[list[tuple[str, str]], list[tuple[str, str, str]]]:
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


def _write(path: str, svg: tuple[str, int, int]) -> tuple[str, int, int]:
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
    styles, legend = _styles(rows, ok)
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
    return _write(path, scatter_svg(points, xlabel, "RMSE (linear, display range; log)", title, legend, True))


def traffic_error_plot(path: str, rows: Sequence[dict], model: str) -> tuple[str, int, int]:
    """Write the DRAM-bytes-per-pixel against RMSE (box truth) plot to ``path`` (SVG); return it and its size.

    Rows without a traffic figure (filters without a texel trace) are left out.
    """
    ok = [i for i, r in enumerate(rows) if r.get("dram_bytes_per_pixel") and (r.get("rmse") or 0) > 0]
    styles, legend = _styles(rows, ok)
    points = [
        Point(rows[i]["dram_bytes_per_pixel"], rows[i]["rmse"], rows[i]["name"], colour, marker,
              tip=f"{rows[i]['name']}: {rows[i]['dram_bytes_per_pixel']:.3g} B/px, RMSE {rows[i]['rmse']:.4g}")
        for i, (colour, marker) in zip(ok, styles, strict=True)
    ]  # fmt: skip
    xlabel = ("DRAM bytes per pixel, all texture lookups (log)", model)
    title = "memory traffic against RMSE: ground truth with the box pixel filter"
    return _write(path, scatter_svg(points, xlabel, "RMSE (linear, display range; log)", title, legend, False))
