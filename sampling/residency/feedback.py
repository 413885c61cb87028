"""Sampler feedback from texel traces: D3D12's MinMip and MipRegionUsed feedback maps (docs/residency.md).

A *mip region* is ``rw`` x ``rh`` texels; the MinMip map holds, per region of level 0, the most
detailed level read there (0xFF: none, the decoded value D3D12 gives an unrequested region); the
MipRegionUsed map holds, per level N, one flag per region of level N's own texels. Both are built
from the rows of a :class:`~sampling.cost.trace.TexelTrace`, so every filter that has a trace
(anisotropic probes, EWA, cubic, stochastic, cube maps) has feedback, exactly as its texels fall.
"""

from __future__ import annotations

import numpy as np

from sampling import _validate
from sampling.cost.trace import TexelTrace
from sampling.residency.layout import trace_layout

KINDS = ("min_mip", "mip_region_used")
SMALL_TAIL_RULES = ("exact", "lowest")
NOT_REQUESTED = 0xFF
"""A MinMip entry no read reached (D3D12's decoded value for an unrequested region)."""


def check_region(region: object, level0: tuple[int, int]) -> tuple[int, int]:
    """``region`` as (rw, rh) after D3D12's mip-region rules: each a power of two, >= 4 and <= half of level 0."""
    if (not isinstance(region, (tuple, list)) or len(region) != 2
            or not all(isinstance(r, (int, np.integer)) and not isinstance(r, bool) for r in region)):  # fmt: skip
        raise ValueError(f"region: expected (width, height) in texels, two integers, got {region!r}")
    for r, size, axis in zip(region, level0, ("width", "height"), strict=True):
        if r < 4 or r & (r - 1) or 2 * r > size:
            raise ValueError(f"region: {axis} {r} must be a power of two, >= 4 and <= half of level 0's {axis} "
                             f"({size}), as D3D12 sampler feedback requires")  # fmt: skip
    return int(region[0]), int(region[1])


def read_rows(trace: TexelTrace, zero_weight: bool) -> np.ndarray:
    """Rows that read memory: inside their level (a border texel reads none), weighted unless ``zero_weight``."""
    sizes = np.asarray(trace.level_sizes, np.int32)[trace.level]
    keep = (trace.x >= 0) & (trace.y >= 0) & (trace.x < sizes[:, 0]) & (trace.y < sizes[:, 1])
    if not zero_weight:
        keep &= trace.weight != 0
    return keep


def texels_read(trace: TexelTrace, zero_weight: bool = False) -> list[np.ndarray]:
    """Per level, a boolean (faces, h, w) map of the texels the trace reads."""
    keep = read_rows(trace, zero_weight)
    level, face, x, y = (a[keep] for a in (trace.level, trace.face, trace.x, trace.y))
    maps = []
    for k, (w, h) in enumerate(trace.level_sizes):
        m = np.zeros((trace.faces, h, w), bool)
        on = level == k
        m[face[on], y[on], x[on]] = True
        maps.append(m)
    return maps


def _texel_spans(size0: int, size: int, region: int) -> tuple[np.ndarray, np.ndarray]:
    """Per level-0 region along one axis, the first and one-past-last texel of a ``size``-wide level it overlaps.

    Texel n of the level covers level-0 texels [n·size0/size, (n + 1)·size0/size).
    """
    start = np.arange(0, size0, region, dtype=np.int64)
    stop = np.minimum(start + region, size0)
    return (start * size) // size0, -(-(stop * size) // size0)


def feedback(trace: TexelTrace, texture, region: tuple[int, int] = (64, 64), kind: str = "min_mip", *,
             zero_weight: bool = False, small_tail: str = "exact") -> np.ndarray | list[np.ndarray]:  # fmt: skip
    """The sampler-feedback map the lookup of ``trace`` writes for ``texture``.

    Args:
        trace: the lookup's :class:`~sampling.cost.trace.TexelTrace` (2D, cube map or SAT).
        texture: the ``Texture`` (or cube map) it reads; a trace of another texture is refused.
        region: (rw, rh) texels of a mip region: powers of two, >= 4, <= half of level 0.
        kind: ``"min_mip"``: uint8 (faces..., ceil(H0 / rh), ceil(W0 / rw)), per region of level 0 the
            most detailed level a read texel overlaps (NOT_REQUESTED = 0xFF where none does);
            ``"mip_region_used"``: one bool array per level N, (faces..., ceil(H_N / rh),
            ceil(W_N / rw)), True where a texel of level N in that region is read. Cube maps have
            a leading face axis (6, GL order); 2D textures none.
        zero_weight: the spec lets zero-weight reads write feedback or not; False (default) counts
            only texels whose filter weight is nonzero, True counts every read.
        small_tail: the spec's small-tail-mip freedom for ``"min_mip"``: a level N narrower than
            W0 / rw (or shorter than H0 / rh) may write N (``"exact"``, default) or the lowest
            such level (``"lowest"``).

    Returns:
        The map described under ``kind`` (a new array, or a list of them).

    Raises:
        ValueError: naming ``region``, ``kind``, ``small_tail`` or ``trace`` (not of this texture).
    """
    _validate.choice(kind, "kind", KINDS)
    _validate.choice(small_tail, "small_tail", SMALL_TAIL_RULES)
    zero_weight = _validate.flag(zero_weight, "zero_weight")
    layout = trace_layout(trace, texture)
    (w0, h0), sizes = layout.level_sizes[0], layout.level_sizes
    rw, rh = check_region(region, (w0, h0))
    used = texels_read(trace, zero_weight)
    if kind == "mip_region_used":
        maps = []
        for (w, h), m in zip(sizes, used, strict=True):
            ny, nx = -(-h // rh), -(-w // rw)
            pad = np.zeros((trace.faces, ny * rh, nx * rw), bool)
            pad[:, :h, :w] = m
            maps.append(pad.reshape(trace.faces, ny, rh, nx, rw).any(axis=(2, 4)))
        return [m[0] for m in maps] if trace.faces == 1 else maps
    ny, nx = -(-h0 // rh), -(-w0 // rw)
    out = np.full((trace.faces, ny, nx), NOT_REQUESTED, np.uint8)
    small = [k for k, (w, h) in enumerate(sizes) if w < w0 / rw or h < h0 / rh]
    for k in range(len(sizes) - 1, -1, -1):  # coarse to fine: a finer level overwrites
        if not used[k].any():
            continue
        w, h = sizes[k]
        # Σ over a region's overlapping texels from a summed-area table of the level's read map.
        table = np.zeros((trace.faces, h + 1, w + 1), np.int64)
        table[:, 1:, 1:] = used[k].cumsum(1).cumsum(2)
        (xa, xb), (ya, yb) = _texel_spans(w0, w, rw), _texel_spans(h0, h, rh)
        count = (table[:, yb][:, :, xb] - table[:, ya][:, :, xb] - table[:, yb][:, :, xa] + table[:, ya][:, :, xa])
        out[count > 0] = small[0] if small_tail == "lowest" and k in small else k
    return out[0] if trace.faces == 1 else out
