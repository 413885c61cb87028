"""Dispatch of the footprint filters (anisotropic, EWA, SAT) from :func:`sampling.sample`.

``sample()`` hands a lookup here when the sampler asks for anisotropy (``max_anisotropy`` > 1 with
derivatives) or for ``min_filter="ewa"`` / ``"sat"``; the kernels live in ``kernels/aniso.py``,
``kernels/ewa.py`` and ``kernels/sat.py`` and reuse the foundation's texel and LOD pieces.
"""

from __future__ import annotations

import weakref

import numpy as np

from sampling import _validate
from sampling._buffers import to_warp
from sampling.sampler import Filter, Sampler, Wrap

_SAT_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def uses_footprint_filter(sampler: Sampler, has_derivatives: bool) -> bool:
    """True when ``sample()`` must dispatch here instead of the plain GL kernels."""
    if sampler.min_filter in (Filter.EWA, Filter.SAT):
        return True
    return sampler.max_anisotropy > 1.0 and has_derivatives


def sample_footprint(texture, sampler: Sampler, uv, duv_dx, duv_dy, *, stats: bool, precision: str, device):
    """The lookups of :func:`sampling.sample` for the footprint filters (arguments as there).

    Returns:
        colours (N..., C) and, with ``stats``, a ``SampleStats`` (``coarser`` set for EWA).
    """
    import warp as wp

    from sampling.kernels.sample2d import scalar_type
    from sampling.sample import LookupOutputs, SampleStats, clamped_bias, levels_for, lod_base_array

    if duv_dx is None:
        raise ValueError(f"duv_dx: min_filter={sampler.min_filter.name.lower()!r} needs the derivatives")
    dtype = np.float32 if precision == "float32" else np.float64
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=dtype)
    shape = uv.shape[:-1]
    n = uv.size // 2
    dx = _validate.coordinate_array(duv_dx, "duv_dx", last_dim=2, dtype=dtype)
    dy = _validate.coordinate_array(duv_dy, "duv_dy", last_dim=2, dtype=dtype)
    _validate.matching_shape(dx, "duv_dx", uv.shape, "uv")
    _validate.matching_shape(dy, "duv_dy", uv.shape, "uv")
    _validate.texel_scaled(dx, "duv_dx", max(texture.width, texture.height))
    _validate.texel_scaled(dy, "duv_dy", max(texture.width, texture.height))
    F = scalar_type(precision)
    V2, V4 = wp.types.vector(2, F), wp.types.vector(4, F)
    chain = texture.mipmaps()
    bias = clamped_bias(sampler)
    f = sampler.min_filter
    if f == Filter.EWA:
        num_levels = chain.num_levels  # the texel bound may push any lookup to any coarser level
    elif f == Filter.SAT:
        num_levels = 1
    else:  # λ' <= λ: the isotropic λ bounds the levels read
        lam_base, _ = lod_base_array(texture, shape, duv_dx, duv_dy, None, dtype, device)
        num_levels = levels_for(sampler, lam_base, chain.num_levels - 1, dtype)
    outputs = LookupOutputs(n, precision, device, "fiiii" if f == Filter.EWA else "fiii", stats)
    size = V2(float(texture.width), float(texture.height))
    params = V4(bias, sampler.min_lod, sampler.max_lod, sampler.max_anisotropy)
    common = [to_warp(uv.reshape(n, 2), V2, device), to_warp(dx.reshape(n, 2), V2, device),
              to_warp(dy.reshape(n, 2), V2, device), size, params]  # fmt: skip
    if f == Filter.SAT:
        from sampling.kernels.sat import sat_kernel

        table = sat_table(texture, sampler.wrap_u, sampler.wrap_v, device)
        kernel = sat_kernel(sampler.wrap_u, sampler.wrap_v, precision, stats)
        inputs = [table, texture.width, texture.height, *common, wp.vec4d(*sampler.border_color)]
    else:
        storage = chain.storage(num_levels, precision, device)
        head = [storage.texels, storage.levels, storage.num_levels - 1]
        if f == Filter.EWA:
            from sampling.kernels.ewa import ewa_kernel

            kernel = ewa_kernel(sampler.wrap_u, sampler.wrap_v, precision, stats)
            inputs = [*head, *common, sampler.ewa_max_texels, V4(*sampler.border_color)]
        else:
            from sampling.kernels.aniso import aniso_kernel

            kernel = aniso_kernel(
                sampler.anisotropy, f, sampler.mag_filter, sampler.wrap_u, sampler.wrap_v, precision, stats
            )
            inputs = [*head, *common, V4(*sampler.border_color)]
    outputs.launch(kernel, n, inputs, device)
    colours = outputs.colours(texture, shape)
    if not stats:
        return colours
    lam, probes, texels, levels, *coarser = outputs.stats
    return colours, SampleStats(
        lod=lam.reshape(shape).astype(np.float32),
        probes=probes.reshape(shape),
        texels=texels.reshape(shape),
        levels=levels.reshape(shape),
        coarser=coarser[0].reshape(shape) if coarser else None,
    )


def sat_table(texture, wrap_u: Wrap, wrap_v: Wrap, device):
    """The float64 summed-area table of level 0 (cached per texture, wrap family and device).

    Mirror modes use the mirrored 2W (2H) tile, so one period of the extended texture is a table.
    Shape (Ht + 1, Wt + 1) of vec4d, S[j, i] = sum of texels [0, i) x [0, j) (RGBA, padded).
    """
    import warp as wp

    mirror_u = wrap_u in (Wrap.MIRRORED_REPEAT, Wrap.MIRROR_CLAMP_TO_EDGE)
    mirror_v = wrap_v in (Wrap.MIRRORED_REPEAT, Wrap.MIRROR_CLAMP_TO_EDGE)
    key = (mirror_u, mirror_v, str(device))
    cache = _SAT_CACHE.setdefault(texture, {})
    if key not in cache:
        data = build_sat(texture.data, mirror_u, mirror_v)
        cache[key] = wp.array(data.reshape(-1, 4), dtype=wp.vec4d, device=device)
    return cache[key]


def build_sat(level0: np.ndarray, mirror_u: bool = False, mirror_v: bool = False) -> np.ndarray:
    """Summed-area table (Crow 1984) in float64 with a zero first row and column: (Ht+1, Wt+1, 4)."""
    h, w, c = level0.shape
    rgba = np.zeros((h, w, 4))
    rgba[..., 3] = 1.0
    rgba[..., :c] = level0
    if mirror_u:
        rgba = np.concatenate([rgba, rgba[:, ::-1]], axis=1)
    if mirror_v:
        rgba = np.concatenate([rgba, rgba[::-1]], axis=0)
    table = np.zeros((rgba.shape[0] + 1, rgba.shape[1] + 1, 4))
    table[1:, 1:] = rgba.cumsum(axis=0).cumsum(axis=1)
    return table
