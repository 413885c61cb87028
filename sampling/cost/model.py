"""The texture-cache model: cache geometry, memory layout, texel format, and the address map they give.

See docs/cost.md for the model, its assumptions and what it leaves out.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sampling import _validate

LAYOUTS = ("linear", "tiled", "morton")
# Bytes per addressable unit and the unit's side in texels: block formats address 4x4 blocks;
# rgba64f is what a summed-area table's entries take (the SAT filter's own allocation).
TEXEL_FORMATS = {"rgba64f": (32, 1), "rgba32f": (16, 1), "rgba16f": (8, 1), "rgba8": (4, 1), "bc1": (8, 4),
                 "bc7": (16, 4)}  # fmt: skip


def _power_of_two(value: int) -> bool:
    return value & (value - 1) == 0


@dataclass(frozen=True)
class CacheModel:
    """An LRU set-associative texture cache over one memory layout and texel format.

    Args:
        size_bytes: cache capacity; None: unbounded (only compulsory misses: one per distinct line).
        line_bytes: bytes per line (a power of two, at least one unit: a texel, or a 4x4 block).
        ways: lines per set (``size_bytes / line_bytes`` for a fully associative cache); None, and
            only None, for an unbounded cache.
        layout: ``"linear"`` (each level row-major), ``"tiled"`` (a line holds a rectangle of units:
            8x4 rgba8 texels in a 128-byte line), or ``"morton"`` (Z-order within each level).
        texel_format: ``"rgba64f"`` 32, ``"rgba32f"`` 16, ``"rgba16f"`` 8, ``"rgba8"`` 4 bytes per texel, ``"bc1"``
            8 and ``"bc7"`` 16 bytes per 4x4 block.

    The defaults are Hakura & Gupta's (1997) 32 KB, 2-way, 128-byte-line cache on a tiled layout.
    """

    size_bytes: int | None = 32768
    line_bytes: int = 128
    ways: int | None = 2
    layout: str = "tiled"
    texel_format: str = "rgba8"

    def __post_init__(self) -> None:
        unbounded = self.size_bytes is None
        if unbounded and self.ways == 2:  # the default ways, which an unbounded cache has no use for
            object.__setattr__(self, "ways", None)
        if unbounded != (self.ways is None):
            raise ValueError(f"ways: expected None exactly when size_bytes is None (unbounded), got {self.ways!r} "
                             f"with size_bytes={self.size_bytes!r}")  # fmt: skip
        # Plain ints whatever integer type came in (NumPy's lack int's methods, e.g. bit_length).
        for name in ("line_bytes",) if unbounded else ("size_bytes", "line_bytes", "ways"):
            object.__setattr__(self, name, _validate.positive_int(getattr(self, name), name))
        _validate.choice(self.layout, "layout", LAYOUTS)
        _validate.choice(self.texel_format, "texel_format", tuple(TEXEL_FORMATS))
        if not _power_of_two(self.line_bytes) or self.line_bytes < self.unit_bytes:
            raise ValueError(f"line_bytes: expected a power of two >= {self.unit_bytes} (one {self.texel_format} "
                             f"{'block' if self.unit_texels > 1 else 'texel'}), got {self.line_bytes}")  # fmt: skip
        if not unbounded and self.size_bytes % (self.line_bytes * self.ways):
            raise ValueError(f"size_bytes: {self.size_bytes} is not a whole number of sets of "
                             f"{self.ways} x {self.line_bytes}-byte lines")  # fmt: skip

    @property
    def unit_bytes(self) -> int:
        """Bytes of one addressable unit (a texel, or a 4x4 block)."""
        return TEXEL_FORMATS[self.texel_format][0]

    @property
    def unit_texels(self) -> int:
        """Side of a unit in texels (4 for the block formats, else 1)."""
        return TEXEL_FORMATS[self.texel_format][1]

    @property
    def unbounded(self) -> bool:
        """True for a cache without capacity limit (``size_bytes=None``)."""
        return self.size_bytes is None

    @property
    def sets(self) -> int | None:
        """Number of sets (None for an unbounded cache)."""
        return None if self.unbounded else self.size_bytes // (self.line_bytes * self.ways)

    @property
    def tile_shape(self) -> tuple[int, int]:
        """(width, height) in units of the rectangle one line holds under the tiled layout.

        As squarish as a power of two allows, the wider side along x: 8x4 texels for 32 texels a line.
        """
        per_line = self.line_bytes // self.unit_bytes
        bits = per_line.bit_length() - 1
        return 1 << ((bits + 1) // 2), 1 << (bits // 2)

    @classmethod
    def parse(cls, spec: str) -> CacheModel:
        """A model from ``"SIZE,LINE,WAYS,LAYOUT,FORMAT"`` (trailing fields may be left out: the defaults).

        SIZE and LINE take a ``K`` suffix (``32K,128,2,tiled,bc1``); SIZE ``unbounded`` is a cache
        without capacity limit, its WAYS left empty or ``-`` (``unbounded,128,-,tiled``).
        """
        if not isinstance(spec, str):
            raise TypeError(f"spec: expected 'SIZE,LINE,WAYS,LAYOUT,FORMAT', got {type(spec).__name__}")
        fields = [f.strip() for f in spec.split(",")]
        if not 1 <= len(fields) <= 5 or "" in fields:
            raise ValueError(f"spec: expected 'SIZE,LINE,WAYS,LAYOUT,FORMAT' (e.g. '32K,128,2,tiled,rgba8'), "
                             f"got {spec!r}")  # fmt: skip
        unbounded = fields[0].lower() == "unbounded"
        if unbounded and len(fields) > 2 and fields[2] != "-":
            raise ValueError(f"spec: an unbounded cache has no ways: give '-', got {fields[2]!r}")
        values: dict = {"size_bytes": None, "ways": None} if unbounded else {}
        for name, text in zip(("size_bytes", "line_bytes", "ways"), fields[:3], strict=False):
            if name in values:
                continue
            scale = 1024 if text[-1] in "kK" and name != "ways" else 1
            digits = text[:-1] if scale > 1 else text
            if not (digits.isascii() and digits.isdigit()):  # str.isdigit() also takes other scripts' digits
                raise ValueError(f"spec: {name} must be a whole number{' (K suffix allowed)' * (name != 'ways')}, "
                                 f"got {text!r}")  # fmt: skip
            values[name] = int(digits) * scale
        values.update(zip(("layout", "texel_format"), fields[3:], strict=False))
        return cls(**values)

    def as_dict(self) -> dict:
        """The model's parameters (for results.json)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class AddressTables:
    """Per-level tables of one texture under one model (what kernels.cache.AddressMap holds).

    Attributes:
        lv: (L, 4) int32: (w, h, units_w, tiles_w under TILED or the Morton m).
        base: (faces · L,) int64: each (face, level)'s first line.
        texel_base: (faces · L,) int64: each (face, level)'s first texel id.
        total_lines: lines of the whole texture.
        total_texels: texels of the whole texture.
    """

    lv: np.ndarray
    base: np.ndarray
    texel_base: np.ndarray
    total_lines: int
    total_texels: int


