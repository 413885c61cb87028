"""The tiled layout of a texture's mip chain: 64 KB standard tiles per level and the packed mip tail.

D3D11.2 tiled resources (and D3D12 reserved resources, Vulkan's standard sparse block shapes) tile
every 2D level with 64 KB tiles whose texel shape depends only on the texel size or block format;
the levels too small to fill one tile in either dimension are packed together into the *packed mip
tail*, which is mapped as one unit. A cube map is a 6-slice array: every face has its own tiles and
its own packed tail.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sampling import _validate
from sampling.cost.trace import TexelTrace

TILE_BYTES = 65536
"""Bytes of one standard tile (D3D11.2 tiled resources, D3D12 reserved resources)."""

TILE_SHAPES = {"rgba32f": (64, 64), "rgba16f": (128, 64), "rgba8": (128, 128), "bc1": (512, 256),
               "bc7": (256, 256), "sat": (64, 32)}  # fmt: skip
"""Texels (width, height) of one 64 KB standard tile per texel format: D3D11.2's standard shapes for
128-bit (rgba32f), 64-bit (rgba16f), 32-bit (rgba8) texels and the 8-byte (BC1) and 16-byte (BC7)
4x4 block formats. ``"sat"``: a summed-area table's 32-byte entries (RGBA float64), which no standard
shape covers, in the same halving pattern (64 x 32 entries = 64 KB)."""

UNIT_BYTES = {"rgba32f": (16, 1), "rgba16f": (8, 1), "rgba8": (4, 1), "bc1": (8, 4), "bc7": (16, 4),
              "sat": (32, 1)}  # fmt: skip
"""(bytes, texels per side) of one addressable unit: a texel, or a 4x4 block."""

FORMATS = tuple(f for f in TILE_SHAPES if f != "sat")


@dataclass(frozen=True)
class ChainLayout:
    """How one texture's mip chain (per face) falls into 64 KB tiles.

    Attributes:
        level_sizes: (w, h) of every level.
        faces: 1 (2D) or 6 (cube map).
        texel_format: a key of :data:`TILE_SHAPES`.
        tile_shape: (tw, th) texels of one tile.
        packed_first: the first level of the packed mip tail (``len(level_sizes)`` when no level is
            packed): the first level narrower than a tile or shorter than one.
        tail_tiles: 64 KB tiles the packed tail takes per face (0 without a tail).
    """

    level_sizes: tuple[tuple[int, int], ...]
    faces: int
    texel_format: str
    tile_shape: tuple[int, int]
    packed_first: int
    tail_tiles: int

    @classmethod
    def of(cls, level_sizes, faces: int, texel_format: str) -> ChainLayout:
        """The layout of a chain of ``level_sizes`` with ``faces`` faces stored as ``texel_format``."""
        _validate.choice(texel_format, "texel_format", tuple(TILE_SHAPES))
        tw, th = TILE_SHAPES[texel_format]
        sizes = tuple((int(w), int(h)) for w, h in level_sizes)
        packed = next((k for k, (w, h) in enumerate(sizes) if w < tw or h < th), len(sizes))
        tail_bytes = sum(level_bytes(w, h, texel_format) for w, h in sizes[packed:])
        return cls(sizes, faces, texel_format, (tw, th), packed, math.ceil(tail_bytes / TILE_BYTES))

    def tile_grid(self, level: int) -> tuple[int, int]:
        """(tiles across, tiles down) of a standard ``level`` (a partial tile at an edge is a whole tile)."""
        w, h = self.level_sizes[level]
        return -(-w // self.tile_shape[0]), -(-h // self.tile_shape[1])

    def level_tiles(self, level: int) -> int:
        """Tiles of one face's standard ``level``."""
        nx, ny = self.tile_grid(level)
        return nx * ny

    @property
    def full_chain_bytes(self) -> int:
        """Bytes of every tile of every level of every face, packed tails included."""
        standard = sum(self.level_tiles(k) for k in range(self.packed_first))
        return self.faces * (standard + self.tail_tiles) * TILE_BYTES

    @property
    def tail_bytes(self) -> int:
        """Bytes of one face's packed tail."""
        return self.tail_tiles * TILE_BYTES


def level_bytes(w: int, h: int, texel_format: str) -> int:
    """Bytes of one ``w`` x ``h`` level stored as ``texel_format`` (whole 4x4 blocks for the block formats)."""
    unit, side = UNIT_BYTES[texel_format]
    return -(-w // side) * -(-h // side) * unit


def trace_layout(trace: TexelTrace, texture, texel_format: str | None = None) -> ChainLayout:
    """The layout of the texture ``trace`` reads, after checking the trace is one of ``texture``.

    ``texel_format`` None: the texture's own (rgba32f for cube maps); a SAT trace is laid out as its
    table. Raises ValueError naming ``trace`` when its level sizes or faces are not ``texture``'s.
    """
    if not isinstance(trace, TexelTrace):
        raise TypeError(f"trace: expected a sampling.TexelTrace, got {type(trace).__name__}")
    sizes, faces, own_format = texture_chain(texture)
    if trace.sat_entry_bytes:
        # A SAT's table is W + 1 (or 2W + 1 mirrored) entries wide: one level of 32-byte entries.
        (tw, th), (w, h) = trace.level_sizes[0], sizes[0]
        if faces != 1 or len(trace.level_sizes) != 1 or tw not in (w + 1, 2 * w + 1) or th not in (h + 1, 2 * h + 1):
            raise ValueError(f"trace: a summed-area-table trace of a {tw - 1}x{th - 1} table, not of {texture!r}")
        return ChainLayout.of(trace.level_sizes, 1, "sat")
    if trace.faces != faces or tuple(trace.level_sizes) != tuple(sizes):
        raise ValueError(f"trace: it reads a {trace.level_sizes[0][0]}x{trace.level_sizes[0][1]} "
                         f"{'cube map' if trace.faces == 6 else 'texture'} of {len(trace.level_sizes)} levels, "
                         f"not {texture!r}")  # fmt: skip
    fmt = own_format if texel_format is None else _validate.choice(texel_format, "texel_format", FORMATS)
    return ChainLayout.of(sizes, faces, fmt)


def texture_chain(texture) -> tuple[tuple[tuple[int, int], ...], int, str]:
    """(level sizes, faces, texel format) of a ``Texture`` or cube map."""
    from sampling.environment.cube_faces import CubeFaces
    from sampling.mipmap import level_sizes
    from sampling.texture import Texture

    if isinstance(texture, Texture):
        return tuple(level_sizes(texture.width, texture.height)), 1, texture.texel_format
    if isinstance(texture, CubeFaces):
        return tuple(texture.chains()[0].sizes), 6, "rgba32f"
    raise TypeError(f"texture: expected a sampling.Texture or a cube map, got {type(texture).__name__}")
