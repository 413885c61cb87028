"""2D texture lookups: one kernel per sampler configuration (filters, wraps, precision, stats, knobs).

The kernel receives λbase per sample (from ``textureLod``'s lod, or from the LOD pre-pass of
``kernels.lod.lod_kernel``) or computes it from the derivatives in the same pass
(:func:`sample_grad_kernel`), applies bias and clamps, picks magnification or minification,
selects mip levels and filters with the pieces of kernels/gl_filter.py (where the implementation
profiles' knobs are listed). Only the code of the configured filters is compiled in.
"""


import functools

import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.gl_filter import make_gl_filter, make_output_func, make_texel_filter
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.texel import vector_types
from sampling.kernels.types import (
    GL_STATS,
    SAMPLES_PER_THREAD,
    SPEC_KNOBS,
    Filter,
    FilterKnobs,
    MipRounding,
    Precision,
    Wrap,
    kernel_factory,
)


@kernel_factory
def sample_kernel(
    min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool,
    knobs: FilterKnobs = SPEC_KNOBS,
):
    """The lookup kernel of one sampler configuration (``knobs``: a profile's variants; defaults GL's).

    ``sample_2d(tex, params, uv, lod_base, lod_stride, level_in, out, start)`` (records:
    kernels/args.py): uv (N vec2); lod_base, λbase per sample (``lod_stride`` 1) or one for all
    (stride 0); level_in, the LOD pre-pass's levels strided as lod_base, read by
    ``mip_rounding="exponent"`` only (else a length-1 array). Writes out.color, and out.lod,
    out.texels, out.levels with stats. The kernel's ``knobs`` attribute is ``knobs``.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, GL_STATS)
    lod = make_lod_funcs(F)
    gl_filter = make_gl_filter(F, min_filter, mag_filter, wrap_u, wrap_v, knobs)
    finish = make_output_func(F, knobs.output_bits)
    # With one non-mipmap filter for both magnification and minification λ changes nothing: the
    # kernel skips it (lod_base is not read; out.lod gets λ all the same when stats are asked for).
    lod_free = not min_filter.uses_mipmaps and min_filter == mag_filter
    level0 = make_texel_filter(F, min_filter, wrap_u, wrap_v, knobs)
    exponent = knobs.mip_rounding == MipRounding.EXPONENT

    @wp.kernel(enable_backward=False, module="unique")
    def sample_2d(
        tex: args.MipStorage,
        params: args.SamplerParams,
        uv: wp.array(dtype=V2),
        lod_base: wp.array(dtype=F),
        lod_stride: int,
        level_in: wp.array(dtype=wp.int32),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        if wp.static(lod_free and not with_stats):
            c0, n0 = level0(tex.texels, tex.levels, 0, p[0], p[1], params.border)
            out.color[tid] = finish(c0)
            return
        lp = params.lod
        lam = lod.clamp_lod(lod_base[tid * lod_stride], lp[0], lp[1], lp[2])
        d_in = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if wp.static(exponent):
            d_in = level_in[tid * lod_stride]
        c, n, nl = gl_filter(tex.texels, tex.levels, tex.q, p[0], p[1], lam, params.border, d_in)
        out.color[tid] = finish(c)
        write_stats(out, tid, lam, 1, n, nl, 0)

    sample_2d.knobs = knobs  # what a texel trace of this lookup follows (kernels/trace.py)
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


@kernel_factory
def sample_grad_kernel(
    min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool
):
    """The lookup kernel for textureGrad: λ from each sample's derivatives, in the same pass.

    ``sample_2d_grad(tex, params, uv, duv_dx, duv_dy, need, out, start)``: uv and its derivatives
    (N vec2) and ``need`` (one int32). Each thread filters ``SAMPLES_PER_THREAD`` consecutive
    samples (the kernel's ``samples_per_thread``; ``start`` counts such groups). A sample whose λ
    reaches a level beyond the built ones (tex.q, up to params.last_level) raises ``need`` to that
    level with an atomic max, and reads clamped levels; the caller then builds the missing levels
    and launches again, so the result is exact and no level is built that no sample reads.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, GL_STATS)
    lod = make_lod_funcs(F)
    gl_filter = make_gl_filter(F, min_filter, mag_filter, wrap_u, wrap_v)
    needed_level = make_needed_level(F, min_filter)

    K = SAMPLES_PER_THREAD
    LK = wp.types.vector(K, F)

    @wp.func
    def grad_lod(params: args.SamplerParams, dx: V2, dy: V2) -> F:
        lp = params.lod
        return lod.clamp_lod(lod.lod_base(lod.rho(dx, dy, params.size)), lp[0], lp[1], lp[2])

    @wp.func
    def filter_one(tex: args.MipStorage, params: args.SamplerParams, out: args.LookupOutputs, tid: int, p: V2,
                   lam: F):  # fmt: skip
        c, n, nl = gl_filter(tex.texels, tex.levels, tex.q, p[0], p[1], lam, params.border, 0)
        out.color[tid] = c
        write_stats(out, tid, lam, 1, n, nl, 0)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_2d_grad(
        tex: args.MipStorage,
        params: args.SamplerParams,
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        need: wp.array(dtype=wp.int32),
        out: args.LookupOutputs,
        start: int,
    ):
        # K samples per thread, λ of all K first: each λ is a long serial chain (float64 squares,
        # sqrt, log2, clamps, then the level's record), and K independent chains side by side let the
        # core overlap them where one sample at a time left it waiting (bench/simd/trilinear_variants.py).
        base = (wp.tid() + start) * K
        n = uv.shape[0]
        if base + K <= n:
            lams = LK()
            deepest = int(0)  # noqa: UP018 (Warp: a mutable int variable)
            for m in range(wp.static(K)):
                lams[m] = grad_lod(params, duv_dx[base + m], duv_dy[base + m])
                deepest = wp.max(deepest, needed_level(lams[m], params.last_level))
            if deepest > tex.q:
                wp.atomic_max(need, 0, deepest)
            for m in range(wp.static(K)):
                filter_one(tex, params, out, base + m, uv[base + m], lams[m])
        else:
            for tid in range(base, n):
                lam = grad_lod(params, duv_dx[tid], duv_dy[tid])
                d = needed_level(lam, params.last_level)
                if d > tex.q:
                    wp.atomic_max(need, 0, d)
                filter_one(tex, params, out, tid, uv[tid], lam)

    sample_2d_grad.samples_per_thread = K
    return sample_2d_grad
