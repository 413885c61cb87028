"""2D texture lookups: one kernel per (min filter, mag filter, wrap u, wrap v, precision, stats).

The kernel receives λbase per sample (from ``textureLod``'s lod, or from the LOD pre-pass of
``lod_kernel`` for ``textureGrad``), applies bias and clamps, picks magnification or minification,
selects mip levels and filters. Only the code of the configured filters is compiled in.
"""


import functools

import warp as wp

from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.texel import make_texel_funcs, vector_types
from sampling.sampler import Filter, Wrap


def scalar_type(precision: str) -> type:
    """wp.float32 or wp.float64 for ``precision`` "float32" / "float64"."""
    return {"float32": wp.float32, "float64": wp.float64}[precision]


@functools.cache
def lod_kernel(precision: str):
    """λbase = log2 ρ per sample from uv derivatives (the LOD pre-pass).

    Inputs: dx, dy (N vec2), size (W, H) of level 0 as vec2, out (N scalar), start index.
    """
    F = scalar_type(precision)
    V2, _ = vector_types(F)
    lod = make_lod_funcs(F)

    @wp.kernel(enable_backward=False, module="unique")
    def lod_from_grads(
        dx: wp.array(dtype=V2), dy: wp.array(dtype=V2), size: V2, out: wp.array(dtype=F), start: int
    ):
        tid = wp.tid() + start
        out[tid] = lod.lod_base(lod.rho(dx[tid], dy[tid], size))

    return lod_from_grads


@functools.cache
def make_level_filter(F: type, linear: bool, wrap_u: Wrap, wrap_v: Wrap):
    """``filter(texels, levels, k, s, t, border) -> (color, texels_read)`` within mip level k."""
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    V4 = tx.V4
    texel_filter = tx.bilinear if linear else tx.nearest
    taps = 4 if linear else 1

    @wp.func
    def level_filter(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, border: V4):
        return texel_filter(texels, levels[k], s, t, border), taps

    return level_filter


@functools.cache
def make_gl_filter(F: type, min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap):
    """``gl_filter(texels, levels, q, s, t, lam, border) -> (color, texels, levels_touched)``.

    GL 4.6 §8.14: magnification (λ <= 0) filters level 0 with ``mag_filter``; minification uses
    ``min_filter``, choosing and blending mip levels as §8.14.3 says. ``q`` is the last level.
    """
    lod = make_lod_funcs(F)
    mag = make_level_filter(F, mag_filter == Filter.LINEAR, wrap_u, wrap_v)
    minf = make_level_filter(F, min_filter.texel_filter_is_linear, wrap_u, wrap_v)
    V4 = vector_types(F)[1]

    if min_filter.blends_levels:

        @wp.func
        def minify(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, lam: F, border: V4
        ):
            if lam >= F(q):
                c, n = minf(texels, levels, q, s, t, border)
                return c, n, 1
            d1 = int(wp.floor(lam))
            f = lam - F(d1)
            c1, n1 = minf(texels, levels, d1, s, t, border)
            if f == F(0.0):  # the second level has weight 0: GL's sum is the first level alone
                return c1, n1, 1
            c2, n2 = minf(texels, levels, d1 + 1, s, t, border)
            return (F(1.0) - f) * c1 + f * c2, n1 + n2, 2

    elif min_filter.uses_mipmaps:

        @wp.func
        def minify(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, lam: F, border: V4
        ):
            c, n = minf(texels, levels, lod.nearest_level(lam, q), s, t, border)
            return c, n, 1

    else:

        @wp.func
        def minify(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, lam: F, border: V4
        ):
            c, n = minf(texels, levels, 0, s, t, border)
            return c, n, 1

    @wp.func
    def gl_filter(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, lam: F, border: V4
    ):
        if lam <= F(0.0):
            c, n = mag(texels, levels, 0, s, t, border)
            return c, n, 1
        cm, nm, lm = minify(texels, levels, q, s, t, lam, border)
        return cm, nm, lm

    return gl_filter


