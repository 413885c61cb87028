"""footprint(): GL_NV_shader_texture_footprint's query, per sample, from the lookup's texel trace.

The query returns, for one level of a lookup (the *fine* one, or with ``coarse`` the second level a
mipmap-linear filter blends), the texel groups of ``granularity`` texels holding any texel the lookup
reads there, as an 8x8 neighbourhood of groups: ``anchor`` (the 8x8 set of groups), ``offset`` (how
many groups of the neighbourhood belong to the previous set), a 64-bit ``mask`` (bit ``8 y + x``) and
the ``lod``; ``single_level`` is true when every read lies in one level. A footprint wider than 8
groups takes the next larger granularity of the extension's table, as the extension does for
anisotropic filtering, and reports it (``granularity`` code; 0 when the requested one served).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling.cost.texel_trace import texel_trace
from sampling.residency.feedback import read_rows
from sampling.sampler import Sampler, Wrap
from sampling.texture import Texture

GRANULARITIES = {1: (2, 2), 2: (4, 2), 3: (4, 4), 4: (8, 4), 5: (8, 8), 6: (16, 8), 7: (16, 16), 11: (64, 64),
                 12: (128, 64), 13: (128, 128), 14: (256, 128), 15: (256, 256)}  # fmt: skip
"""The extension's Table X.1 for TEXTURE_2D: granularity value -> texel group (width, height)."""


@dataclass(frozen=True)
class TextureFootprint:
    """``gl_TextureFootprint2DNV`` per sample, and the query's boolean result.

    Attributes:
        anchor: int32 (S..., 2): the 8x8 set of texel groups the neighbourhood is anchored at.
        offset: int32 (S..., 2): groups of the neighbourhood that belong to the previous set (0..7).
        mask: uint64 (S...): bit ``8 y + x`` set when neighbourhood group (x, y) holds a texel read.
        lod: int32 (S...): the level of the footprint.
        granularity: int32 (S...): the table value of the group size used where it was enlarged, 0
            where the requested one served.
        single_level: bool (S...): every texel the lookup reads lies in one level.
        group_size: int32 (S..., 2): the texel group (width, height) used (the requested one or larger).
        covered: int64 (S...): texels of the level inside the mask's groups.
        weighted: int64 (S...): texels of that level the lookup reads with nonzero weight.
    """

    anchor: np.ndarray
    offset: np.ndarray
    mask: np.ndarray
    lod: np.ndarray
    granularity: np.ndarray
    single_level: np.ndarray
    group_size: np.ndarray
    covered: np.ndarray
    weighted: np.ndarray


def check_granularity(granularity: object) -> int:
    """The table value of ``granularity`` ((gx, gy) texels, one of the extension's 2D group sizes)."""
    codes = {size: code for code, size in GRANULARITIES.items()}
    key = tuple(granularity) if isinstance(granularity, (tuple, list)) else None
    if key is None or key not in codes or any(isinstance(g, bool) for g in key):
        raise ValueError(f"granularity: expected one of the extension's 2D texel groups "
                         f"{sorted(codes)}, got {granularity!r}")  # fmt: skip
    return codes[key]


def footprint(texture: Texture, sampler: Sampler, uv: np.ndarray, duv_dx: np.ndarray | None = None,
              duv_dy: np.ndarray | None = None, *, granularity: tuple[int, int] = (2, 2), coarse: bool = False,
              lod: float | np.ndarray | None = None, device: str | None = "cpu") -> TextureFootprint:  # fmt: skip
    """``textureFootprint[Grad]NV`` of ``sample(texture, sampler, uv, duv_dx, duv_dy)``, per sample.

    Args:
        texture: the 2D ``Texture``.
        sampler: its ``Sampler``; the extension defines footprints under CLAMP_TO_EDGE only.
        uv: (S..., 2) texture coordinates.
        duv_dx: (S..., 2) ∂uv/∂x (textureFootprintGradNV), or None.
        duv_dy: (S..., 2) ∂uv/∂y, or None.
        granularity: (gx, gy) texels of a texel group: a 2D entry of the extension's Table X.1.
        coarse: False: the fine level's footprint; True: the coarse level's (empty where the
            lookup reads one level).
        lod: an explicit λ (textureFootprintLodNV) instead of derivatives.
        device: the Warp device of the lookup's trace.

    Returns:
        A :class:`TextureFootprint` of shape S.
    """
    code = check_granularity(granularity)
    coarse = _validate.flag(coarse, "coarse")
    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    if sampler.wrap_u != Wrap.CLAMP_TO_EDGE or sampler.wrap_v != Wrap.CLAMP_TO_EDGE:
        raise ValueError("sampler: GL_NV_shader_texture_footprint defines footprints under CLAMP_TO_EDGE only "
                         f"(wrap_u={sampler.wrap_u.name}, wrap_v={sampler.wrap_v.name})")  # fmt: skip
    if sampler.min_filter.name == "SAT":
        raise ValueError("sampler: a SAT lookup reads its table, not a texture level")
    shape = np.shape(uv)[:-1]
    trace = texel_trace(texture, sampler, uv, duv_dx, duv_dy, lod=lod, device=device)
    return _from_trace(trace, code, coarse, shape)


