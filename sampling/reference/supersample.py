"""``reference()``: a texture's level 0, or a procedural signal, integrated through an exact mapping."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable

import numpy as np

from sampling import _validate
from sampling.procedural import Procedural
from sampling.reference.integrator import Reference, filter_support, integrate
from sampling.reference.texels import WRAPS, bilinear_level0

UVFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _level0(source) -> np.ndarray:
    """Level 0 of a Texture (or an (H, W[, C]) array) as linear float64 (H, W, C)."""
    arr = np.asarray(getattr(source, "data", source), dtype=np.float64)  # Texture.data: linear level 0
    if arr.ndim == 2:
        arr = arr[..., None]
    if arr.ndim != 3 or arr.size == 0:
        raise ValueError(f"source: expected a Texture, a Procedural or an (H, W[, C]) array, got {arr.shape}")
    return arr


def _strata(uv_fn, shape, pixel_filter, texel_size, samples, samples_per_texel) -> np.ndarray:
    """Strata per axis (nx, ny) for each pixel from the exact image of its support's edges."""
    start, width = filter_support(pixel_filter)
    hgt, wid = shape
    ys, xs = np.meshgrid(np.arange(hgt, dtype=float), np.arange(wid, dtype=float), indexing="ij")
    x0, y0 = xs + start, ys + start
    x1, y1 = x0 + width, y0 + width
    scale = np.asarray(texel_size, float)

    def length(xa, ya, xb, yb):
        return np.linalg.norm((uv_fn(xb, yb) - uv_fn(xa, ya)) * scale, axis=-1)

    ext_x = np.maximum(length(x0, y0, x1, y0), length(x0, y1, x1, y1))
    ext_y = np.maximum(length(x0, y0, x0, y1), length(x1, y0, x1, y1))
    n = np.stack([ext_x, ext_y], axis=-1)
    n = np.where(np.isfinite(n), n, 0.0)
    return np.maximum(samples, np.ceil(samples_per_texel * n)).astype(np.int64)


def _integer(value: object, name: str, lowest: int, what: str = "") -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer{what}, got {value!r}")
    if value < lowest:
        raise ValueError(f"{name}: expected an integer >= {lowest}{what}, got {value}")
    return int(value)


def _positive_real(value: object, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a number > 0, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")
    return float(value)


def _pair(value: object, name: str) -> tuple:
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{name}: expected a pair, got {value!r}")
    return tuple(value)


def _check_reference_args(uv_fn, shape, pixel_filter, samples, samples_per_texel, replicates, target_error,
                          max_rounds, wrap, border_color, seed, signal_size) -> None:  # fmt: skip
    """The checks of :func:`reference`'s arguments; every message starts with the argument's name."""
    if not callable(uv_fn):
        raise TypeError(f"uv_fn: expected a function (x, y) -> uv, got {type(uv_fn).__name__}")
    for v in _pair(shape, "shape"):
        _integer(v, "shape", 1, " (height, width)")
    if pixel_filter not in ("box", "gaussian"):
        raise ValueError(f"pixel_filter: expected 'box' or 'gaussian', got {pixel_filter!r}")
    _integer(samples, "samples", 16, " (strata per axis: at least 16 are required)")
    _positive_real(samples_per_texel, "samples_per_texel")
    _integer(replicates, "replicates", 2, " (at least 2 are needed for a standard error)")
    if target_error is not None:
        _positive_real(target_error, "target_error")
    _integer(max_rounds, "max_rounds", 1)
    for mode in _pair(wrap, "wrap"):
        if mode not in WRAPS:
            raise ValueError(f"wrap: unknown wrap mode {mode!r}; valid: {list(WRAPS)}")
    if border_color is not None:
        border = _validate.coordinate_array(border_color, "border_color", last_dim=None, dtype=np.float64)
        if border.ndim != 1 or not 1 <= border.size <= 4:
            raise ValueError(f"border_color: expected 1 to 4 numbers (one per channel), got {border_color!r}")
    _integer(seed, "seed", 0)
    for v in _pair(signal_size, "signal_size"):
        _integer(v, "signal_size", 1, " (width, height)")


def reference(
    source,
    uv_fn: UVFunction,
    shape: tuple[int, int],
    *,
    pixel_filter: str = "box",
    samples: int = 16,
    samples_per_texel: float = 2.0,
    replicates: int = 4,
    target_error: float | None = None,
    max_rounds: int = 3,
    wrap: tuple[str, str] = ("repeat", "repeat"),
    border_color=None,
    seed: int = 0,
    signal_size: tuple[int, int] = (256, 256),
) -> Reference:
    """Integrate level 0 (or a continuous signal) over each pixel's pixel filter; see :mod:`sampling.reference`.

    Args:
        source: a ``sampling.Texture`` or an (H, W[, C]) array of linear level-0 texels (bilinear
            reconstruction), or a :class:`sampling.procedural.Procedural` (its continuous signal).
        uv_fn: exact mapping from screen position (float64 arrays x, y; pixel (i, j) covers
            [i, i+1) x [j, j+1)) to normalised uv, shape x.shape + (2,).
        shape: (height, width) of the image in pixels.
        pixel_filter: "box" or "gaussian".
        samples: minimum strata per axis (>= 16 as the project requires).
        samples_per_texel: minimum strata per level-0 texel of footprint along each axis.
        replicates: independent jitterings (>= 2) used for the standard error.
        target_error: if given, raise strata (x2 per axis per round) until stderr <= target_error.
        max_rounds: most refinement rounds with ``target_error``.
        wrap: (wrap_u, wrap_v) for the bilinear reconstruction, GL names.
        border_color: the border colour for ``clamp_to_border``.
        seed: RNG seed of the jitter.
        signal_size: for a Procedural source, the (width, height) raster its texels are counted in
            for the samples-per-texel rule.

    Returns:
        A :class:`Reference`.
    """
    _check_reference_args(uv_fn, shape, pixel_filter, samples, samples_per_texel, replicates, target_error,
                          max_rounds, wrap, border_color, seed, signal_size)  # fmt: skip
    if isinstance(source, Procedural):
        texel_size = signal_size

        def evaluate(uv):
            return source.signal(uv[:, 0], uv[:, 1])
    else:
        level0 = _level0(source)
        texel_size = (level0.shape[1], level0.shape[0])

        def evaluate(uv):
            return bilinear_level0(level0, uv, wrap, border_color)

    nxy = _strata(uv_fn, shape, pixel_filter, texel_size, samples, samples_per_texel)
    return integrate(
        lambda x, y: evaluate(uv_fn(x, y).reshape(-1, 2)), nxy, pixel_filter=pixel_filter, replicates=replicates,
        target_error=target_error, max_rounds=max_rounds, seed=seed,
    )