def _ceil_div(a: int, b: int) -> int:
    return -(-a // b)


def level_lines(model: CacheModel, w: int, h: int) -> tuple[tuple[int, int, int, int], int]:
    """One level's ``(w, h, units_w, param)`` row and the lines it occupies under ``model``."""
    uw, uh = _ceil_div(w, model.unit_texels), _ceil_div(h, model.unit_texels)
    if model.layout == "linear":
        return (w, h, uw, 0), _ceil_div(uw * uh * model.unit_bytes, model.line_bytes)
    if model.layout == "tiled":
        tw, th = model.tile_shape
        tiles_w = _ceil_div(uw, tw)
        return (w, h, uw, tiles_w), tiles_w * _ceil_div(uh, th)
    pw, ph = (1 << (n - 1).bit_length() for n in (uw, uh))  # padded to powers of two
    m = min(pw, ph).bit_length() - 1
    return (w, h, uw, m), _ceil_div(pw * ph * model.unit_bytes, model.line_bytes)


def address_tables(model: CacheModel, level_sizes: tuple[tuple[int, int], ...], faces: int) -> AddressTables:
    """Lay out ``faces`` mip chains of ``level_sizes`` one after another, each level line-aligned."""
    rows, lines = zip(*(level_lines(model, w, h) for w, h in level_sizes), strict=True)
    texels = [w * h for w, h in level_sizes]
    per_face = np.concatenate([[0], np.cumsum(lines)])
    texel_per_face = np.concatenate([[0], np.cumsum(texels)])
    base = np.concatenate([f * per_face[-1] + per_face[:-1] for f in range(faces)]).astype(np.int64)
    texel_base = np.concatenate([f * texel_per_face[-1] + texel_per_face[:-1] for f in range(faces)])
    return AddressTables(
        lv=np.asarray(rows, dtype=np.int32),
        base=base,
        texel_base=texel_base.astype(np.int64),
        total_lines=int(faces * per_face[-1]),
        total_texels=int(faces * texel_per_face[-1]),
    )


def priced_model(model: CacheModel, entry_bytes: int) -> CacheModel:
    """The model a trace's rows are priced under (``entry_bytes``: ``TexelTrace.sat_entry_bytes``).

    ``model`` itself for texels; for a summed-area table's entries the same cache and layout over
    entries of that size. The table is its own allocation in its own format whatever the texture's, so its entries are
    never block-compressed.
    """
    if not entry_bytes:
        return model
    fmt = next((name for name, (size, side) in TEXEL_FORMATS.items() if size == entry_bytes and side == 1), None)
    if fmt is None:
        raise ValueError(f"sat_entry_bytes: no texel format of {entry_bytes} bytes (formats: {TEXEL_FORMATS})")
    return dataclasses.replace(model, texel_format=fmt)
