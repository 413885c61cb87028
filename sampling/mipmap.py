"""Mip chains: GL level sizes, lazily built levels, and their device storage.

Level k has size ``max(1, floor(W / 2^k)) x max(1, floor(H / 2^k))`` down to 1x1 (GL 4.6 §8.14.3).
Each level is built from the one above it, separably, only when a lookup first needs it:

* ``"box"``: an even axis by the 2-tap box (so power-of-two levels are the 2x2 box); an odd axis
  n = 2m + 1 by the area-exact box out[i] = [(m−i)·x[2i] + m·x[2i+1] + (i+1)·x[2i+2]] / (2m+1),
  which weighs every input texel by the area it shares with the output texel, so no row or column
  is dropped.
* ``"lanczos"``: a Lanczos-3 windowed sinc scaled to the level ratio (sharper; may ring, and is not
  clamped, so an HDR level may overshoot its parent's range). Edges clamp.

All levels are built in linear light (a texture's data is decoded to linear when loaded).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from sampling._buffers import to_warp
from sampling._locked import TakesTurns
from sampling.kernels.types import Precision

MIP_FILTERS = ("box", "lanczos")


def level_sizes(width: int, height: int) -> list[tuple[int, int]]:
    """GL mip level sizes (w, h) from level 0 down to 1x1."""
    sizes = [(width, height)]
    while sizes[-1] != (1, 1):
        w, h = sizes[-1]
        sizes.append((max(1, w // 2), max(1, h // 2)))
    return sizes


def _box_axis(x: np.ndarray, axis: int) -> np.ndarray:
    n = x.shape[axis]
    if n == 1:
        return x
    x = np.moveaxis(x, axis, 0)
    m = n // 2
    if n % 2 == 0:
        out = 0.5 * (x[0::2] + x[1::2])
    else:
        i = np.arange(m, dtype=np.float64).reshape((m,) + (1,) * (x.ndim - 1))
        out = ((m - i) * x[0 : 2 * m : 2] + m * x[1 : 2 * m : 2] + (i + 1) * x[2 : 2 * m + 1 : 2]) / n
    return np.moveaxis(out, 0, axis)


def _lanczos_axis(x: np.ndarray, axis: int, lobes: int = 3) -> np.ndarray:
    n = x.shape[axis]
    if n == 1:
        return x
    m = n // 2
    scale = n / m
    centres = (np.arange(m) + 0.5) * scale - 0.5  # output texel centres in input texel units
    radius = lobes * scale
    first = np.floor(centres - radius).astype(int) + 1
    taps = int(np.ceil(2 * radius)) + 1
    idx = first[:, None] + np.arange(taps)[None, :]
    d = (idx - centres[:, None]) / scale
    w = np.sinc(d) * np.sinc(d / lobes) * (np.abs(d) < lobes)
    w /= w.sum(axis=1, keepdims=True)
    x = np.moveaxis(x, axis, 0)
    gathered = x[np.clip(idx, 0, n - 1)]  # (m, taps, ...)
    out = np.einsum("mt,mt...->m...", w, gathered)
    return np.moveaxis(out, 0, axis)


_AXIS_FILTERS = {"box": _box_axis, "lanczos": _lanczos_axis}


def downsample(level: np.ndarray, filter: str = "box") -> np.ndarray:
    """The next mip level of ``level`` (H, W, C), computed in float64, returned as float32."""
    axis_filter = _AXIS_FILTERS[filter]
    x = level.astype(np.float64)
    # Lanczos rings past its input (negative lobes): near FLT_MAX that is beyond float32, so the
    # level saturates at ±FLT_MAX instead of holding inf. The box filter never overshoots.
    flt_max = np.finfo(np.float32).max
    return np.clip(axis_filter(axis_filter(x, 1), 0), -flt_max, flt_max).astype(np.float32)


@dataclass(frozen=True)
class TexelStorage:
    """Levels 0..n−1 of a chain packed for the kernels (see docs/architecture.md).

    Attributes:
        texels: wp.array of vec4 (float32 or float64), every built level row-major, one after another.
        levels: wp.array of vec3i, (offset, width, height) per level.
        num_levels: how many levels are packed.
    """

    texels: object
    levels: object
    num_levels: int


TILE = 8  # texels per tile side: must match kernels/texel.py (TILE_SHIFT)


def tile_level(level: np.ndarray, dtype: type) -> np.ndarray:
    """One (h, w, C) level as (N, 4) RGBA in the kernels' tiled order, padded to whole tiles.

    Missing channels are 0 and missing alpha 1; padding texels are never read (wrap modes keep
    every index inside the level).
    """
    h, w, c = level.shape
    th, tw = -(-h // TILE), -(-w // TILE)
    padded = np.zeros((th * TILE, tw * TILE, 4), dtype=dtype)
    padded[..., 3] = 1.0
    padded[:h, :w, :c] = level
    return padded.reshape(th, TILE, tw, TILE, 4).transpose(0, 2, 1, 3, 4).reshape(-1, 4)


def pack_rgba(levels: Sequence[np.ndarray], dtype: type) -> tuple[np.ndarray, np.ndarray]:
    """Pack (h, w, C) levels into one tiled (N, 4) array and a level table of (offset, w, h)."""
    tiles = [tile_level(lv, dtype) for lv in levels]
    table = np.zeros((len(levels), 3), dtype=np.int32)
    offset = 0
    for k, (lv, t) in enumerate(zip(levels, tiles, strict=True)):
        table[k] = (offset, lv.shape[1], lv.shape[0])
        offset += t.shape[0]
    return np.concatenate(tiles), table


def texel_storage(levels: Sequence[np.ndarray], num_levels: int, precision: str, device: object) -> TexelStorage:
    """``levels`` packed (tiled, RGBA) on ``device`` in ``precision``; ``num_levels`` mip levels' worth."""
    import warp as wp

    prec = Precision.parse(precision, "precision")
    flat, table = pack_rgba(levels, prec.numpy)
    vec = wp.types.vector(4, prec.warp)
    # On the CPU the packed NumPy buffer itself (NumPy asks for transparent huge pages on large
    # allocations, Warp's allocator does not): fewer TLB misses on a footprint's scattered texels.
    return TexelStorage(
        texels=to_warp(flat, vec, device),
        levels=wp.array(table, dtype=wp.vec3i, device=device),
        num_levels=num_levels,
    )


