"""``sample_cube()``: cube-map lookups as GL 4.6 does them (Table 8.19, §8.14, ARB_seamless_cube_map).

Flow, as for ``sample()``: validate at the boundary → λbase per direction (explicit ``lod``, or the
cube LOD pre-pass on the direction derivatives) → build only the mip levels some lookup reaches, for
all six faces → one specialised kernel launch split over the CPU cores.
"""

from __future__ import annotations

import numpy as np

from sampling import _validate
from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import parallel_launch
from sampling._warp import init_warp
from sampling.cube import CubeMap
from sampling.cubeface import check_directions
from sampling.sample import PRECISIONS, LookupOutputs, SampleStats, clamped_bias, explicit_lod, levels_needed
from sampling.sampler import Filter, Sampler

# The sampler the equirect conversions and shading hooks use when none is given: trilinear.
DEFAULT_CUBE_SAMPLER = Sampler(min_filter=Filter.LINEAR_MIPMAP_LINEAR, mag_filter=Filter.LINEAR)


def _derivatives(d: np.ndarray, ddir_dx, ddir_dy, dtype) -> tuple[np.ndarray, np.ndarray]:
    """The direction derivatives, checked (finite, (..., 3)) and of the direction's shape."""
    dx = check_directions(ddir_dx, "ddir_dx", dtype)
    dy = check_directions(ddir_dy, "ddir_dy", dtype)
    _validate.matching_shape(dx, "ddir_dx", d.shape, "direction")
    _validate.matching_shape(dy, "ddir_dy", d.shape, "direction")
    return dx, dy


def _lod_base(cube: CubeMap, d: np.ndarray, ddir_dx, ddir_dy, lod, dtype, device) -> tuple[np.ndarray, int]:
    import warp as wp

    from sampling.kernels.cube_sample import cube_lod_kernel

    shape = d.shape[:-1]
    if ddir_dx is not None:
        dx, dy = _derivatives(d, ddir_dx, ddir_dy, dtype)
        n = d.size // 3
        F = wp.float32 if dtype == np.float32 else wp.float64
        V3 = wp.types.vector(3, F)
        out = output_array((n,), dtype)
        w_out = to_warp(out, F, device)
        precision = "float32" if dtype == np.float32 else "float64"
        inputs = [to_warp(a.reshape(n, 3), V3, device) for a in (d, dx, dy)]
        parallel_launch(cube_lod_kernel(precision), n, [*inputs, cube.size, w_out], device)
        return from_warp(w_out, out), 1
    return explicit_lod(lod, shape, "direction without its last axis", dtype)


