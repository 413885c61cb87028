"""``sample()``: 2D texture lookups exactly as GL 4.6 §8.14 defines them.

Flow: validate at the boundary → one specialised kernel launch, split over the CPU cores. With an
explicit ``lod`` the levels it reaches are built first; with derivatives (textureGrad) λ is computed
in the lookup kernel itself, on the levels built so far, and a sample that needs a missing level
flags it, the level is built and the launch repeats: either way, no level is built that no sample
reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import parallel_launch
from sampling.sampler import Sampler
from sampling.texture import Texture

PRECISIONS = ("float32", "float64")


@dataclass
class SampleStats:
    """Per-sample cost and LOD of a lookup; every array has the shape of ``uv`` without its last axis.

    Attributes:
        lod: λ after bias and clamps (float32).
        probes: filter probes taken (1 for the GL filters; the anisotropic probe count N).
        texels: texel reads (1 per NEAREST probe and level, 4 per LINEAR).
        levels: mip levels read (1 or 2).
        coarser: EWA only: levels by which the texel bound pushed the lookup coarser (else None).
    """

    lod: np.ndarray
    probes: np.ndarray
    texels: np.ndarray
    levels: np.ndarray
    coarser: np.ndarray | None = None


def clamped_bias(sampler: Sampler) -> float:
    """The sampler's bias clamped to ±MAX_TEXTURE_LOD_BIAS (GL 4.6 eq. 8.6)."""
    from sampling.kernels.lod import MAX_TEXTURE_LOD_BIAS

    return float(np.clip(sampler.lod_bias, -MAX_TEXTURE_LOD_BIAS, MAX_TEXTURE_LOD_BIAS))


def levels_needed(sampler: Sampler, lam_max: float, q: int) -> int:
    """How many levels (from 0) a lookup reads when its largest λ is ``lam_max``."""
    f = sampler.min_filter
    if not f.uses_mipmaps or not lam_max > 0.0:
        return 1
    lam_max = min(lam_max, q + 1.0)  # an infinite max_lod (allowed, as in GL) must not reach int()
    if f.blends_levels:
        if lam_max >= q:
            return q + 1
        d1 = int(np.floor(lam_max))
        return d1 + (2 if lam_max > d1 else 1)
    return min(max(int(np.ceil(lam_max + 0.5)) - 1, 0), q) + 1


def levels_for(sampler: Sampler, lam_base: np.ndarray, q: int, dtype: type) -> int:
    """Levels a lookup reads given its λbase values, rounding λbase + bias as the kernel does."""
    if lam_base.size == 0 or not sampler.uses_mipmaps:
        return 1
    lam_max = dtype(np.max(lam_base)) + dtype(clamped_bias(sampler))
    return levels_needed(sampler, float(np.clip(lam_max, sampler.min_lod, sampler.max_lod)), q)


class LookupOutputs:
    """What a lookup kernel writes: colours (N vec4) and per-sample stats, on the host and as Warp views.

    Args:
        n: number of samples.
        precision: "float32" or "float64" (the colour and float stats' type).
        device: Warp device.
        stat_types: one letter per stats buffer, in kernel order: "f" (float λ) or "i" (int32 count).
        with_stats: allocate full stats buffers (else length-1 buffers the kernel does not write).
    """

    def __init__(self, n: int, precision: str, device, stat_types: str, with_stats: bool):
        import warp as wp

        from sampling.kernels.sample2d import scalar_type

        F = scalar_type(precision)
        dtype = np.float32 if precision == "float32" else np.float64
        self.colour = output_array((n, 4), dtype)
        m = n if with_stats else 1
        self.stats = [output_array((m,), dtype if t == "f" else np.int32) for t in stat_types]
        self._host = [self.colour, *self.stats]
        self._warp = [to_warp(self.colour, wp.types.vector(4, F), device)]
        for a, t in zip(self.stats, stat_types, strict=True):
            self._warp.append(to_warp(a, F if t == "f" else wp.int32, device))

    def launch(self, kernel, n: int, inputs: list, device) -> None:
        """Launch ``kernel`` on ``inputs`` followed by these buffers, then bring the results to the host."""
        self.launch_with(kernel, n, inputs, [], device)

    def launch_with(self, kernel, n: int, inputs: list, after: list, device) -> None:
        """As :meth:`launch`, with ``after`` (more kernel arguments) between these buffers and the start index."""
        if n == 0:
            return
        parallel_launch(kernel, n, [*inputs, *self._warp, *after], device)
        for warr, host in zip(self._warp, self._host, strict=True):
            from_warp(warr, host)

    def colours(self, texture, shape: tuple) -> np.ndarray:
        """The colours as (*shape, C), C the texture's (or cube map's) channels."""
        return self.colour[:, : texture.channels].reshape(shape + (texture.channels,))


