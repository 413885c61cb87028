"""Pictures for reports: sRGB PNGs, false-colour maps with their colour bars, zoomed crops.

A report writes a few hundred PNGs (every filter's image and maps at the report's size), so encoding
them is most of its cost. A false-colour map is a paletted PNG, one byte per pixel through its colour
map's 255 colours (:mod:`sampling.report.colormaps`) and a grey for "no value": about five times
faster to encode than the same map as RGB, and half the size (Pillow writes it). An RGB picture is
encoded by imagecodecs' libpng with one PNG row filter (Paeth), about twice as fast as Pillow, which
tries every filter on every row, for files of the same size. Both use zlib's fastest level.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache

import numpy as np

from sampling._files import atomic_write
from sampling.report.colormaps import LEVELS, table
from sampling.report.ticks import linear_ticks
from sampling.texture import linear_to_srgb

PNG_COMPRESS_LEVEL = 1
Z_RLE = 3  # zlib's run-length strategy: a map's runs of one colour compress a third faster, and no larger
NO_DATA_GREY = 64


@dataclass(frozen=True)
class Paletted:
    """An 8-bit paletted picture: what a false-colour map is before it becomes RGB.

    Attributes:
        index: (H, W) uint8, each pixel's palette entry.
        palette: (N, 3) uint8 RGB, N ≤ 256.
    """

    index: np.ndarray
    palette: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        """(H, W, 3), the shape of :meth:`rgb`."""
        return (*self.index.shape, 3)

    def rgb(self) -> np.ndarray:
        """The picture as 8-bit RGB (H, W, 3)."""
        return np.take(self.palette, self.index, axis=0)


def write_png(path: str, picture: np.ndarray | Paletted, atomic: bool = True) -> None:
    """Write an 8-bit RGB (H, W, 3) or grey (H, W) image, or a :class:`Paletted` one, to ``path``.

    Args:
        path: the file.
        picture: what to write.
        atomic: through a temporary file renamed into place, so that no partial file is ever left;
            False writes ``path`` directly, for a folder that is itself put in place whole (a
            report's staging folder), where the temporary file and rename only cost time.
    """
    if isinstance(picture, Paletted):
        from PIL import Image

        img = Image.fromarray(np.ascontiguousarray(picture.index, np.uint8))
        img.putpalette(np.ascontiguousarray(picture.palette, np.uint8).tobytes())

        def write(target: str) -> None:
            img.save(target, format="PNG", compress_level=PNG_COMPRESS_LEVEL, compress_type=Z_RLE)
    else:
        import imagecodecs

        data = imagecodecs.png_encode(np.ascontiguousarray(picture, np.uint8), level=PNG_COMPRESS_LEVEL,
                                      filter=imagecodecs.PNG.FILTER.PAETH)  # fmt: skip

        def write(target: str) -> None:
            with open(target, "wb") as fh:
                fh.write(data)

    if atomic:
        atomic_write(path, write, suffix=".png")
    else:
        write(path)


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear colours (H, W, C) → 8-bit sRGB (H, W, 3): ``round(255 * linear_to_srgb(float32 value))``, NaN → 0."""
    img = np.asarray(linear, np.float32)  # float32 rounds to the same 8-bit levels, twice as fast
    if img.ndim == 2:
        img = img[..., None]
    if img.shape[-1] == 1:
        img = np.repeat(img, 3, axis=-1)
    clipped = np.empty((*img.shape[:-1], 3), np.float32)
    np.fmax(img[..., :3], 0.0, out=clipped)  # fmax and fmin take the number over a NaN
    np.fmin(clipped, 1.0, out=clipped)
    next_first, codes = _srgb8_tables()
    bits = clipped.view(np.uint32)
    code = np.take(codes, bits >> _BIN_SHIFT)  # np.take: several times faster than indexing with an array
    code += bits >= np.take(next_first, code)
    return code


# The 8-bit sRGB code of a linear value is a step function of the float32 value: the code each
# bin of 2^13 consecutive float32 values (below 0.1 % of a value wide) starts with, plus one where
# the value has passed the next code's first value, is exactly what sRGB-encoding and rounding
# each value gives, at a fifth of the cost (the power function is most of a report's colour work).
_BIN_SHIFT = 13
_ONE_BITS = 0x3F800000  # 1.0f


def _srgb8_exact(values: np.ndarray) -> np.ndarray:
    """The 8-bit codes of float32 ``values`` in [0, 1] the direct way: the encoding, then rounding."""
    return np.round(linear_to_srgb(np.asarray(values, np.float32)) * 255.0).astype(np.uint8)


@cache
def _srgb8_tables() -> tuple[np.ndarray, np.ndarray]:
    """(the bits of the smallest float32 whose code is k + 1, for k = 0..255; the code of each bin's start)."""
    lo = np.zeros(256, np.int64)
    hi = np.full(256, _ONE_BITS + 1, np.int64)  # bisect over the bits: non-negative floats sort as their bits
    wanted = np.arange(256)
    while (hi > lo).any():
        mid = (lo + hi) // 2
        below = _srgb8_exact(np.minimum(mid, _ONE_BITS).astype(np.uint32).view(np.float32)) < wanted
        lo, hi = np.where(below, mid + 1, lo), np.where(below, hi, mid)
    first = np.append(lo, 2**32 - 1).astype(np.uint32)  # code 256: never reached (first[0] is 0)
    starts = (np.arange((_ONE_BITS >> _BIN_SHIFT) + 1, dtype=np.uint32) << _BIN_SHIFT).view(np.float32)
    codes = _srgb8_exact(starts)
    if np.any(np.diff(first[1:256] >> _BIN_SHIFT) == 0):  # two steps in one bin: a bin is too wide
        raise AssertionError("the sRGB tables' bins are too wide for 8-bit codes")
    return first[1:].copy(), codes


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

    def normalise(self, values: np.ndarray, top: float = 1.0, bottom: float = 0.0) -> np.ndarray:
        """Values → [bottom, top] along the bar, [0, 1] by default (clipped at both ends; NaN → bottom), float32."""
        v = np.array(values, np.float32)  # 255 colours: float32 is ample, and twice as fast
        lo, hi = self.vmin, self.vmax
        if self.log:  # the natural log: NumPy's float32 log is vectorised, its log10 five times slower
            np.maximum(v, np.float32(lo), out=v)
            np.log(v, out=v)
            lo, hi = math.log(lo), math.log(hi)
        gain = (top - bottom) / (hi - lo if hi > lo else 1.0)
        v *= np.float32(gain)
        v += np.float32(bottom - lo * gain)
        np.fmax(v, bottom, out=v)  # fmax and fmin take the number over a NaN: NaN → bottom
        return np.fmin(v, top, out=v)

    def ticks(self, count: int = 5) -> list[tuple[float, str]]:
        """(position in [0, 1], label) of the bar's ticks: decades on a log scale, even steps otherwise."""
        if self.log:
            lo, hi = math.log10(self.vmin), math.log10(self.vmax)
            decades = range(math.ceil(lo - 1e-9), math.floor(hi + 1e-9) + 1)
            span = hi - lo or 1.0
            return [((d - lo) / span, f"1e{d}" if d else "1") for d in decades]
        span = self.vmax - self.vmin or 1.0
        return [((v - self.vmin) / span, f"{0.0 if abs(v) < 1e-12 * span else v:.3g}")
                for v in linear_ticks(self.vmin, self.vmax, count)]  # fmt: skip

    def gradient_stops(self, count: int = 17) -> list[str]:
        """CSS colours along the bar, evenly spaced (for a ``linear-gradient``)."""
        lut = table(self.cmap)
        rgb = [lut[int(round(k * (LEVELS - 1) / (count - 1)))] for k in range(count)]
        return [f"#{int(r):02x}{int(g):02x}{int(b):02x}" for r, g, b in rgb]


def colour_index(values: np.ndarray, scale: Scale, mask: np.ndarray | None = None) -> Paletted:
    """A scalar map (H, W) through ``scale`` as a paletted picture; pixels where ``mask`` is False are grey."""
    values = np.asarray(values)
    small_ints = values.dtype.kind in "iu" and values.size and 0 <= values.min() and values.max() < 1 << 16
    if small_ints:  # counts (texels, probes, samples): each distinct count coloured once, then looked up
        idx = np.take(_index(np.arange(int(values.max()) + 1), scale), values)
    else:
        idx = _index(values, scale)
    if mask is not None:
        idx[~np.asarray(mask, bool)] = LEVELS  # the palette's entry after the map's colours
    palette = np.concatenate([table(scale.cmap), np.full((1, 3), NO_DATA_GREY, np.uint8)])
    return Paletted(idx, palette)


def _index(values: np.ndarray, scale: Scale) -> np.ndarray:
    """Each value's palette entry in ``scale``'s colour map, (H, W) uint8."""
    return scale.normalise(values, LEVELS - 0.5, 0.5).astype(np.uint8)  # truncating x + 0.5: rounding x


def false_colour(values: np.ndarray, scale: Scale, mask: np.ndarray | None = None) -> np.ndarray:
    """A scalar map (H, W) as 8-bit RGB (H, W, 3) through ``scale``; pixels where ``mask`` is False are grey."""
    return colour_index(values, scale, mask).rgb()


def zoom(rgb8: np.ndarray, box: tuple[int, int, int, int], scale: int) -> np.ndarray:
    """Crop ``box`` = (x0, y0, x1, y1) and enlarge it ``scale`` times with square pixels."""
    x0, y0, x1, y1 = box
    crop = rgb8[y0:y1, x0:x1]
    h, w = crop.shape[:2]
    blocks = np.broadcast_to(crop[:, None, :, None], (h, scale, w, scale, *crop.shape[2:]))  # one copy, not two
    return blocks.reshape(h * scale, w * scale, *crop.shape[2:])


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