def _from_trace(trace, code: int, coarse: bool, shape) -> TextureFootprint:
    keep = read_rows(trace, zero_weight=True)
    sample, level = trace.sample[keep], trace.level[keep].astype(np.int64)
    x, y, weight = trace.x[keep].astype(np.int64), trace.y[keep].astype(np.int64), trace.weight[keep]
    n = trace.num_samples
    fine = np.full(n, np.iinfo(np.int64).max)
    np.minimum.at(fine, sample, level)
    last = np.full(n, -1, np.int64)
    np.maximum.at(last, sample, level)
    fine = np.where(last < 0, 0, fine)
    query = fine + 1 if coarse else fine
    on = level == query[sample]
    s, qx, qy = sample[on], x[on], y[on]
    codes = np.full(n, code, np.int64)
    larger = [c for c in GRANULARITIES if c > code and all(
        a >= b for a, b in zip(GRANULARITIES[c], GRANULARITIES[code], strict=True))]  # fmt: skip
    for nxt in larger:  # enlarge the groups of the samples whose footprint is wider than 8 of them
        gx, gy = _group_sizes(codes)
        lo_x, hi_x, lo_y, hi_y = _bounds(n, s, qx // gx[s], qy // gy[s])
        wide = (hi_x - lo_x >= 8) | (hi_y - lo_y >= 8)
        if not wide.any():
            break
        codes[wide] = nxt
    gx, gy = _group_sizes(codes)
    groups_x, groups_y = qx // gx[s], qy // gy[s]
    lo_x, hi_x, lo_y, hi_y = _bounds(n, s, groups_x, groups_y)
    anchor_x, offset_x = _anchor(lo_x, hi_x)
    anchor_y, offset_y = _anchor(lo_y, hi_y)
    bit = ((groups_y - 8 * anchor_y[s]) % 8) * 8 + (groups_x - 8 * anchor_x[s]) % 8
    mask = np.zeros(n, np.uint64)
    np.bitwise_or.at(mask, s, np.left_shift(np.uint64(1), bit.astype(np.uint64)))
    empty = ~np.isin(np.arange(n), s)
    sizes = np.asarray(trace.level_sizes, np.int64)[np.minimum(query, len(trace.level_sizes) - 1)]
    covered = _covered_texels(mask, anchor_x, anchor_y, offset_x, offset_y, gx, gy, sizes)
    weighted = _distinct_weighted(n, sample, level, x, y, weight, query)
    for arr in (anchor_x, anchor_y, offset_x, offset_y):
        arr[empty] = 0
    return TextureFootprint(
        anchor=np.stack([anchor_x, anchor_y], -1).astype(np.int32).reshape(*shape, 2),
        offset=np.stack([offset_x, offset_y], -1).astype(np.int32).reshape(*shape, 2),
        mask=mask.reshape(shape), lod=query.astype(np.int32).reshape(shape),
        granularity=np.where(codes == code, 0, codes).astype(np.int32).reshape(shape),
        single_level=(last == fine).reshape(shape),
        group_size=np.stack([gx, gy], -1).astype(np.int32).reshape(*shape, 2),
        covered=covered.reshape(shape), weighted=weighted.reshape(shape))  # fmt: skip


def _group_sizes(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    table = np.zeros((16, 2), np.int64)
    for c, size in GRANULARITIES.items():
        table[c] = size
    return table[codes, 0], table[codes, 1]


def _bounds(n: int, s: np.ndarray, gx: np.ndarray, gy: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per sample, the smallest and largest group column and row of its reads (0 for none)."""
    big = np.iinfo(np.int64).max
    lo_x, lo_y = np.full(n, big), np.full(n, big)
    hi_x, hi_y = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    np.minimum.at(lo_x, s, gx)
    np.minimum.at(lo_y, s, gy)
    np.maximum.at(hi_x, s, gx)
    np.maximum.at(hi_y, s, gy)
    none = hi_x < 0
    for arr in (lo_x, lo_y, hi_x, hi_y):
        arr[none] = 0
    return lo_x, hi_x, lo_y, hi_y


def _anchor(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Anchor and offset of a run of groups lo..hi (at most 8): offset 0 when it lies in one 8-group set."""
    one_set = lo // 8 == hi // 8
    anchor = np.where(one_set, lo // 8, hi // 8)
    return anchor, np.where(one_set, 0, 8 * anchor - lo)


def _covered_texels(mask, ax, ay, ox, oy, gx, gy, sizes) -> np.ndarray:
    """Texels of the level inside the set bits' groups (groups clipped to the level)."""
    out = np.zeros(mask.shape, np.int64)
    for bit in range(64):
        on = (mask >> np.uint64(bit)) & np.uint64(1) == 1
        if not on.any():
            continue
        bx, by = bit % 8, bit // 8
        group_x = 8 * ax + bx - np.where(bx + ox >= 8, 8, 0)
        group_y = 8 * ay + by - np.where(by + oy >= 8, 8, 0)
        wx = np.clip(np.minimum((group_x + 1) * gx, sizes[:, 0]) - group_x * gx, 0, None)
        wy = np.clip(np.minimum((group_y + 1) * gy, sizes[:, 1]) - group_y * gy, 0, None)
        out += np.where(on, wx * wy, 0)
    return out


def _distinct_weighted(n, sample, level, x, y, weight, query) -> np.ndarray:
    """Distinct texels of the query level each sample reads with nonzero weight."""
    on = (level == query[sample]) & (weight != 0)
    key = np.unique(np.stack([sample[on], x[on], y[on]], 1), axis=0)
    return np.bincount(key[:, 0], minlength=n).astype(np.int64) if len(key) else np.zeros(n, np.int64)
