"""Budget: what stays resident of a texture's tiled chain under a byte budget, by a documented policy.

``"demand"`` (default) follows the feedback, as sampler-feedback streaming does: the packed tail
first (it is mapped as one unit and is the level every lookup can fall back to), then the demanded
tiles coarse level before fine level, and within a level by demand (the filter weight the frame's
reads put on the tile, its finer reads included). The demanded tiles are the tiles the frame reads
and every coarser tile above them: MinMip residency is nested ("mip levels 1, 2, 3, … are all
resident"), so a sample clamped away from a missing tile finds the next level under it.
``"levels"`` streams whole mip levels, coarsest first, as a mip-streaming engine without tiles does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling.residency.layout import TILE_BYTES, ChainLayout
from sampling.residency.tiles import all_tiles, keys_to_tiles, level_bases, tile_keys

POLICIES = ("demand", "levels")
INT64_MAX = 2**63 - 1


@dataclass(frozen=True)
class Budget:
    """A texture-memory budget for one texture's tiled chain.

    Attributes:
        bytes: bytes of tiles that may be resident, 1 .. 2^63 − 1 (at least the packed tail's).
        policy: ``"demand"`` (default: packed tail, then demanded tiles coarse to fine, by demand
            within a level) or ``"levels"`` (packed tail, then whole levels coarse to fine).
    """

    bytes: int
    policy: str = "demand"

    def __post_init__(self) -> None:
        b = self.bytes
        if isinstance(b, bool) or not isinstance(b, (int, np.integer)):
            raise ValueError(f"bytes: expected an integer number of bytes, got {b!r}")
        if not 0 < b <= INT64_MAX:
            raise ValueError(f"bytes: expected 1 .. 2^63 − 1 bytes, got {b}")
        object.__setattr__(self, "bytes", int(b))
        _validate.choice(self.policy, "policy", POLICIES)


def demand(layout: ChainLayout, keys: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """float64 (total keys,) the demand of every tile: Σ |weight| of the reads in it and in the tiles under it.

    ``keys``: the tile key of every read (:func:`~sampling.residency.tiles.touched_keys`); a tile
    with any read has demand > 0 even when its weights are all zero.
    """
    total = layout.faces * (int(level_bases(layout)[0][-1]) + 1)
    own = np.bincount(keys, np.abs(weight).astype(np.float64) + 1e-30, minlength=total)
    rows = keys_to_tiles(layout, np.arange(total))
    out = own.copy()
    tw, th = layout.tile_shape
    # Fine to coarse: a tile passes its demand to the tiles of the next level holding its texels.
    for k in range(layout.packed_first):
        on = np.flatnonzero((rows[:, -3] == k) & (out > 0))
        if on.size == 0:
            continue
        (w, h), (w1, h1) = layout.level_sizes[k], layout.level_sizes[k + 1]
        tx, ty = rows[on, -2].astype(np.int64), rows[on, -1].astype(np.int64)
        corners = [((tx * tw) * w1 // w, (ty * th) * h1 // h),
                   ((np.minimum((tx + 1) * tw, w) - 1) * w1 // w, (np.minimum((ty + 1) * th, h) - 1) * h1 // h)]
        parents = []
        for cx, cy in ((corners[0][0], corners[0][1]), (corners[1][0], corners[0][1]),
                       (corners[0][0], corners[1][1]), (corners[1][0], corners[1][1])):  # fmt: skip
            parent = np.stack([rows[on, 0], np.full(on.size, k + 1), cx, cy], 1) if layout.faces == 6 else \
                np.stack([np.full(on.size, k + 1), cx, cy], 1)
            parents.append(_texel_rows_to_keys(layout, parent))
        parents = np.stack(parents, 1)
        # a tile over two parents (odd sizes) gives its demand to each of them once
        first = np.ones_like(parents, bool)
        for j in range(1, 4):
            first[:, j] = (parents[:, :j] != parents[:, j : j + 1]).all(1)
        np.add.at(out, parents[first], np.repeat(out[on][:, None], 4, 1)[first])
    return out


def _texel_rows_to_keys(layout: ChainLayout, rows: np.ndarray) -> np.ndarray:
    """Keys of the tiles holding the texels of ``rows`` ((face,) level, x, y)."""
    tiles = rows.copy()
    std = tiles[:, -3] < layout.packed_first
    tiles[std, -2] //= layout.tile_shape[0]
    tiles[std, -1] //= layout.tile_shape[1]
    tiles[~std, -2:] = -1
    tiles[~std, -3] = layout.packed_first
    return tile_keys(layout, tiles)


def check_fits(budget: Budget, layout: ChainLayout) -> None:
    """Raise ValueError naming ``residency`` when ``budget`` is below the packed tails' bytes, which stay resident."""
    tail_bytes = layout.faces * layout.tail_bytes
    if budget.bytes < tail_bytes:
        raise ValueError(f"residency: a budget of {budget.bytes} bytes is below the packed mip tail's {tail_bytes} "
                         "bytes, which stays resident")  # fmt: skip


def choose(budget: Budget, layout: ChainLayout, tile_demand: np.ndarray) -> np.ndarray:
    """Bool (total keys,): the tiles resident under ``budget`` for ``tile_demand`` (from :func:`demand`).

    Raises:
        ValueError: naming ``residency`` when the budget is below the packed tails' bytes.
    """
    check_fits(budget, layout)
    rows = all_tiles(layout)
    tail = rows[:, -1] < 0
    tail_bytes = layout.faces * layout.tail_bytes
    resident = tail.copy()
    spare = (budget.bytes - tail_bytes) // TILE_BYTES
    level = rows[:, -3]
    if budget.policy == "levels":
        for k in range(layout.packed_first - 1, -1, -1):
            on = level == k
            if on.sum() > spare:
                break
            resident |= on
            spare -= int(on.sum())
        return resident
    candidates = np.flatnonzero(~tail & (tile_demand > 0))
    order = np.lexsort((candidates, -tile_demand[candidates], -level[candidates]))
    resident[candidates[order[:spare]]] = True
    return resident