def derivative_arrays(texture: Texture, uv_shape: tuple, duv_dx, duv_dy, dtype: type):
    """``duv_dx``, ``duv_dy`` validated: shape ``uv_shape + (2,)``, finite, and finite in texels."""
    dx = _validate.coordinate_array(duv_dx, "duv_dx", last_dim=2, dtype=dtype)
    dy = _validate.coordinate_array(duv_dy, "duv_dy", last_dim=2, dtype=dtype)
    _validate.matching_shape(dx, "duv_dx", uv_shape + (2,), "uv")
    _validate.matching_shape(dy, "duv_dy", uv_shape + (2,), "uv")
    _validate.texel_scaled(dx, "duv_dx", max(texture.width, texture.height))
    _validate.texel_scaled(dy, "duv_dy", max(texture.width, texture.height))
    return dx, dy


def lod_base_array(
    texture: Texture, uv_shape: tuple, duv_dx, duv_dy, lod, dtype: type, device
) -> tuple[np.ndarray, int]:
    """λbase per sample and its stride (0: one value for all) from ``lod`` or the derivatives."""
    import warp as wp

    from sampling.kernels.sample2d import lod_kernel

    if duv_dx is not None:
        dx, dy = derivative_arrays(texture, uv_shape, duv_dx, duv_dy, dtype)
        n = dx.size // 2
        vec2 = wp.types.vector(2, wp.float32 if dtype == np.float32 else wp.float64)
        out = output_array((n,), dtype)
        w_out = to_warp(out, wp.float32 if dtype == np.float32 else wp.float64, device)
        size = vec2(float(texture.width), float(texture.height))
        kernel = lod_kernel("float32" if dtype == np.float32 else "float64")
        parallel_launch(
            kernel, n, [to_warp(dx.reshape(n, 2), vec2, device), to_warp(dy.reshape(n, 2), vec2, device), size, w_out],
            device,
        )
        return from_warp(w_out, out), 1
    return explicit_lod(lod, uv_shape, "uv without its last axis", dtype)


