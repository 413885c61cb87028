"""Placing a plot's point labels where they overlap nothing, greedily.

The labels are set in a monospace font, so their boxes are known without a font's metrics: the
most crowded points first, each label at the nearest of a ring of candidate positions that overlaps
no label, marker or bar already there, with a leader line when it had to move away from its point.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

LABEL_FONT = 10  # px, monospace: a character is 0.6 em wide in every common monospace font
CHAR_W = 0.6 * LABEL_FONT
MARKER_R = 3.5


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
