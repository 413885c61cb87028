"""2D lookups of implementation profiles: the foundation's filter with profile variants composed in.

Variants (each chosen when the kernel is built and part of its cache key; docs/profiles.md):

- nearest-mip rounding: ``spec`` ceil(λ + 1/2) − 1, ``half_up`` floor(λ + 1/2) (softpipe, Warp's
  builtin), ``even`` round half to even (llvmpipe's lp_build_iround), ``exponent`` the level the LOD
  pre-pass computed from ρ²'s exponent (llvmpipe without bias or LOD clamps).
- fixed-point filtering: bilinear weights round(w·2^b)/2^b and the mip fraction floor(f·2^b)/2^b,
  output rounded to ``output_bits``-bit unorm.
- texel coordinates (``coords``): ``float32`` forms s·size − 1/2 in float32 on the unreduced s
  under REPEAT, as softpipe does.
- brilinear: levels blend only in a band of width 1/factor around λ = d + 1/2 (llvmpipe's
  lp_build_brilinear_lod); elsewhere one level is read, which is the taps it saves.

Arguments are the foundation's ``sample_2d`` ones (kernels/sample2d.py) plus ``level_in`` (N
int32 exponent levels, length 1 unless ``mip_rounding == "exponent"``) and ``brilinear`` (the
factor, read only with ``brilinear``), before the start index.
"""


import functools

import warp as wp

from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.sample2d import make_level_filter, scalar_type
from sampling.kernels.texel import make_texel_funcs, vector_types
from sampling.profiles import MIP_ROUNDINGS
from sampling.sampler import Filter, Wrap


@functools.cache
def make_axis_coord_func(F: type, wrap: Wrap, coords: str):
    """``axis_coord(s, size, half) -> (i, alpha)`` along one axis under the profile's ``coords``.

    ``"exact"``: the foundation's (s reduced, s·size − half formed in float64). ``"float32"`` under
    REPEAT: softpipe's wrap_linear_repeat / wrap_nearest_repeat, u = s·size − half in float32 on
    the unreduced s; the product is formed in float64 (exact) and rounded once, so no fused
    multiply-add can skip that rounding. |u| >= 2^24 is an integer: reduced modulo size there
    (alpha 0), so the index stays an int32. Other wraps keep the exact arithmetic (softpipe's
    mirror and clamp wraps reduce or clamp first; measured against it).
    """
    tx = make_texel_funcs(F, wrap, wrap)
    texel_coord, reduce_s = tx.texel_coord, tx.reduce_u
    if coords == "exact" or wrap != Wrap.REPEAT:

        @wp.func
        def axis_coord(s: F, size: int, half: F):
            return texel_coord(reduce_s(s), size, half)

        return axis_coord

    @wp.func
    def axis_coord(s: F, size: int, half: F):
        u = wp.float32(wp.float32(wp.float64(s) * wp.float64(size)) - wp.float32(half))
        if not wp.isfinite(u):
            return 0, F(0.0)
        x = wp.float64(u)
        if wp.abs(x) >= wp.float64(16777216.0):
            return int(x - wp.float64(size) * wp.floor(x / wp.float64(size))), F(0.0)
        fx = wp.floor(x)
        return int(fx), F(x - fx)

    return axis_coord


@functools.cache
def make_quantized_level_filter(F: type, linear: bool, wrap_u: Wrap, wrap_v: Wrap, weight_bits: int,
                                coords: str = "exact"):  # fmt: skip
    """As the foundation's level filter, with the profile's weight rounding and coordinates.

    Bilinear weights are rounded to ``weight_bits`` fraction bits (0: exact) and texel coordinates
    formed as ``coords`` says (:func:`make_axis_coord_func`).
    """
    plain = coords == "exact" or Wrap.REPEAT not in (wrap_u, wrap_v)
    if plain and (weight_bits == 0 or not linear):
        return make_level_filter(F, linear, wrap_u, wrap_v)
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    V4 = tx.V4
    wrap_i, wrap_j = tx.wrap_u, tx.wrap_v
    coord_s = make_axis_coord_func(F, wrap_u, coords)
    coord_t = make_axis_coord_func(F, wrap_v, coords)
    scale = float(2**weight_bits)
    rounds = weight_bits > 0

    if not linear:

        @wp.func
        def nearest_filter(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, border: V4
        ):
            lvl = levels[k]
            iu, au = coord_s(s, lvl[1], F(0.0))
            jv, av = coord_t(t, lvl[2], F(0.0))
            return tx.fetch(texels, lvl, wrap_i(iu, lvl[1]), wrap_j(jv, lvl[2]), border), 1

        return nearest_filter

    @wp.func
    def level_filter(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, border: V4):
        lvl = levels[k]
        w = lvl[1]
        h = lvl[2]
        i0, a = coord_s(s, w, F(0.5))
        j0, b = coord_t(t, h, F(0.5))
        if wp.static(rounds):
            # A weight of 1 after rounding moves the whole tap to the next texel, as fixed-point hardware does.
            a = wp.floor(a * F(scale) + F(0.5)) / F(scale)
            b = wp.floor(b * F(scale) + F(0.5)) / F(scale)
        i1 = wrap_i(i0 + 1, w)
        j1 = wrap_j(j0 + 1, h)
        i0 = wrap_i(i0, w)
        j0 = wrap_j(j0, h)
        one = F(1.0)
        c = ((one - a) * (one - b)) * tx.fetch(texels, lvl, i0, j0, border)
        c += (a * (one - b)) * tx.fetch(texels, lvl, i1, j0, border)
        c += ((one - a) * b) * tx.fetch(texels, lvl, i0, j1, border)
        c += (a * b) * tx.fetch(texels, lvl, i1, j1, border)
        return c, 4

    return level_filter