def explicit_lod(lod, shape: tuple, what: str, dtype: type) -> tuple[np.ndarray, int]:
    """λbase from textureLod's ``lod`` (None: 0) and its stride: 0 for a scalar, 1 for one per sample.

    Raises:
        ValueError: non-finite values, or an array whose shape is not ``shape`` (named ``what``).
    """
    if lod is None:
        return np.zeros(1, dtype=dtype), 0
    lam = _validate.coordinate_array(lod, "lod", last_dim=None, dtype=dtype)
    if lam.ndim == 0:
        return lam.reshape(1), 0
    _validate.matching_shape(lam, "lod", shape, what)
    return lam.reshape(-1), 1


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
) -> np.ndarray | tuple[np.ndarray, SampleStats]:
    """Sample a 2D texture at ``uv`` as GL's textureGrad / textureLod would.

    Args:
        texture: the texture; its mip chain is built lazily, only up to the levels read.
        sampler: filters, wrap modes, LOD bias and clamps.
        uv: float array (..., 2): normalised coordinates (u, v); texel (i, j) is centred at
            ((i + 0.5) / W, (j + 0.5) / H). Must be finite.
        duv_dx: float array (..., 2): ∂(u, v)/∂x in normalised units per pixel (textureGrad's dPdx).
        duv_dy: float array (..., 2): ∂(u, v)/∂y. Give both derivatives or neither.
        lod: explicit λbase (textureLod): a scalar or an array of shape ``uv.shape[:-1]``. The
            sampler's bias and clamps still apply, as in GL. With neither ``lod`` nor derivatives,
            λbase = 0.
        stats: also return a :class:`SampleStats`.
        precision: ``"float32"`` (default) or ``"float64"``: the arithmetic of the kernel (texels are
            the same float32 values in both).
        device: Warp device, ``"cpu"`` (default) or ``"cuda:0"``.

    Returns:
        Colours (..., C) in linear space (float32; float64 with ``precision="float64"``), and with
        ``stats=True`` the pair ``(colours, stats)``.

    Raises:
        TypeError: ``texture`` or ``sampler`` of the wrong type, non-numeric arrays.
        ValueError: wrong shapes, non-finite coordinates, derivatives or lod, unknown precision,
            both ``lod`` and derivatives given, or only one derivative.
    """
    import warp as wp

    from sampling.kernels.sample2d import sample_grad_kernel, sample_kernel, scalar_type

    if not isinstance(texture, Texture):
        raise TypeError(f"texture: expected sampling.Texture, got {type(texture).__name__}")
    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    _validate.choice(precision, "precision", PRECISIONS)
    if (duv_dx is None) != (duv_dy is None):
        raise ValueError("duv_dx, duv_dy: give both derivatives or neither")
    if duv_dx is not None and lod is not None:
        raise ValueError("lod: give either lod or the derivatives duv_dx/duv_dy, not both")
    _validate.flag(stats, "stats")
    _validate.warp_device(device)
    if not sampler.profile.is_spec:  # issue 8's implementation profiles
        from sampling._profile_sample import sample_profiled

        return sample_profiled(texture, sampler, uv, duv_dx, duv_dy, lod, stats, precision, device)
    from sampling.filtering import sample_footprint, uses_footprint_filter  # issue 3's filters

    if uses_footprint_filter(sampler, duv_dx is not None):
        return sample_footprint(
            texture, sampler, uv, duv_dx, duv_dy, stats=stats, precision=precision, device=device
        )
    dtype = np.float32 if precision == "float32" else np.float64
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=dtype)
    shape = uv.shape[:-1]
    n = uv.size // 2
    F = scalar_type(precision)
    V2, V4 = wp.types.vector(2, F), wp.types.vector(4, F)

    chain = texture.mipmaps()
    outputs = LookupOutputs(n, precision, device, "fii", stats)
    lod_params = V4(clamped_bias(sampler), sampler.min_lod, sampler.max_lod, 0.0)
    w_uv = to_warp(uv.reshape(n, 2), V2, device)
    config = (sampler.min_filter, sampler.mag_filter, sampler.wrap_u, sampler.wrap_v, precision, stats)
    if duv_dx is not None and (sampler.needs_lod or stats):
        # textureGrad in one pass: λ from the derivatives in the lookup kernel, on the levels built so
        # far; a sample that needs a missing level says so, the levels are built, and it runs again.
        dx, dy = derivative_arrays(texture, shape, duv_dx, duv_dy, dtype)
        derivs = [to_warp(dx.reshape(n, 2), V2, device), to_warp(dy.reshape(n, 2), V2, device)]
        head = [w_uv, *derivs, V2(float(texture.width), float(texture.height)), chain.num_levels - 1, lod_params]
        built = chain.built if sampler.uses_mipmaps else 1
        need = np.zeros(1, np.int32)
        while True:
            storage = chain.storage(built, precision, device)
            w_need = to_warp(need, wp.int32, device)
            kernel = sample_grad_kernel(*config)
            outputs.launch_with(kernel, n, [storage.texels, storage.levels, storage.num_levels - 1, *head,
                                            V4(*sampler.border_color)], [w_need], device)  # fmt: skip
            needed = int(from_warp(w_need, need)[0]) + 1
            if needed <= storage.num_levels:
                break
            built = needed
    else:
        if duv_dx is not None:  # one filter whatever λ is: the derivatives only need validating
            derivative_arrays(texture, shape, duv_dx, duv_dy, dtype)
            lam_base, stride = np.zeros(1, dtype=dtype), 0
        else:
            lam_base, stride = explicit_lod(lod, shape, "uv without its last axis", dtype)
        storage = chain.storage(levels_for(sampler, lam_base, chain.num_levels - 1, dtype), precision, device)
        inputs = [storage.texels, storage.levels, storage.num_levels - 1, w_uv, to_warp(lam_base, F, device), stride,
                  lod_params, V4(*sampler.border_color)]  # fmt: skip
        outputs.launch(sample_kernel(*config), n, inputs, device)
    colours = outputs.colours(texture, shape)
    if not stats:
        return colours
    lam, texels, levels = outputs.stats
    return colours, SampleStats(
        lod=lam.reshape(shape).astype(np.float32),
        probes=np.ones(shape, dtype=np.int32),
        texels=texels.reshape(shape),
        levels=levels.reshape(shape),
    )
