"""tiles(): the 64 KB tiles (and packed mip tails) a lookup's texel trace touches, and their bytes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling._buffers import to_warp
from sampling._launch import parallel_launch
from sampling.cost.trace import TexelTrace
from sampling.residency.feedback import read_rows
from sampling.residency.layout import TILE_BYTES, ChainLayout, trace_layout

PACKED = -1
"""Tile x and y of a packed-mip-tail entry in :attr:`TileSet.tiles` (its level: the tail's first level)."""


@dataclass(frozen=True)
class TileSet:
    """A set of tiles of one texture's tiled mip chain.

    Attributes:
        tiles: int32 (N, 3) rows (level, tile x, tile y), sorted; a packed tail is one row
            (first packed level, -1, -1). Cube maps: (N, 4) rows (face, level, tile x, tile y).
        layout: the chain's tiling (tile shape, packed tail, formats).
    """

    tiles: np.ndarray
    layout: ChainLayout

    @property
    def tile_count(self) -> int:
        """64 KB tiles of the set, a packed tail counting its own tiles."""
        tail = self.tiles[:, -1] == PACKED
        return int((~tail).sum() + tail.sum() * self.layout.tail_tiles)

    @property
    def resident_bytes(self) -> int:
        """Bytes these tiles keep resident: 64 KB per standard tile, the packed tail's tiles once per face."""
        return self.tile_count * TILE_BYTES

    @property
    def full_chain_bytes(self) -> int:
        """Bytes of the whole tiled chain (every level of every face, packed tails included)."""
        return self.layout.full_chain_bytes

    @property
    def share(self) -> float:
        """``resident_bytes / full_chain_bytes``."""
        return self.resident_bytes / self.full_chain_bytes

    def keys(self) -> np.ndarray:
        """int64 (N,) one key per tile (:func:`tile_keys`' numbering)."""
        return tile_keys(self.layout, self.tiles)


def tile_keys(layout: ChainLayout, tiles: np.ndarray) -> np.ndarray:
    """One int64 per :attr:`TileSet.tiles` row: dense, face-major then level-major, a face's tail last."""
    tiles = np.asarray(tiles, np.int64).reshape(-1, 4 if layout.faces == 6 else 3)
    face = tiles[:, 0] if layout.faces == 6 else np.zeros(len(tiles), np.int64)
    return _keys(layout, face, tiles[:, -3], tiles[:, -2], tiles[:, -1])


def _keys(layout: ChainLayout, face, level, x, y, texels: bool = False) -> np.ndarray:
    """Keys of tiles (x, y tile indices) or, with ``texels``, of the tiles holding texels (x, y)."""
    base, width = level_bases(layout)
    level = np.asarray(level, np.int64)
    std = level < layout.packed_first
    key = np.full(level.shape, base[-1], np.int64)
    lv, tx, ty = level[std], np.asarray(x, np.int64)[std], np.asarray(y, np.int64)[std]
    if texels:
        tx, ty = tx // layout.tile_shape[0], ty // layout.tile_shape[1]
    key[std] = base[lv] + ty * width[lv] + tx
    return np.asarray(face, np.int64) * (base[-1] + 1) + key


def keys_to_tiles(layout: ChainLayout, keys: np.ndarray) -> np.ndarray:
    """The :attr:`TileSet.tiles` rows of ``keys`` (the inverse of :func:`tile_keys`)."""
    base, width = level_bases(layout)
    face, k = np.divmod(np.asarray(keys, np.int64), base[-1] + 1)
    tail = k == base[-1]
    level = np.where(tail, layout.packed_first, np.searchsorted(base, k, "right") - 1)
    lv = np.minimum(level, max(layout.packed_first - 1, 0))
    ty, tx = np.divmod(k - base[lv], width[lv])
    tx, ty = np.where(tail, PACKED, tx), np.where(tail, PACKED, ty)
    cols = [face, level, tx, ty] if layout.faces == 6 else [level, tx, ty]
    return np.stack(cols, 1).astype(np.int32)


def level_bases(layout: ChainLayout) -> tuple[np.ndarray, np.ndarray]:
    """Per standard level, its first key (``base[-1]``: the tail's) and its tiles across."""
    grids = [layout.tile_grid(k) for k in range(layout.packed_first)]
    counts = np.asarray([nx * ny for nx, ny in grids], np.int64)
    base = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    width = np.asarray([nx for nx, _ in grids] or [1], np.int64)
    return base, width


def all_tiles(layout: ChainLayout) -> np.ndarray:
    """Every tile of the chain as :attr:`TileSet.tiles` rows, packed tails included (a chain always has one)."""
    base, _ = level_bases(layout)
    return keys_to_tiles(layout, np.arange(layout.faces * (int(base[-1]) + 1)))


def touched_keys(trace: TexelTrace, layout: ChainLayout, zero_weight: bool = False) -> np.ndarray:
    """The tile key (:func:`tile_keys`) of every memory read of ``trace``, one per read, repeats kept."""
    keep = read_rows(trace, zero_weight)
    return _keys(layout, trace.face[keep], trace.level[keep], trace.x[keep], trace.y[keep], texels=True)


def touched_tile_keys(trace: TexelTrace, layout: ChainLayout, zero_weight: bool = False,
                      device: str | None = "cpu") -> np.ndarray:  # fmt: skip
    """The sorted distinct keys of the tiles ``trace`` reads: :func:`touched_keys`' set, one Warp pass over the rows."""
    import warp as wp

    from sampling.kernels.residency import mark_tiles_kernel

    base, width = level_bases(layout)
    per_face = int(base[-1]) + 1
    touched = np.zeros(layout.faces * per_face, np.int32)  # an accumulator: rows mark it, nothing reads it first
    if trace.rows:

        def ints(a):
            return to_warp(np.ascontiguousarray(a, np.int32), wp.int32, device)

        sizes = np.asarray(layout.level_sizes, np.int32)
        out = ints(touched)
        parallel_launch(mark_tiles_kernel, trace.rows, [
            ints(trace.level), ints(trace.x), ints(trace.y), ints(trace.face),
            to_warp(trace.weight, wp.float32, device), ints(sizes[:, 0]), ints(sizes[:, 1]), ints(base),
            ints(width), *layout.tile_shape, layout.packed_first, per_face, layout.faces, int(zero_weight), out,
        ], device)  # fmt: skip
        touched = out.numpy()
    return np.flatnonzero(touched)


def tiles(trace: TexelTrace, texture, *, texel_format: str | None = None, zero_weight: bool = False,
          device: str | None = "cpu") -> TileSet:  # fmt: skip
    """The 64 KB tiles of ``texture``'s tiled mip chain that the lookup of ``trace`` reads.

    Args:
        trace: the lookup's :class:`~sampling.cost.trace.TexelTrace` (2D, cube map or SAT).
        texture: the ``Texture`` (or cube map) it reads; a trace of another texture is refused.
        texel_format: the format the chain is tiled in (``rgba32f``, ``rgba16f``, ``rgba8``, ``bc1``,
            ``bc7``); None: the texture's own (cube maps: rgba32f). A SAT trace tiles its table.
        zero_weight: count reads of zero filter weight too (default: only weighted texels).
        device: the Warp device of the marking pass (the trace's arrays are host arrays).

    Returns:
        A :class:`TileSet`: ``.tiles``, ``.resident_bytes``, ``.full_chain_bytes``.
    """
    zero_weight = _validate.flag(zero_weight, "zero_weight")
    layout = trace_layout(trace, texture, texel_format)
    return TileSet(keys_to_tiles(layout, touched_tile_keys(trace, layout, zero_weight, device)), layout)
