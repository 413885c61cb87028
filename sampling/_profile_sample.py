"""Lookups under a non-``spec`` profile: the profile LOD pre-pass and lookup kernels, and the drivers' EWA.

``sampling.sample`` hands a lookup here when ``sampler.profile`` is not ``spec``; the knobs are in
:mod:`sampling.profiles`, the kernels in kernels/profile_*.py.
"""

from __future__ import annotations

import warnings

import numpy as np

from sampling.profiles import Profile, effective_bias, kernel_mip_rounding


def _levels_needed(sampler, lam_max: float, q: int) -> int:
    """Levels (from 0) a profiled lookup may read: one more than floor(λmax) + 1 covers every rounding."""
    if not sampler.min_filter.uses_mipmaps or not lam_max > 0.0:
        return 1
    return min(int(np.floor(min(lam_max, q))) + 1, q) + 1


def sample_profiled(texture, sampler, uv: np.ndarray, duv_dx, duv_dy, lod, stats: bool, precision: str,
                    device) -> np.ndarray | tuple:
    """``sampling.sample`` for a sampler whose profile is not ``spec`` (the other arguments checked there).

    Raises:
        ValueError: for the footprint filters (anisotropic probes, EWA, SAT), which no profile
            models yet, and as ``sampling.sample`` for bad arrays.
    """
    import warp as wp

    from sampling import _validate
    from sampling._buffers import from_warp, output_array, to_warp
    from sampling._launch import parallel_launch
    from sampling.filtering import uses_footprint_filter
    from sampling.kernels.profile_lod import log2_table, profile_lod_kernel
    from sampling.kernels.profile_sample2d import profile_sample_kernel
    from sampling.kernels.sample2d import scalar_type
    from sampling.sample import LookupOutputs, derivative_arrays, explicit_lod

    prof: Profile = sampler.profile
    if uses_footprint_filter(sampler, duv_dx is not None):
        from sampling.sampler import Filter

        gl_mipmap = sampler.min_filter.uses_mipmaps and sampler.min_filter not in (Filter.EWA, Filter.SAT)
        if duv_dx is not None and gl_mipmap and (
            prof.aniso == "llvmpipe" or (prof.aniso == "softpipe" and sampler.min_filter.blends_levels)
        ):
            return _driver_ewa(texture, sampler, uv, duv_dx, duv_dy, stats, precision, device)
        raise ValueError(
            f"profile: {prof.name!r} models the six GL filters only; anisotropic, EWA and SAT lookups "
            "need profile='spec' (docs/profiles.md)"
        )
    dtype = np.float32 if precision == "float32" else np.float64
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=dtype)
    F = scalar_type(precision)
    V2, V4 = wp.types.vector(2, F), wp.types.vector(4, F)
    shape = uv.shape[:-1]
    n = uv.size // 2
    grads = duv_dx is not None
    bias = effective_bias(prof, sampler.lod_bias, grads)
    rounding = kernel_mip_rounding(prof, bias, sampler.min_lod, sampler.max_lod)
    exponent = rounding == "exponent" and grads
    if rounding == "exponent" and not grads:
        rounding = "even"  # explicit lod: llvmpipe's iround of λ

    level_in = output_array((n if exponent else 1,), np.int32)
    if grads:
        dx, dy = derivative_arrays(texture, shape, duv_dx, duv_dy, dtype)
        per_quad = prof.per_quad_lod and len(shape) >= 2
        if prof.per_quad_lod and not per_quad:
            # A flat list of samples (e.g. a scene's visible pixels) has no 2x2 quads; scenes get the
            # quad's λ by rendering with derivatives="coarse" (one derivative pair per quad).
            warnings.warn("per_quad_lod: uv is not a (..., H, W, 2) grid, so λ stays per sample",
                          RuntimeWarning, stacklevel=3)
        image = wp.vec2i(shape[-1], shape[-2]) if len(shape) >= 2 else wp.vec2i(1, 1)
        lam_base = output_array((n,), dtype)
        w_lam, w_level = to_warp(lam_base, F, device), to_warp(level_in, wp.int32, device)
        kernel = profile_lod_kernel(precision, prof.rho, prof.log2, per_quad, exponent)
        parallel_launch(kernel, n, [
            to_warp(dx.reshape(n, 2), V2, device), to_warp(dy.reshape(n, 2), V2, device),
            V2(float(texture.width), float(texture.height)), to_warp(log2_table().astype(dtype), F, device),
            image, w_lam, w_level,
        ], device)  # fmt: skip
        from_warp(w_lam, lam_base)
        from_warp(w_level, level_in)
        stride = 1
    else:
        lam_base, stride = explicit_lod(lod, shape, "uv without its last axis", dtype)

    chain = texture.mipmaps()
    num_levels = 1
    if n and sampler.uses_mipmaps:
        lam_max = float(np.clip(dtype(np.max(lam_base)) + dtype(bias), sampler.min_lod, sampler.max_lod))
        num_levels = _levels_needed(sampler, lam_max, chain.num_levels - 1)
    storage = chain.storage(num_levels, precision, device)

    outputs = LookupOutputs(n, precision, device, "fii", stats)
    kernel = profile_sample_kernel(
        sampler.min_filter, sampler.mag_filter, sampler.wrap_u, sampler.wrap_v, precision, stats,
        rounding, prof.weight_bits, prof.mip_fraction_bits, prof.brilinear > 0, prof.output_bits, prof.coords,
    )
    inputs = [
        storage.texels, storage.levels, storage.num_levels - 1,
        to_warp(uv.reshape(n, 2), V2, device), to_warp(lam_base, F, device), stride,
        V4(bias, sampler.min_lod, sampler.max_lod, 0.0), V4(*sampler.border_color),
    ]  # fmt: skip
    outputs.launch_with(kernel, n, inputs, [to_warp(level_in, wp.int32, device), F(max(prof.brilinear, 1.0))], device)
    return _result(outputs, texture, shape, stats)