def sample_cube(
    cube: CubeMap,
    sampler: Sampler | None,
    direction: np.ndarray,
    ddir_dx: np.ndarray | None = None,
    ddir_dy: np.ndarray | None = None,
    *,
    lod: float | np.ndarray | None = None,
    seamless: bool = True,
    stats: bool = False,
    precision: str = "float32",
    device: str | None = "cpu",
) -> np.ndarray | tuple[np.ndarray, SampleStats]:
    """Sample a cube map in ``direction`` as GL's textureGrad / textureLod on a samplerCube would.

    Args:
        cube: the cube map; mip levels are built lazily (all six faces), only up to those read.
        sampler: filters, LOD bias and clamps, anisotropy (``max_anisotropy`` > 1 with derivatives:
            the 2D path's GL / Vulkan / ellipse probe schemes on the face), ``min_filter="ewa"``
            (the 2D EWA on the direction's face, off-face texels read from the face they
            belong to; needs the derivatives; ``max_anisotropy`` clamps the eccentricity,
            ``ewa_max_texels`` bounds the texels per level). Wrap modes do not apply
            to cube maps: seamless filtering reads across edges, non-seamless clamps to the face
            edge. None: trilinear.
        direction: (..., 3), any length > 0, finite. The zero vector returns zeros (every channel)
            and reads no texel.
        ddir_dx: (..., 3) ∂direction/∂x per pixel (e.g. the ray differential ∂R/∂x); the LOD is
            GL's ρ of S·∂(s, t), with ∂s = (|ma|·∂sc − sc·∂|ma|)/(2·ma²). Give both or neither.
        ddir_dy: (..., 3) ∂direction/∂y.
        lod: explicit λbase (textureLod), scalar or shape ``direction.shape[:-1]``; with neither
            lod nor derivatives, λbase = 0. Bias and clamps apply as in GL.
        seamless: ARB_seamless_cube_map filtering (GL 4.6 core's TEXTURE_CUBE_MAP_SEAMLESS);
            False reproduces pre-seamless hardware's seams.
        stats: also return a :class:`SampleStats` (λ, probes, texels read, levels read, and for
            EWA ``coarser``; 0 probes and texels for the zero vector).
        precision: ``"float32"`` (default) or ``"float64"`` kernel arithmetic.
        device: Warp device.

    Returns:
        Colours (..., C) linear float32 (float64 with precision="float64"), and with ``stats``
        the pair ``(colours, stats)``.

    Raises:
        TypeError: wrong argument types.
        ValueError: wrong shapes, non-finite directions/derivatives/lod (naming the argument), both
            lod and derivatives, only one derivative, EWA without derivatives.
        NotImplementedError: ``min_filter="sat"`` (2D only).
    """
    import warp as wp

    from sampling.kernels.cube_ewa import cube_ewa_kernel
    from sampling.kernels.cube_sample import cube_aniso_kernel, cube_sample_kernel

    if not isinstance(cube, CubeMap):
        raise TypeError(f"cube: expected sampling.CubeMap, got {type(cube).__name__}")
    sampler = DEFAULT_CUBE_SAMPLER if sampler is None else sampler
    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    if sampler.min_filter == Filter.SAT:
        raise NotImplementedError("sampler: min_filter='sat' is not implemented for cube maps yet")
    if not isinstance(seamless, (bool, np.bool_)):
        raise TypeError(f"seamless: expected a bool, got {type(seamless).__name__}")
    _validate.flag(stats, "stats")
    _validate.choice(precision, "precision", PRECISIONS)
    _validate.warp_device(device)
    if (ddir_dx is None) != (ddir_dy is None):
        raise ValueError("ddir_dx, ddir_dy: give both derivatives or neither")
    if ddir_dx is not None and lod is not None:
        raise ValueError("lod: give either lod or the derivatives ddir_dx/ddir_dy, not both")
    init_warp()
    dtype = np.float32 if precision == "float32" else np.float64
    d = check_directions(direction, "direction", dtype)
    shape = d.shape[:-1]
    n = d.size // 3
    F = wp.float32 if precision == "float32" else wp.float64
    V3, V4 = wp.types.vector(3, F), wp.types.vector(4, F)

    ewa = sampler.min_filter == Filter.EWA
    bias = clamped_bias(sampler)
    if ewa:
        if ddir_dx is None:
            raise ValueError("ddir_dx: min_filter='ewa' needs the derivatives ddir_dx, ddir_dy")
        num_levels = cube.num_levels  # the texel bound may push any lookup to any coarser level
    else:
        if sampler.profile.is_spec:
            lam_base, stride = _lod_base(cube, d, ddir_dx, ddir_dy, lod, dtype, device)
        else:  # issue 8's implementation profiles: their λ, then the same lookup
            from sampling._profile_sample import profiled_cube_lod

            lam_base, stride, bias = profiled_cube_lod(cube, sampler, d, ddir_dx, ddir_dy, lod, dtype, device)
        num_levels = 1
        if n and sampler.uses_mipmaps:
            finite = lam_base[np.isfinite(lam_base)]
            if finite.size:
                lam_max = float(np.clip(dtype(finite.max()) + dtype(bias), sampler.min_lod, sampler.max_lod))
                num_levels = levels_needed(sampler, lam_max, cube.num_levels - 1)
    storage = cube.storage(num_levels, precision, device)

    aniso = sampler.max_anisotropy > 1.0 and ddir_dx is not None and not ewa
    # stats: λ, probes (aniso/EWA only), texels read, levels read, coarser (EWA only)
    outputs = LookupOutputs(n, precision, device, "fiiii" if ewa else "fiii" if aniso else "fii", stats)
    head = [storage.texels, storage.levels, storage.num_levels - 1, to_warp(d.reshape(n, 3), V3, device)]
    if aniso or ewa:
        derivs = [to_warp(g.reshape(n, 3), V3, device) for g in _derivatives(d, ddir_dx, ddir_dy, dtype)]
        params = V4(bias, sampler.min_lod, sampler.max_lod, sampler.max_anisotropy)
    if ewa:
        kernel = cube_ewa_kernel(bool(seamless), precision, stats)
        inputs = [*head, *derivs, cube.size, params, sampler.ewa_max_texels]
    elif aniso:
        kernel = cube_aniso_kernel(sampler.anisotropy, sampler.min_filter, sampler.mag_filter, bool(seamless),
                                   precision, stats)  # fmt: skip
        inputs = [*head, *derivs, cube.size, params]
    else:
        kernel = cube_sample_kernel(sampler.min_filter, sampler.mag_filter, bool(seamless), precision, stats,
                                    sampler.profile.cube_corner, sampler.profile.cube_face_ties)  # fmt: skip
        inputs = [*head, to_warp(lam_base, F, device), stride, V4(bias, sampler.min_lod, sampler.max_lod, 0.0)]
    outputs.launch(kernel, n, inputs, device)
    colours = outputs.colours(cube, shape)
    if not stats:
        return colours
    lam, *counts = outputs.stats
    if aniso or ewa:
        probes, texels, levels, *coarser = counts
        probes = probes.reshape(shape)
    else:  # one probe per lookup, none for the zero direction
        (texels, levels), coarser = counts, []
        probes = np.where(np.any(d.reshape(-1, 3) != 0, axis=-1), 1, 0).astype(np.int32).reshape(shape)
    return colours, SampleStats(
        lod=lam.reshape(shape).astype(np.float32),
        probes=probes,
        texels=texels.reshape(shape),
        levels=levels.reshape(shape),
        coarser=coarser[0].reshape(shape) if coarser else None,
    )
