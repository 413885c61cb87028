"""Writing rendered images: sRGB PNG, float EXR or NPY, all or nothing (no partial files)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from sampling._files import atomic_write, check_output_file
from sampling.texture import linear_to_srgb

IMAGE_FORMATS = (".png", ".exr", ".npy")


def check_output_path(path: str | os.PathLike) -> Path:
    """Validate an output path before any work: known extension, existing writable folder.

    Raises:
        ValueError: naming ``out`` and what is wrong.
    """
    p = Path(path)
    if p.suffix.lower() not in IMAGE_FORMATS:
        raise ValueError(f"out: {str(p)!r}: unknown image format {p.suffix!r}; use one of {', '.join(IMAGE_FORMATS)}")
    try:
        check_output_file(p)
    except ValueError as exc:
        raise ValueError(f"out: {exc}") from None
    return p


def srgb8(image: np.ndarray) -> np.ndarray:
    """Linear RGB float -> 8-bit sRGB (clamped to [0, 1], rounded to nearest)."""
    return np.round(linear_to_srgb(image) * 255.0).astype(np.uint8)


def write_image(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write linear RGB ``image`` (H, W, 3): .png as 8-bit sRGB, .exr and .npy as linear float32.

    The file is written to a temporary name in the same folder and renamed into place, so a failure
    leaves no file (and never a partial one) at ``path``.
    """
    p = check_output_path(path)
    ext = p.suffix.lower()
    data = np.ascontiguousarray(image, dtype=np.float32)

    def write(tmp: str) -> None:
        if ext == ".png":
            import imageio.v3 as iio

            iio.imwrite(tmp, srgb8(data), extension=".png")
        elif ext == ".npy":
            np.save(tmp, data)
        else:
            _write_exr(tmp, data)

    atomic_write(p, write, suffix=ext)
    return p


def _write_exr(path: str, image: np.ndarray) -> None:
    try:
        import OpenEXR
    except ModuleNotFoundError:
        raise ValueError("out: writing .exr needs the 'openexr' package (pip install openexr)") from None
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": image}) as f:
        f.write(path)
