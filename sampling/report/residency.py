"""The report's residency figures: each configuration's resident tiles, and the error-vs-budget study.

Per configuration, the tiles the frame's texel traces touch (:func:`sampling.residency.tiles`'
rule, zero-weight reads excluded) over every texture and cube map it reads, priced in the format the
memory traffic is priced in (a block format where the texture is stored in one, else the cache
model's texel format), against the full tiled chains of those textures (docs/residency.md).
"""

from __future__ import annotations

from sampling.residency.layout import TILE_SHAPES, ChainLayout
from sampling.residency.tiles import TileSet, keys_to_tiles, touched_tile_keys

RESIDENCY_FIELDS = ("resident_mb", "resident_share")


def frame_residency(traces, texel_format: str, device: str | None = "cpu") -> dict:
    """``resident_mb`` (MiB of touched tiles), ``resident_share`` (of the full chains) and the byte counts.

    Args:
        traces: a :class:`~sampling.report.cost.FrameTraces` (one merged trace per texture read).
        texel_format: the format uncompressed textures are priced in (rgba32f where it has no tile shape).
        device: the Warp device of the marking pass.
    """
    resident = full = 0
    for trace, fmt in zip(traces.traces, traces.formats, strict=True):
        fmt = "sat" if trace.sat_entry_bytes else fmt or (texel_format if texel_format in TILE_SHAPES else "rgba32f")
        layout = ChainLayout.of(trace.level_sizes, trace.faces, fmt)
        keys = touched_tile_keys(trace, layout, device=device)
        resident += TileSet(keys_to_tiles(layout, keys), layout).resident_bytes
        full += layout.full_chain_bytes
    if not traces.traces:
        return {"resident_mb": None, "resident_share": None, "resident_bytes": 0, "full_chain_bytes": 0}
    return {"resident_mb": resident / 2**20, "resident_share": resident / full, "resident_bytes": resident,
            "full_chain_bytes": full}  # fmt: skip