class MipChain(TakesTurns):
    """The mip pyramid of one texture, built lazily.

    Args:
        level0: float32 (H, W, C) linear texels.
        filter: ``"box"`` or ``"lanczos"`` (see the module docstring).
        explicit: levels 1.. given by the user (each of GL size), used instead of building.
        codec: what a texel format does to a level (``codec(level) -> level``, e.g. a BC1 round
            trip): levels are built from the uncompressed levels above them, and lookups and
            :meth:`level` see each level after ``codec``. None: the texels as they are.
    """

    def __init__(self, level0: np.ndarray, filter: str = "box", explicit: Sequence[np.ndarray] = (),
                 codec: Callable[[np.ndarray], np.ndarray] | None = None):  # fmt: skip
        if filter not in MIP_FILTERS:
            raise ValueError(f"filter: expected one of {MIP_FILTERS}, got {filter!r}")
        # Normally built by Texture.mipmaps(), which has validated the data; checked here for direct use.
        if not isinstance(level0, np.ndarray) or level0.dtype != np.float32:
            got = getattr(level0, "dtype", type(level0).__name__)
            raise TypeError(f"level0: expected a float32 NumPy array (H, W, C), got {got}")
        if level0.ndim != 3 or 0 in level0.shape or level0.shape[2] > 4:
            raise ValueError(f"level0: expected a non-empty shape (H, W, C) with C in 1..4, got {level0.shape}")
        self.filter = filter
        h, w = level0.shape[:2]
        self.sizes = level_sizes(w, h)
        self.channels = level0.shape[2]
        self._levels: list[np.ndarray] = [level0, *explicit]
        self._storage: dict[tuple, TexelStorage] = {}
        self.explicit = bool(explicit)
        self._codec = codec
        self._decoded: list[np.ndarray] = []
        self._init_lock()  # building a level and packing take turns (TakesTurns)

    @property
    def num_levels(self) -> int:
        """Levels in the full GL chain (q + 1), built or not."""
        return len(self.sizes)

    @property
    def built(self) -> int:
        """How many levels exist now (level 0 counts)."""
        return len(self._levels)

    def ensure(self, last: int) -> None:
        """Build every level up to ``last`` (inclusive), each from its parent."""
        last = min(int(last), self.num_levels - 1)
        with self._lock:
            while len(self._levels) <= last:
                self._levels.append(downsample(self._levels[-1], self.filter))

    def level(self, k: int) -> np.ndarray:
        """Level ``k`` as lookups read it, float32 (h, w, C), building it (and its parents) if needed."""
        self.source_level(k)
        return self._sampled(k + 1)[k]

    def source_level(self, k: int) -> np.ndarray:
        """Level ``k`` before the codec (the same as :meth:`level` without one)."""
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise TypeError(f"k: expected an integer level, got {k!r}")
        if not 0 <= k < self.num_levels:
            raise ValueError(f"k: level {k} outside 0..{self.num_levels - 1}")
        self.ensure(k)
        return self._levels[k]

    def _sampled(self, count: int) -> list[np.ndarray]:
        """Levels 0..count−1 (built) after the codec."""
        if self._codec is None:
            return self._levels[:count]
        with self._lock:
            while len(self._decoded) < count:
                self._decoded.append(self._codec(self._levels[len(self._decoded)]))
            return self._decoded[:count]

    @property
    def bytes_per_level(self) -> list[int]:
        """Bytes of each level of the full chain as float32 texels with this chain's channels."""
        return [w * h * self.channels * 4 for w, h in self.sizes]

    @property
    def overhead(self) -> float:
        """Memory of levels 1..q as a fraction of level 0 (1/3 in the limit for power-of-two)."""
        b = self.bytes_per_level
        return sum(b[1:]) / b[0]

    def storage(self, num_levels: int, precision: str, device: object) -> TexelStorage:
        """Levels 0..num_levels−1 packed on ``device`` in ``precision``, cached until more are built."""
        if precision not in ("float32", "float64"):
            raise ValueError(f"precision: expected 'float32' or 'float64', got {precision!r}")
        num_levels = max(1, min(num_levels, self.num_levels))
        key = (precision, str(device))
        with self._lock:
            cached = self._storage.get(key)
            if cached is not None and cached.num_levels >= num_levels:
                return cached
            self.ensure(num_levels - 1)
            storage = texel_storage(self._sampled(num_levels), num_levels, precision, device)
            self._storage[key] = storage
            return storage
