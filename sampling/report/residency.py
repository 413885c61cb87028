"""The report's residency figures: each configuration's resident tiles, and the error-vs-budget study.

Per configuration, the tiles the frame's texel traces touch (:func:`sampling.residency.tiles`'
rule, zero-weight reads excluded) over every texture and cube map it reads, priced in the format the
memory traffic is priced in (a block format where the texture is stored in one, else the cache
model's texel format), against the full tiled chains of those textures (docs/residency.md).
"""

from __future__ import annotations

import numpy as np

from sampling.residency.layout import TILE_SHAPES, ChainLayout
from sampling.residency.tiles import TileSet, keys_to_tiles, level_bases, touched_tile_keys

RESIDENCY_FIELDS = ("resident_mb", "resident_share")


def residency_layout(level_sizes, faces: int, sat_entry_bytes: int, block_format: str | None,
                     texel_format: str) -> ChainLayout:  # fmt: skip
    """The tiled chain a trace's texture is priced in: its SAT's, its block format's, else ``texel_format``'s.

    ``texel_format`` (the cache model's) falls back to rgba32f where it has no tile shape.
    """
    fmt = "sat" if sat_entry_bytes else block_format or (texel_format if texel_format in TILE_SHAPES else "rgba32f")
    return ChainLayout.of(level_sizes, faces, fmt)


def flagged_tile_keys(layout: ChainLayout, texels: np.ndarray) -> np.ndarray:
    """The sorted keys (``sampling.residency.tiles`` numbering) of the tiles holding a flagged texel.

    ``texels``: one flag per texel of the chain, faces one after another, each face's levels in
    order, each level row-major (the cache model's texel numbering, ``AddressTables.texel_base``).
    The same set as :func:`~sampling.residency.tiles.touched_tile_keys` of the rows that raised the
    flags, reduced per tile over the flags instead of marked per row.
    """
    base, width = level_bases(layout)
    per_face_keys = int(base[-1]) + 1
    sizes = layout.level_sizes
    offsets = np.concatenate([[0], np.cumsum([w * h for w, h in sizes])]).astype(np.int64)
    tw, th = layout.tile_shape
    flags = np.asarray(texels).reshape(layout.faces, int(offsets[-1]))
    keys = []
    for f in range(layout.faces):
        for k in range(layout.packed_first):
            w, h = sizes[k]
            level = flags[f, offsets[k]:offsets[k + 1]].reshape(h, w)
            nx, ny = layout.tile_grid(k)
            if (nx * tw, ny * th) != (w, h):
                padded = np.zeros((ny * th, nx * tw), level.dtype)
                padded[:h, :w] = level
                level = padded
            ty, tx = np.nonzero(level.reshape(ny, th, nx, tw).any(axis=(1, 3)))
            keys.append(f * per_face_keys + int(base[k]) + ty * int(width[k]) + tx)
        if layout.packed_first < len(sizes) and flags[f, offsets[layout.packed_first]:].any():
            keys.append(np.array([f * per_face_keys + int(base[-1])]))
    return np.sort(np.concatenate(keys)).astype(np.int64) if keys else np.zeros(0, np.int64)


def tile_bytes(layout: ChainLayout, keys: np.ndarray) -> int:
    """Resident bytes of the tiles ``keys`` of ``layout``."""
    return TileSet(keys_to_tiles(layout, keys), layout).resident_bytes


def residency_figures(resident: int, full: int, textures: int) -> dict:
    """The results.json fields of ``resident`` bytes of tiles out of ``full`` chain bytes over ``textures`` textures."""
    if not textures:
        return {"resident_mb": None, "resident_share": None, "resident_bytes": 0, "full_chain_bytes": 0}
    return {"resident_mb": resident / 2**20, "resident_share": resident / full, "resident_bytes": resident,
            "full_chain_bytes": full}  # fmt: skip


def frame_residency(traces, texel_format: str, device: str | None = "cpu") -> dict:
    """``resident_mb`` (MiB of touched tiles), ``resident_share`` (of the full chains) and the byte counts.

    Args:
        traces: a :class:`~sampling.report.cost.FrameTraces` (one merged trace per texture read).
        texel_format: the format uncompressed textures are priced in (rgba32f where it has no tile shape).
        device: the Warp device of the marking pass.
    """
    resident = full = 0
    for trace, fmt in zip(traces.traces, traces.formats, strict=True):
        layout = residency_layout(trace.level_sizes, trace.faces, trace.sat_entry_bytes, fmt, texel_format)
        resident += tile_bytes(layout, touched_tile_keys(trace, layout, device=device))
        full += layout.full_chain_bytes
    return residency_figures(resident, full, len(traces.traces))
