"""Pictures for reports: sRGB PNGs, false-colour maps, zoomed crops, all written atomically."""

from __future__ import annotations

import numpy as np

from sampling._files import atomic_write
from sampling.texture import linear_to_srgb


def write_png(path: str, rgb8: np.ndarray) -> None:
    """Write an 8-bit image to ``path`` atomically (no partial file is ever left)."""
    import imageio.v3 as iio

    atomic_write(path, lambda tmp: iio.imwrite(tmp, rgb8, extension=".png"), suffix=".png")


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """Linear colours (H, W, C) → 8-bit sRGB (H, W, 3)."""
    img = np.asarray(linear, np.float64)
    if img.ndim == 2:
        img = img[..., None]
    if img.shape[-1] == 1:
        img = np.repeat(img, 3, axis=-1)
    img = img[..., :3]
    return np.round(linear_to_srgb(img) * 255.0).astype(np.uint8)


def false_colour(values: np.ndarray, vmin: float, vmax: float, cmap: str = "magma", mask: np.ndarray | None = None):
    """A scalar map (H, W) as an 8-bit RGB image through a matplotlib colour map; ``mask`` False is grey."""
    import matplotlib

    v = np.asarray(values, np.float64)
    span = vmax - vmin if vmax > vmin else 1.0
    t = np.clip((np.nan_to_num(v, nan=vmin) - vmin) / span, 0.0, 1.0)
    rgb = (matplotlib.colormaps[cmap](t)[..., :3] * 255).astype(np.uint8)
    if mask is not None:
        rgb[~mask] = 64
    return rgb


def zoom(rgb8: np.ndarray, box: tuple[int, int, int, int], scale: int) -> np.ndarray:
    """Crop ``box`` = (x0, y0, x1, y1) and enlarge it ``scale`` times with square pixels."""
    x0, y0, x1, y1 = box
    crop = rgb8[y0:y1, x0:x1]
    return np.repeat(np.repeat(crop, scale, axis=0), scale, axis=1)
