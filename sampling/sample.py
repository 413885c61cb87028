"""``sample()``: 2D texture lookups exactly as GL 4.6 §8.14 defines them.

Flow (sampling/lookup/): the arguments checked once → a plan (which kernel, which levels, which
outputs; sampling/lookup/plan2d.py) → one specialised kernel launch split over the CPU cores →
colours and SampleStats. With an explicit ``lod`` the levels it reaches are built first; with
derivatives (textureGrad) λ is computed in the lookup kernel itself, on the levels built so far, and
a sample that needs a missing level flags it, the level is built and the launch repeats: either way,
no level is built that no sample reads.
"""

from __future__ import annotations

import numpy as np

from sampling.lookup.floor import FLOOR, run_floor
from sampling.lookup.inputs import LookupInputs, result_kind, texture_inputs
from sampling.lookup.outputs import SampleStats
from sampling.lookup.plan import run
from sampling.lookup.plan2d import lod_base, plan_2d
from sampling.lookup.stochastic import stochastic_options
from sampling.sampler import Sampler
from sampling.texture import Texture

__all__ = ["SampleStats", "lod_base_array", "sample"]


def sample(
    texture: Texture,
    sampler: Sampler,
    uv: np.ndarray,
    duv_dx: np.ndarray | None = None,
    duv_dy: np.ndarray | None = None,
    *,
    lod: float | np.ndarray | None = None,
    stats: bool = False,
    precision: str = "float32",
    device: str | None = "cpu",
    seed: int | None = None,
    spp: int = 1,
    noise: str | np.ndarray = "white",
    pixel: np.ndarray | None = None,
) -> np.ndarray | tuple[np.ndarray, SampleStats]:
    """Sample a 2D texture at ``uv`` as GL's textureGrad / textureLod would.

    Args:
        texture: the texture; its mip chain is built lazily, only up to the levels read.
        sampler: filters, wrap modes, LOD bias and clamps.
        uv: float array (..., 2): normalised coordinates (u, v); texel (i, j) is centred at
            ((i + 0.5) / W, (j + 0.5) / H). Must be finite. A NumPy array, a Warp array or any
            DLPack array (torch, JAX, CuPy), read in place on the CPU (sampling/_interop.py); the
            results come back as the same kind of array on its device.
            Or a :class:`sampling.PreparedLookup` from ``sampling.prepare`` (checked once, kept on
            the device, for repeated lookups): it carries the derivatives and lod.
        duv_dx: float array (..., 2): ∂(u, v)/∂x in normalised units per pixel (textureGrad's dPdx).
        duv_dy: float array (..., 2): ∂(u, v)/∂y. Give both derivatives or neither.
        lod: explicit λbase (textureLod): a scalar or an array of shape ``uv.shape[:-1]``. The
            sampler's bias and clamps still apply, as in GL. With neither ``lod`` nor derivatives,
            λbase = 0.
        stats: also return a :class:`SampleStats`.
        precision: ``"float32"`` (default) or ``"float64"``: the arithmetic of the kernel (texels are
            the same float32 values in both).
        device: Warp device, ``"cpu"`` (default) or ``"cuda:0"``.
        seed: stochastic samplers only: the random numbers' seed, an integer in [0, 2^31 − 1]
            (None: 0). The same seed gives the same result whatever the thread count.
        spp: stochastic samplers only: one-texel estimates averaged per sample, 1 to 4096.
        noise: stochastic samplers only: ``"white"`` (a counter-based hash), ``"blue"`` (texsim's
            64 x 64 void-and-cluster mask, tiled over the last two axes of ``uv``) or a square mask
            array of values in [0, 1] (``sampling.bluenoise.load_mask`` reads one from a file).
        pixel: stochastic samplers only: integer (x, y) per sample (shape ``uv.shape[:-1] + (2,)``,
            each in [0, 2^16)): the pixel whose random numbers the sample takes and where it reads
            the blue-noise mask (default: its place in the grid), for callers that look up a subset
            of an image's pixels.

    Returns:
        Colours (..., C) in linear space (float32; float64 with ``precision="float64"``), and with
        ``stats=True`` the pair ``(colours, stats)``: NumPy arrays, or the kind ``uv`` was.

    Raises:
        TypeError: ``texture`` or ``sampler`` of the wrong type, non-numeric arrays.
        ValueError: wrong shapes, non-finite coordinates, derivatives or lod, unknown precision,
            both ``lod`` and derivatives given, or only one derivative; ``seed``, ``spp`` or
            ``noise`` out of range, or given to a deterministic sampler.
    """
    if not isinstance(texture, Texture):
        raise TypeError(f"texture: expected sampling.Texture, got {type(texture).__name__}")
    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    kind = result_kind(uv)
    inputs = texture_inputs(texture, uv, duv_dx, duv_dy, lod, stats, precision, device)
    options = stochastic_options(sampler, seed, spp, noise, pixel, inputs.shape)
    if FLOOR.enabled:
        return kind.wrap_result(run_floor(inputs, texture.channels))
    return kind.wrap_result(run(plan_2d(texture, sampler, inputs, options), texture.mipmaps(), inputs))


def lod_base_array(texture: Texture, uv: np.ndarray, duv_dx, duv_dy, precision: str = "float32",
                   device: str | None = "cpu") -> np.ndarray:  # fmt: skip
    """GL's λbase = log2 ρ per sample (the LOD pre-pass), of the shape of ``uv`` without its last axis."""
    inputs: LookupInputs = texture_inputs(texture, uv, duv_dx, duv_dy, None, False, precision, device)
    return lod_base(texture, inputs)[0].reshape(inputs.shape)