def _result(outputs, texture, shape: tuple, stats: bool):
    """Colours, and with ``stats`` a SampleStats of one probe per lookup (λ, texels, levels)."""
    from sampling.sample import SampleStats

    colours = outputs.colours(texture, shape)
    if not stats:
        return colours
    lam, texels, levels = outputs.stats
    return colours, SampleStats(lod=lam.reshape(shape).astype(np.float32), probes=np.ones(shape, dtype=np.int32),
                                texels=texels.reshape(shape), levels=levels.reshape(shape))  # fmt: skip


def _driver_ewa(texture, sampler, uv, duv_dx, duv_dy, stats: bool, precision: str, device):
    """Anisotropic lookups under ``aniso="softpipe"`` or ``"llvmpipe"`` (float32, as the drivers)."""
    import warp as wp

    from sampling import _validate
    from sampling._buffers import to_warp
    from sampling.kernels.profile_ewa import softpipe_ewa_kernel, weight_lut
    from sampling.kernels.profile_lod import log2_table
    from sampling.sample import LookupOutputs, derivative_arrays

    if precision != "float32":
        raise ValueError("precision: the drivers' EWA profiles reproduce their float32 arithmetic only")
    f = np.float32
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=f)
    shape, n = uv.shape[:-1], uv.size // 2
    dx, dy = derivative_arrays(texture, shape, duv_dx, duv_dy, f)
    chain = texture.mipmaps()
    storage = chain.storage(chain.num_levels, precision, device)
    bias = effective_bias(sampler.profile, sampler.lod_bias, True)
    # Measured: llvmpipe 22.3 filters as if TEXTURE_MAX_ANISOTROPY were 16 (its maximum) whatever
    # the sampler says (2, 4 and 8 all match 16, none matches itself); docs/profiles.md.
    max_aniso = 16.0 if sampler.profile.aniso == "llvmpipe" else sampler.max_anisotropy
    params = wp.vec4f(bias, max(sampler.min_lod, 0.0), sampler.max_lod, max_aniso)
    outputs = LookupOutputs(n, precision, device, "fii", stats)
    kernel = softpipe_ewa_kernel(sampler.wrap_u, sampler.wrap_v, stats, sampler.profile.aniso)
    outputs.launch(kernel, n, [
        storage.texels, storage.levels, storage.num_levels - 1, wp.vec2i(texture.width, texture.height),
        *(to_warp(a.reshape(n, 2), wp.vec2f, device) for a in (uv, dx, dy)), params,
        wp.vec4f(*sampler.border_color), to_warp(log2_table(), wp.float32, device),
        to_warp(weight_lut(), wp.float32, device),
    ], device)  # fmt: skip
    return _result(outputs, texture, shape, stats)