@functools.cache
def sample_kernel(
    min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool
):
    """The lookup kernel of one sampler configuration.

    Arguments, in order: texels (vec4 array of all built levels), levels (vec3i (offset, w, h) per
    built level), q (last usable level), uv (N vec2), lod_base (λbase array), lod_stride (0 to
    broadcast lod_base[0], 1 for one per sample), lod_params (vec4: clamped bias, min_lod, max_lod,
    unused), border (vec4), out (N vec4), stats arrays lam (N), texels_read (N int32), levels_read
    (N int32) (length 1 and unwritten without stats), start index.
    """
    F = scalar_type(precision)
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    gl_filter = make_gl_filter(F, min_filter, mag_filter, wrap_u, wrap_v)
    # With one non-mipmap filter for both magnification and minification λ changes nothing: the
    # kernel skips it (lod_base is not read; st_lod gets λ all the same when stats are asked for).
    lod_free = not min_filter.uses_mipmaps and min_filter == mag_filter
    level0 = make_level_filter(F, min_filter == Filter.LINEAR, wrap_u, wrap_v)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_2d(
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
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        if wp.static(lod_free and not with_stats):
            c0, n0 = level0(texels, levels, 0, p[0], p[1], border)
            out[tid] = c0
            return
        lam = lod.clamp_lod(lod_base[tid * lod_stride], lod_params[0], lod_params[1], lod_params[2])
        c, n, nl = gl_filter(texels, levels, q, p[0], p[1], lam, border)
        out[tid] = c
        if wp.static(with_stats):
            st_lod[tid] = lam
            st_texels[tid] = n
            st_levels[tid] = nl

    return sample_2d


@functools.cache
def make_needed_level(F: type, min_filter: Filter):
    """``needed_level(lam, q) -> int``: the last mip level GL reads at λ (q the chain's last level)."""
    lod = make_lod_funcs(F)

    if min_filter.blends_levels:

        @wp.func
        def needed_level(lam: F, q: int) -> int:
            if lam <= F(0.0):
                return 0
            if lam >= F(q):
                return q
            d1 = int(wp.floor(lam))
            if lam > F(d1):
                return d1 + 1
            return d1

    elif min_filter.uses_mipmaps:

        @wp.func
        def needed_level(lam: F, q: int) -> int:
            if lam <= F(0.0):
                return 0
            return lod.nearest_level(lam, q)

    else:

        @wp.func
        def needed_level(lam: F, q: int) -> int:
            return 0

    return needed_level


@functools.cache
def sample_grad_kernel(
    min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool
):
    """The lookup kernel for textureGrad: λ from each sample's derivatives, in the same pass.

    Arguments as :func:`sample_kernel` but for the λ source: duv_dx, duv_dy (N vec2), size (W, H)
    of level 0, q_chain (the full chain's last level) replace lod_base and lod_stride, and after
    the stats arrays ``need`` (one int32): a sample whose λ reaches a level beyond the built ones
    (q) raises it to that level with an atomic max, and reads clamped levels; the caller then
    builds the missing levels and launches again, so the result is exact and no level is built
    that no sample reads.
    """
    F = scalar_type(precision)
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    gl_filter = make_gl_filter(F, min_filter, mag_filter, wrap_u, wrap_v)
    needed_level = make_needed_level(F, min_filter)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_2d_grad(
        texels: wp.array(dtype=V4),
        levels: wp.array(dtype=wp.vec3i),
        q: int,
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        size: V2,
        q_chain: int,
        lod_params: V4,
        border: V4,
        out: wp.array(dtype=V4),
        st_lod: wp.array(dtype=F),
        st_texels: wp.array(dtype=wp.int32),
        st_levels: wp.array(dtype=wp.int32),
        need: wp.array(dtype=wp.int32),
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        lam_base = lod.lod_base(lod.rho(duv_dx[tid], duv_dy[tid], size))
        lam = lod.clamp_lod(lam_base, lod_params[0], lod_params[1], lod_params[2])
        d = needed_level(lam, q_chain)
        if d > q:
            wp.atomic_max(need, 0, d)
        c, n, nl = gl_filter(texels, levels, q, p[0], p[1], lam, border)
        out[tid] = c
        if wp.static(with_stats):
            st_lod[tid] = lam
            st_texels[tid] = n
            st_levels[tid] = nl

    return sample_2d_grad