@functools.cache
def make_nearest_level_func(F: type, mip_rounding: str):
    """``nearest_level(lam, q, level_in) -> int`` for one rounding rule (λ > 0 here)."""
    if mip_rounding == "spec":
        spec = make_lod_funcs(F).nearest_level

        @wp.func
        def nearest_level(lam: F, q: int, level_in: int) -> int:
            return spec(lam, q)

    elif mip_rounding in ("half_up", "even"):
        to_even = mip_rounding == "even"

        @wp.func
        def nearest_level(lam: F, q: int, level_in: int) -> int:
            x = wp.min(lam, F(q + 1))
            r = wp.floor(x + F(0.5))
            if wp.static(to_even):
                if r - x == F(0.5) and int(r) % 2 != 0:
                    r -= F(1.0)
            return wp.clamp(int(r), 0, q)

    elif mip_rounding == "exponent":

        @wp.func
        def nearest_level(lam: F, q: int, level_in: int) -> int:
            return wp.clamp(level_in, 0, q)

    else:
        raise ValueError(f"mip_rounding: expected one of {MIP_ROUNDINGS}, got {mip_rounding!r}")
    return nearest_level


@functools.cache
def make_mip_blend_func(F: type, fraction_bits: int, brilinear: bool):
    """``levels(lam, q, factor) -> (d1, f)``: the first level and the weight of level d1 + 1."""
    scale = float(2**fraction_bits)

    @wp.func
    def blend(lam: F, q: int, factor: F):
        x = lam
        if wp.static(brilinear):
            x = lam + ((factor - F(0.5)) / factor - F(0.5))
        if x >= F(q):
            return q, F(0.0)
        d1 = int(wp.floor(x))
        f = x - F(d1)
        if wp.static(brilinear):
            f = wp.max(f * factor + (F(1.0) - factor), F(0.0))
        if wp.static(fraction_bits > 0):
            f = wp.floor(f * F(scale)) / F(scale)
        if d1 < 0:
            return 0, F(0.0)
        return d1, f

    return blend


@functools.cache
def profile_sample_kernel(
    min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool,
    mip_rounding: str = "spec", weight_bits: int = 0, fraction_bits: int = 0, brilinear: bool = False,
    output_bits: int = 0, coords: str = "exact",
):
    """The lookup kernel of one sampler configuration under one set of profile variants."""
    F = scalar_type(precision)
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    mag = make_quantized_level_filter(F, mag_filter == Filter.LINEAR, wrap_u, wrap_v, weight_bits, coords)
    minf = make_quantized_level_filter(F, min_filter.texel_filter_is_linear, wrap_u, wrap_v, weight_bits, coords)
    nearest_level = make_nearest_level_func(F, mip_rounding)
    blend = make_mip_blend_func(F, fraction_bits, brilinear)
    blends, mipmapped = min_filter.blends_levels, min_filter.uses_mipmaps
    out_scale = float(2**output_bits - 1)

    @wp.func
    def minify(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, lam: F,
               border: V4, level_in: int, factor: F):
        if wp.static(blends):
            d1, f = blend(lam, q, factor)
            c1, n1 = minf(texels, levels, d1, s, t, border)
            if f == F(0.0):  # weight 0 for the second level: only one level is read
                return c1, n1, 1
            c2, n2 = minf(texels, levels, wp.min(d1 + 1, q), s, t, border)
            return c1 + f * (c2 - c1), n1 + n2, 2
        d = 0
        if wp.static(mipmapped):
            d = nearest_level(lam, q, level_in)
        c, n = minf(texels, levels, d, s, t, border)
        return c, n, 1

    @wp.kernel(enable_backward=False, module="unique")
    def profile_sample_2d(
        texels: wp.array(dtype=V4),
        levels: wp.array(dtype=wp.vec3i),
        q: int,
        uv: wp.array(dtype=V2),
        lod_base: wp.array(dtype=F),
        lod_stride: int,
        lod_params: V4,
        border: V4,
        out: wp.array(dtype=V4),
        st_lod: wp.array(dtype=F),
        st_texels: wp.array(dtype=wp.int32),
        st_levels: wp.array(dtype=wp.int32),
        level_in: wp.array(dtype=wp.int32),
        factor: F,
        start: int,
    ):
        tid = wp.tid() + start
        lam = lod.clamp_lod(lod_base[tid * lod_stride], lod_params[0], lod_params[1], lod_params[2])
        p = uv[tid]
        li = 0
        if wp.static(mip_rounding == "exponent"):
            li = int(level_in[tid * lod_stride])
        c = V4()
        n = 0
        nl = 1
        if lam <= F(0.0):
            c, n = mag(texels, levels, 0, p[0], p[1], border)
        else:
            c, n, nl = minify(texels, levels, q, p[0], p[1], lam, border, li, factor)
        if wp.static(output_bits > 0):
            for k in range(4):
                c[k] = wp.floor(wp.clamp(c[k], F(0.0), F(1.0)) * F(out_scale) + F(0.5)) / F(out_scale)
        out[tid] = c
        if wp.static(with_stats):
            st_lod[tid] = lam
            st_texels[tid] = n
            st_levels[tid] = nl

    return profile_sample_2d