# Knobs the cube lookup kernel has no variant for (its filtering is GL's; only λ is profiled).
_CUBE_UNSUPPORTED = ("weight_bits", "mip_fraction_bits", "output_bits", "brilinear", "per_quad_lod")


def profiled_cube_lod(cube, sampler, d: np.ndarray, ddir_dx, ddir_dy, lod, dtype, device):
    """(λbase, stride, bias) of a cube lookup under a non-``spec`` profile (``sampling.sample_cube``).

    Knobs the cube kernel has no variant for (fixed-point weights, brilinear, per-quad LOD) and
    anisotropic cube lookups keep GL's exact behaviour, with a RuntimeWarning, so that scenes with
    mirrors still render under any profile.
    """
    import warp as wp

    from sampling import _validate
    from sampling._buffers import from_warp, output_array, to_warp
    from sampling._launch import parallel_launch
    from sampling.cubeface import check_directions
    from sampling.kernels.profile_cube import profile_cube_lod_kernel
    from sampling.kernels.profile_lod import log2_table
    from sampling.sample import clamped_bias
    from sampling.sample_cube import _lod_base

    prof: Profile = sampler.profile
    on = [k for k in _CUBE_UNSUPPORTED if getattr(prof, k)]
    if on:
        warnings.warn(f"profile {prof.name!r}: cube-map lookups model the LOD knobs only; {', '.join(on)} "
                      "stay exact", RuntimeWarning, stacklevel=3)
    if sampler.max_anisotropy > 1.0 and ddir_dx is not None:
        warnings.warn(f"profile {prof.name!r}: anisotropic cube-map lookups take the exact path",
                      RuntimeWarning, stacklevel=3)
        lam, stride = _lod_base(cube, d, ddir_dx, ddir_dy, lod, dtype, device)
        return lam, stride, clamped_bias(sampler)
    grads = ddir_dx is not None
    bias = effective_bias(prof, sampler.lod_bias, grads)
    if not grads:
        lam, stride = _lod_base(cube, d, None, None, lod, dtype, device)
        return lam, stride, bias
    dx = check_directions(ddir_dx, "ddir_dx", dtype)
    dy = check_directions(ddir_dy, "ddir_dy", dtype)
    _validate.matching_shape(dx, "ddir_dx", d.shape, "direction")
    _validate.matching_shape(dy, "ddir_dy", d.shape, "direction")
    n = d.size // 3
    precision = "float32" if dtype == np.float32 else "float64"
    F = wp.float32 if dtype == np.float32 else wp.float64
    V3 = wp.types.vector(3, F)
    out = output_array((n,), dtype)
    w_out = to_warp(out, F, device)
    kernel = profile_cube_lod_kernel(precision, prof.rho, prof.log2, prof.cube_rho, prof.cube_face_ties)
    inputs = [to_warp(a.reshape(n, 3), V3, device) for a in (d, dx, dy)]
    parallel_launch(kernel, n, [*inputs, cube.size, to_warp(log2_table().astype(dtype), F, device), w_out], device)
    return from_warp(w_out, out), 1, bias
