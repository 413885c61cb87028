"""Pictures for reports: sRGB PNGs, false-colour maps with their colour bars, zoomed crops.

A report writes a few hundred PNGs (every filter's image and maps at the report's size), so the
colour maps go through a 256-entry lookup table and the PNGs are written with zlib's fastest level
on a thread pool (zlib releases the GIL); the files are larger but a 640x400 report takes seconds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cache

import numpy as np

from sampling._files import atomic_write
from sampling._launch import cpu_threads
from sampling.texture import linear_to_srgb

# zlib level 1: several times faster than the default 6 on these images, files ~30 % larger
PNG_COMPRESS_LEVEL = 1
NO_DATA_GREY = 64


def write_png(path: str, rgb8: np.ndarray) -> None:
    """Write an 8-bit image to ``path`` atomically (no partial file is ever left)."""
    import imageio.v3 as iio

    atomic_write(
        path,
        lambda tmp: iio.imwrite(tmp, rgb8, extension=".png", compress_level=PNG_COMPRESS_LEVEL),
        suffix=".png",
    )


def write_pngs(jobs: Iterable[tuple[str, np.ndarray]]) -> None:
    """Write every (path, image) of ``jobs`` on a thread pool; the first error is raised."""
    with ThreadPoolExecutor(max_workers=cpu_threads()) as pool:
        for f in [pool.submit(write_png, p, img) for p, img in jobs]:
            f.result()


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear colours (H, W, C) → 8-bit sRGB (H, W, 3)."""
    img = np.asarray(linear, np.float32)  # float32 rounds to the same 8-bit levels, twice as fast
    if img.ndim == 2:
        img = img[..., None]
    if img.shape[-1] == 1:
        img = np.repeat(img, 3, axis=-1)
    img = img[..., :3]
    return np.round(linear_to_srgb(img) * 255.0).astype(np.uint8)


@cache
def _lut(cmap: str) -> np.ndarray:
    import matplotlib

    return (matplotlib.colormaps[cmap](np.linspace(0.0, 1.0, 256))[:, :3] * 255.0 + 0.5).astype(np.uint8)


@dataclass(frozen=True)
class Scale:
    """How a scalar map becomes colours, and how its colour bar is labelled.

    Attributes:
        cmap: matplotlib colour map name.
        vmin, vmax: the values at the two ends (for ``log``, positive: the map shows log10 of the value).
        log: log10 scale.
        label: what the values are, with their unit.
    """

    cmap: str
    vmin: float
    vmax: float
    log: bool = False
    label: str = ""

    def normalise(self, values: np.ndarray) -> np.ndarray:
        """Values → [0, 1] along the bar (clipped at both ends; NaN → 0)."""
        v = np.asarray(values, np.float32)  # 256 colours: float32 is ample, and twice as fast
        lo, hi = self.vmin, self.vmax
        if self.log:
            v = np.log10(np.maximum(v, np.float32(lo)))
            lo, hi = math.log10(lo), math.log10(hi)
        span = hi - lo if hi > lo else 1.0
        return np.clip((np.nan_to_num(v, nan=lo) - np.float32(lo)) * np.float32(1.0 / span), 0.0, 1.0)

    def ticks(self, count: int = 5) -> list[tuple[float, str]]:
        """(position in [0, 1], label) of the bar's ticks: decades on a log scale, even steps otherwise."""
        if self.log:
            lo, hi = math.log10(self.vmin), math.log10(self.vmax)
            decades = range(math.ceil(lo - 1e-9), math.floor(hi + 1e-9) + 1)
            span = hi - lo or 1.0
            return [((d - lo) / span, f"1e{d}" if d else "1") for d in decades]
        from matplotlib.ticker import MaxNLocator

        span = self.vmax - self.vmin or 1.0
        values = [v for v in MaxNLocator(count, steps=[1, 2, 2.5, 5, 10]).tick_values(self.vmin, self.vmax)
                  if self.vmin - 1e-9 * span <= v <= self.vmax + 1e-9 * span]  # fmt: skip
        return [((v - self.vmin) / span, f"{0.0 if abs(v) < 1e-12 * span else v:.3g}") for v in values]

    def gradient_stops(self, count: int = 17) -> list[str]:
        """CSS colours along the bar, evenly spaced (for a ``linear-gradient``)."""
        lut = _lut(self.cmap)
        rgb = [lut[int(round(k * 255 / (count - 1)))] for k in range(count)]
        return [f"#{int(r):02x}{int(g):02x}{int(b):02x}" for r, g, b in rgb]


def false_colour(values: np.ndarray, scale: Scale, mask: np.ndarray | None = None) -> np.ndarray:
    """A scalar map (H, W) as 8-bit RGB through ``scale``; pixels where ``mask`` is False are grey."""
    idx = np.round(scale.normalise(values) * 255.0).astype(np.uint8)
    rgb = _lut(scale.cmap)[idx]
    if mask is not None:
        rgb[~mask] = NO_DATA_GREY
    return rgb


def zoom(rgb8: np.ndarray, box: tuple[int, int, int, int], scale: int) -> np.ndarray:
    """Crop ``box`` = (x0, y0, x1, y1) and enlarge it ``scale`` times with square pixels."""
    x0, y0, x1, y1 = box
    crop = rgb8[y0:y1, x0:x1]
    return np.repeat(np.repeat(crop, scale, axis=0), scale, axis=1)


def outline(rgb8: np.ndarray, boxes: Iterable[tuple[int, int, int, int]], colour=(255, 64, 255)) -> np.ndarray:
    """A copy of ``rgb8`` with a one-pixel outline just outside each box (where it fits)."""
    out = rgb8.copy()
    h, w = out.shape[:2]
    for x0, y0, x1, y1 in boxes:
        xa, xb, ya, yb = max(x0 - 1, 0), min(x1, w - 1), max(y0 - 1, 0), min(y1, h - 1)
        out[ya, xa : xb + 1] = colour
        out[yb, xa : xb + 1] = colour
        out[ya : yb + 1, xa] = colour
        out[ya : yb + 1, xb] = colour
    return out
