"""Memory the commands need, estimated before anything is allocated, against what the machine has.

A render or a comparison too large for the machine would otherwise be OOM-killed (or end in a
``MemoryError``) after minutes of work. The estimates count the buffers each command keeps at
once, per pixel and per texel; docs/stability.md ("Limits") lists them with how they were measured.
"""

from __future__ import annotations

import os

AVAILABLE_ENV = "TEXSIM_MEMORY_AVAILABLE"
"""Bytes to take as available instead of /proc/meminfo's MemAvailable (tests, containers)."""

RENDER_BYTES_PER_PIXEL = 168
"""A render's buffers per pixel: the ray buffers (35 float32 / int32 channels, the ray cone's two
included), the image, the lookup statistics and the shading temporaries (measured: 156 B/pixel on
the plane scene without the cone's 8)."""
TRUTH_BYTES_PER_PIXEL = 9 * 14 * 8 + 44 + 2 * 32
"""The fused ground truth per padded pixel: 9 Gaussian partial-sum slots of 14 float64, the box
sums, standard error and stratum counts (44 B), and both truths' images and standard errors."""
COMPARE_BYTES_PER_PIXEL = RENDER_BYTES_PER_PIXEL + TRUTH_BYTES_PER_PIXEL + 64
"""A comparison per pixel besides its filters: the base render, the truth, the recorded lookups."""
COMPARE_BYTES_PER_PIXEL_PER_FILTER = 80
"""Each filter's kept image (float64 RGB), λ / texel / probe maps, error and FLIP maps, and the
report's display-range copy and signed difference. With 27 filters: 3508 B/pixel in all, measured
3430 without the cone channels (peak RSS of the plane scene at 100x100 and 400x300)."""


def available_bytes() -> int | None:
    """Memory available to a new allocation: $TEXSIM_MEMORY_AVAILABLE, else MemAvailable; None if unknown."""
    override = os.environ.get(AVAILABLE_ENV)
    if override:
        return int(float(override))
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def size_text(n: float) -> str:
    """Bytes in binary units, two significant digits or more: ``1.5 GiB``."""
    if n >= 10**15 * 1024**5:  # a size no float division can scale (a scene's 400-digit texture size)
        return "more than 1e15 PiB"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024:
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.3g} PiB"


def texture_bytes(width: int, height: int, procedural: bool = False) -> int:
    """A texture with its full mip chain: float32 RGBA in 8x8 tiles, 4/3 of level 0.

    A procedural texture's raster is computed first, in float64 RGB with about as many temporaries
    again, before it becomes the texture.
    """
    tiled = -(-width // 8) * 8 * (-(-height // 8) * 8)
    total = tiled * 16 * 4 // 3
    if procedural:
        total += width * height * 3 * 8 * 2
    return total


def render_bytes(width: int, height: int) -> int:
    """A render's buffers (the scene's textures not included)."""
    return width * height * RENDER_BYTES_PER_PIXEL


def compare_bytes(width: int, height: int, filters: int) -> int:
    """A comparison's buffers for ``filters`` filters (the scene's textures not included)."""
    padded = (width + 2) * (height + 2)
    return padded * COMPARE_BYTES_PER_PIXEL + width * height * COMPARE_BYTES_PER_PIXEL_PER_FILTER * filters


def check(what: str, estimate: int) -> None:
    """Raise ``MemoryError`` with one line when ``estimate`` bytes exceed what is available.

    Args:
        what: the work, e.g. ``"render --size 20000x20000"``.
        estimate: bytes it needs.
    """
    available = available_bytes()
    if available is not None and estimate > available:
        raise MemoryError(
            f"{what} needs about {size_text(estimate)} of memory; {size_text(available)} is available "
            f"(MemAvailable; ${AVAILABLE_ENV} overrides it)"
        )


def image_file_size(path: str | os.PathLike) -> tuple[int, int] | None:
    """(width, height) from an image file's header, without decoding it; None where it cannot tell."""
    try:
        from PIL import Image
    except ModuleNotFoundError:
        return None
    # Pillow refuses to open images past 2 x MAX_IMAGE_PIXELS at all; only the header is read here
    limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None
    try:
        with Image.open(path) as im:
            return int(im.size[0]), int(im.size[1])
    except Exception:  # not a format Pillow knows (HDR, EXR): the reader reports that itself
        return None
    finally:
        Image.MAX_IMAGE_PIXELS = limit


def check_image_file(path: str | os.PathLike) -> None:
    """Raise ``MemoryError`` (one line) when the texture in ``path`` would not fit with its mips."""
    size = image_file_size(path)
    if size is not None:
        check(f"the {size[0]}x{size[1]} texture {os.fspath(path)}", texture_bytes(*size))
