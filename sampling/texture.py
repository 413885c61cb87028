"""2D textures: level-0 texels in linear light, their colour space, and their mip chain.

``data[j, i]`` is the texel centred at u = (i + 0.5) / W, v = (j + 0.5) / H: row j = 0 is v's low end,
the layout glTexImage2D gives a row-major array (see docs/conventions.md).
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence

import numpy as np

from sampling import _validate, blockcomp
from sampling.mipmap import MIP_FILTERS, MipChain, level_sizes

COLOR_SPACES = ("linear", "srgb")
_NORMALIZED = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}
_FLOATS = (np.dtype(np.float16), np.dtype(np.float32), np.dtype(np.float64))


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """The sRGB EOTF (IEC 61966-2-1), as GL's SRGB8 formats decode: float64 in, float64 out."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """The inverse of :func:`srgb_to_linear`, clamping to [0, 1] first (float32 stays float32, else float64)."""
    c = np.asarray(c)
    c = np.clip(c.astype(np.float32 if c.dtype == np.float32 else np.float64, copy=False), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


def resolve_color_space(data: np.ndarray, color_space: str | None) -> str:
    """``color_space`` checked, or for None the default of ``data``'s dtype: sRGB for uint8, else linear."""
    if color_space is None:
        color_space = "srgb" if data.dtype == np.uint8 else "linear"
    if color_space not in COLOR_SPACES:
        raise ValueError(f"color_space: expected one of {COLOR_SPACES}, got {color_space!r}")
    return color_space


def colour_channels(channels: int) -> int:
    """How many of ``channels`` an sRGB format encodes: all of 1 and 2, RGB of 3 and 4 (alpha stays linear)."""
    return channels if channels <= 2 else 3


def to_stored(values: np.ndarray, color_space: str) -> np.ndarray:
    """Linear texels (h, w, C) as the values an 8-bit format of ``color_space`` stores (float64, in [0, 1])."""
    values = np.clip(values.astype(np.float64), 0.0, 1.0)  # a Lanczos level may ring past [0, 1]
    if color_space == "srgb":
        colour = colour_channels(values.shape[2])
        values[..., :colour] = linear_to_srgb(values[..., :colour])
    return values


def block_codec(texel_format: str, color_space: str):
    """``codec(level) -> level``: linear texels (h, w, C) as a GPU sees them after ``texel_format``'s round trip."""

    def codec(level: np.ndarray) -> np.ndarray:
        out = blockcomp.round_trip(to_stored(level, color_space), texel_format)
        if color_space == "srgb":
            colour = colour_channels(out.shape[2])
            out[..., :colour] = srgb_to_linear(out[..., :colour])
        return out.astype(np.float32)

    return codec


def to_linear_float(data: object, name: str, color_space: str | None) -> np.ndarray:
    """Validate texel data and convert it to linear float32 (H, W, C).

    uint8/uint16 are normalised (÷255, ÷65535); floats are taken as they are. With ``"srgb"`` the
    colour channels (all of them for 1 and 2 channels, RGB for 3 and 4; alpha stays linear, as GL's
    SRGB8_ALPHA8) are decoded. ``color_space=None`` means sRGB for uint8 data, linear otherwise.
    """
    if not isinstance(data, np.ndarray):
        raise TypeError(f"{name}: expected a NumPy array, got {type(data).__name__}")
    if data.dtype not in _NORMALIZED and data.dtype not in _FLOATS:
        raise TypeError(f"{name}: dtype {data.dtype} not supported; use uint8, uint16, float16, float32 or float64")
    if data.ndim == 2:
        data = data[:, :, None]
    if data.ndim != 3 or not 1 <= data.shape[2] <= 4:
        raise ValueError(f"{name}: expected shape (H, W) or (H, W, C) with C in 1..4, got {data.shape}")
    if data.shape[0] == 0 or data.shape[1] == 0:
        raise ValueError(f"{name}: texture is empty (shape {data.shape})")
    color_space = resolve_color_space(data, color_space)
    if data.dtype in _NORMALIZED:
        values = data.astype(np.float64) / _NORMALIZED[data.dtype]
    else:
        values = data.astype(np.float64)
        # float32 is the storage: a finite float64 beyond its range (1e39) would become inf there
        if not (np.isfinite(values).all() and np.abs(values).max() <= np.finfo(np.float32).max):
            raise ValueError(f"{name}: contains non-finite texel values (NaN or inf, or beyond the float32 range)")
    if color_space == "srgb":
        colour = colour_channels(values.shape[2])
        values[..., :colour] = srgb_to_linear(values[..., :colour])
        if values.size and not np.abs(values).max() <= np.finfo(np.float32).max:  # float texels above ~1.2e16
            largest = float(np.abs(data[..., :colour]).max())
            raise ValueError(f"{name}: sRGB decoding of texel values up to {largest:g} exceeds the float32 range "
                             "(sRGB float values above about 1.2e16 decode beyond 3.4e38)")  # fmt: skip
    return np.ascontiguousarray(values, dtype=np.float32)


class Texture:
    """A 2D texture: level 0 in linear float32 and a lazily built mip chain.

    Args:
        data: array (H, W) or (H, W, C), C in 1..4; uint8, uint16, float16, float32 or float64.
        color_space: ``"srgb"`` or ``"linear"``: the encoding of ``data``; None picks sRGB for uint8
            and linear for the rest. sRGB data is decoded to linear before any filtering.
        mip_levels: explicit levels 1..n (each of GL size for its level, same channels as ``data``,
            same colour space); missing levels below the last one given are built from it.
        mip_filter: downsampling filter for built levels: ``"box"`` (default) or ``"lanczos"``.
        name: a label for reports.
        texel_format: ``"rgba32f"`` (default: the texels as given), or ``"bc1"`` / ``"bc7"``: every
            level, built from the uncompressed level above it, is encoded to the block format and
            decoded, and lookups filter the decoded texels (see :mod:`sampling.blockcomp`);
            ``data`` then must lie in [0, 1].
    """

    def __init__(
        self,
        data: np.ndarray,
        *,
        color_space: str | None = None,
        mip_levels: Sequence[np.ndarray] | None = None,
        mip_filter: str = "box",
        name: str = "",
        texel_format: str = "rgba32f",
    ):
        self.data = to_linear_float(data, "data", color_space)
        self.color_space = resolve_color_space(data, color_space)
        self.name = name
        if mip_filter not in MIP_FILTERS:
            raise ValueError(f"mip_filter: expected one of {MIP_FILTERS}, got {mip_filter!r}")
        self.mip_filter = mip_filter
        self._explicit = []
        if mip_levels is not None:
            if isinstance(mip_levels, (np.ndarray, str, bytes)) or not isinstance(mip_levels, Sequence):
                raise TypeError(f"mip_levels: expected a list of arrays (levels 1..n), got {type(mip_levels).__name__}")
            sizes = level_sizes(self.width, self.height)
            if len(mip_levels) > len(sizes) - 1:
                raise ValueError(f"mip_levels: {len(mip_levels)} levels given, the chain has {len(sizes) - 1}")
            for k, lv in enumerate(mip_levels, start=1):
                arr = to_linear_float(lv, f"mip_levels[{k - 1}]", color_space)
                w, h = sizes[k]
                if arr.shape != (h, w, self.channels):
                    raise ValueError(
                        f"mip_levels[{k - 1}]: level {k} must have shape {(h, w, self.channels)}, got {arr.shape}"
                    )
                self._explicit.append(arr)
        self._set_texel_format(texel_format)

    def _set_texel_format(self, texel_format: str) -> None:
        """Store the levels as ``texel_format`` (checked): its codec, and fresh chains (the explicit one built)."""
        if texel_format not in blockcomp.TEXTURE_FORMATS:
            raise ValueError(f"texel_format: expected one of {blockcomp.TEXTURE_FORMATS}, got {texel_format!r}")
        self.texel_format = texel_format
        self._codec = None if texel_format == "rgba32f" else block_codec(texel_format, self.color_space)
        if self._codec is not None:
            for level in (self.data, *self._explicit):
                blockcomp.check_storable(level, texel_format)
        self._chains: dict[str, MipChain] = {}
        if self._explicit:
            self._chains[self.mip_filter] = MipChain(self.data, self.mip_filter, self._explicit, codec=self._codec)

    @classmethod
    def from_file(cls, path: str | os.PathLike, *, color_space: str | None = None, **kwargs) -> Texture:
        """Load an image file through imageio (8-bit files default to sRGB, as images are stored).

        Raises:
            FileNotFoundError: naming the file when it does not exist.
            ValueError: naming the file when it is not a readable image or its pixels are not a
                usable texture (shape, channels, non-finite values).
            TypeError: naming the file when its pixel dtype is not supported.
        """
        import imageio.v3 as iio

        path = os.fspath(path)
        _validate.existing_file(path)
        try:
            data = np.asarray(iio.imread(path))
        except Exception as exc:  # imageio raises many types for unreadable files
            raise ValueError(f"path: cannot read {path} as an image: {exc}") from exc
        kwargs.setdefault("name", os.path.basename(path))
        try:
            return cls(data, color_space=color_space, **kwargs)
        except (TypeError, ValueError) as exc:  # e.g. 5 channels, an animation's frame axis, NaN texels
            raise type(exc)(f"path: {path} is not a usable texture: {exc}") from exc

    @property
    def width(self) -> int:
        """Level-0 width W in texels."""
        return self.data.shape[1]

    @property
    def height(self) -> int:
        """Level-0 height H in texels."""
        return self.data.shape[0]

    @property
    def channels(self) -> int:
        """Channels C (1..4)."""
        return self.data.shape[2]

    def mipmaps(self, filter: str | None = None) -> MipChain:
        """The mip chain built with ``filter`` (default: this texture's ``mip_filter``).

        Levels are built only when a lookup or :meth:`MipChain.level` needs them.
        """
        filter = self.mip_filter if filter is None else filter
        chain = self._chains.get(filter)
        if chain is None:
            chain = self._chains[filter] = MipChain(self.data, filter, codec=self._codec)
        return chain

    def with_texel_format(self, texel_format: str) -> Texture:
        """The same texture (data, colour space, explicit levels, name) stored as ``texel_format``."""
        out = copy.copy(self)
        out._set_texel_format(texel_format)
        return out

    @property
    def texels(self) -> np.ndarray:
        """Level 0 as lookups read it: ``data``, or its decoded texels for a block-compressed format."""
        return self.data if self._codec is None else self.mipmaps().level(0)

    def compression_error(self, level: int = 0) -> blockcomp.CompressionError:
        """How far the decoded texels of mip ``level`` are from the uncompressed ones (zero for rgba32f)."""
        chain = self.mipmaps()
        original, decoded = chain.source_level(level), chain.level(level)
        stored = (to_stored(original, self.color_space), to_stored(decoded, self.color_space))
        return blockcomp.CompressionError.between(original, decoded, *stored)

    def __repr__(self) -> str:
        fmt = "" if self.texel_format == "rgba32f" else f", texel_format={self.texel_format!r}"
        return f"Texture({self.width}x{self.height}x{self.channels}, name={self.name!r}{fmt})"
