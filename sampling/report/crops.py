"""Zoomed crops chosen from the data: where the filters disagree most, and the zone plate.

Fixed crops (the horizon's middle, a sphere's edge) miss whatever a given scene makes hard, so the
windows are picked from the images themselves. Disagreement is the per-pixel variance across the
filters' images (display range, mean over channels), summed over a square window with a summed-area
table; windows are taken greedily, best first, never overlapping one already taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Crop:
    """A square window of the image, in pixels: [x0, x1) x [y0, y1).

    Attributes:
        x0, y0, x1, y1: the half-open pixel rectangle.
        label: what it shows (``"filters disagree most (1)"``, ``"zone plate"``).
    """

    x0: int
    y0: int
    x1: int
    y1: int
    label: str

    @property
    def box(self) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1)."""
        return self.x0, self.y0, self.x1, self.y1

    @property
    def rect_text(self) -> str:
        """The rectangle as a reader finds it in the full image (inclusive pixel indices)."""
        return f"x {self.x0}–{self.x1 - 1}, y {self.y0}–{self.y1 - 1} ({self.x1 - self.x0}x{self.y1 - self.y0} px)"


def crop_side(width: int, height: int) -> int:
    """Window side: about a sixth of the shorter image side, a multiple of 8 in [8, 96]."""
    side = int(round(min(width, height) / 6 / 8)) * 8
    return int(min(max(side, 8), 96, width, height))


def crop_zoom(side: int) -> int:
    """Integer zoom that shows a ``side``-pixel crop at about 256 screen pixels (2x to 8x)."""
    return int(min(max(256 // side, 2), 8))


def window_sums(values: np.ndarray, side: int) -> np.ndarray:
    """Sums of ``values`` (H, W) over every ``side`` x ``side`` window, indexed by its top-left corner."""
    sat = np.zeros((values.shape[0] + 1, values.shape[1] + 1))
    sat[1:, 1:] = np.cumsum(np.cumsum(np.asarray(values, np.float64), axis=0), axis=1)
    return sat[side:, side:] - sat[:-side, side:] - sat[side:, :-side] + sat[:-side, :-side]


def disagreement(images: list[np.ndarray]) -> np.ndarray:
    """Per-pixel variance across ``images`` (each (H, W, C), display range), mean over channels."""
    # Running sums, one image at a time (a stack of every filter's image would be the report's
    # largest array), of the differences from the first image: the variance is theirs, and float32
    # sums of small differences lose nothing that matters to where the crops go.
    ref = np.asarray(images[0], np.float32)
    total = np.zeros(ref.shape, np.float32)
    squares = np.zeros_like(total)
    for image in images[1:]:
        d = np.subtract(image, ref, dtype=np.float32)
        total += d
        d *= d
        squares += d
    total /= len(images)
    squares /= len(images)
    total *= total
    squares -= total
    return np.maximum(squares, 0.0).mean(axis=-1)


def _take(scores: np.ndarray, side: int, taken: list[tuple[int, int]]) -> tuple[int, int] | None:
    """Best top-left corner of ``scores`` at least ``side`` / 2 away from every window in ``taken``.

    The gap keeps two crops from showing the two halves of one feature side by side.
    """
    s = scores.copy()
    reach = side + side // 2
    for y, x in taken:
        s[max(0, y - reach + 1) : y + reach, max(0, x - reach + 1) : x + reach] = -np.inf
    if not np.isfinite(s).any():
        return None
    y, x = np.unravel_index(int(np.argmax(s)), s.shape)
    return int(y), int(x)


def _materials_in(material_id: np.ndarray | None, names: list[str] | None, box) -> str:
    """The materials covering at least a tenth of ``box``, most first ("background" for id -1)."""
    if material_id is None or names is None:
        return ""
    x0, y0, x1, y1 = box
    ids, counts = np.unique(material_id[y0:y1, x0:x1], return_counts=True)
    keep = [(c, i) for i, c in zip(ids, counts, strict=True) if c >= 0.1 * counts.sum()]
    return ", ".join(names[i] if 0 <= i < len(names) else "background" for _, i in sorted(keep, reverse=True))


def choose_crops(
    images: list[np.ndarray],
    material_id: np.ndarray | None = None,
    zone_material_id: int | None = None,
    count: int = 3,
    material_names: list[str] | None = None,
) -> list[Crop]:
    """The zone plate's window (where its filters disagree most), then ``count`` windows of most disagreement.

    Args:
        images: every filter's image (H, W, C), display range.
        material_id: per-pixel material ids (H, W) of the base render (-1: background).
        zone_material_id: the zone plate material's id, None for no zone-plate crop.
        count: disagreement windows wanted (fewer when the image has no room for more).
        material_names: names by material id: the labels then say which materials a window shows.
    """
    h, w = images[0].shape[:2]
    side = crop_side(w, h)
    scores = window_sums(disagreement(images), side)
    crops: list[Crop] = []
    taken: list[tuple[int, int]] = []
    if material_id is not None and zone_material_id is not None:
        cover = window_sums(material_id == zone_material_id, side)
        if cover.max() > 0:
            # windows mostly on the zone plate, the most disagreeing of them
            full = cover >= min(0.75 * side * side, cover.max())
            y, x = np.unravel_index(int(np.argmax(np.where(full, scores, -np.inf))), scores.shape)
            taken.append((int(y), int(x)))
            crops.append(Crop(int(x), int(y), int(x) + side, int(y) + side, "zone plate"))
    for k in range(count):
        corner = _take(scores, side, taken)
        if corner is None:
            break
        y, x = corner
        taken.append(corner)
        on = _materials_in(material_id, material_names, (x, y, x + side, y + side))
        crops.append(Crop(x, y, x + side, y + side, f"filters disagree most ({k + 1}" + (f", on {on})" if on else ")")))
    return crops
