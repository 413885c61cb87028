"""Texel traces of stochastic lookups: the texels each estimate actually drew, for the lookup's seed and spp.

The trace kernels take the stochastic lookup kernels' own arguments and run their pieces
(kernels/stochastic.py): ``locate`` (the sample's coordinates and levels), then per estimate k the
same ``draws`` (the random numbers of (seed, sample or pixel, k) and the grid texel drawn per level),
and the texel source's ``site`` for the texel a drawn grid texel reads (a 2D texture's wraps, the
border as −1 or the size; a cube face's re-projection). Each drawn texel is one row, weighted 1/spp,
times 1 − f and f where two levels blend, so Σ weight · texel is the lookup's mean of its estimates.
"""

import functools

import warp as wp

from sampling.kernels.args import lookup_args
from sampling.kernels.build import quick_build_options
from sampling.kernels.cube import cube_funcs
from sampling.kernels.noise import estimate_key, make_sample_pixel, stochastic_params
from sampling.kernels.stochastic import make_stochastic_2d, make_stochastic_cube
from sampling.kernels.texel import vector_types
from sampling.kernels.trace import TraceOut, put_row
from sampling.kernels.types import Filter, Precision, Stochastic, Wrap, kernel_factory


@functools.cache
def make_estimate_trace(F: type, draws, site, Src: type):
    """``estimate_trace(levels, d, f, s, t, axes, src, sp, tid, max_texels, rows, r) -> r'``: one sample's rows.

    Estimates in order, each its texel on level d (or d + 1 under ``stochastic_lod``), then, where
    two levels blend, its texel on d + 1.
    """
    V4 = vector_types(F)[1]
    SP = stochastic_params(F)
    sample_pixel = make_sample_pixel(F)

    @wp.func
    def estimate_trace(levels: wp.array(dtype=wp.vec3i), d: int, f: F, s: F, t: F, axes: V4, src: Src, sp: SP,
                       tid: int, max_texels: int, rows: TraceOut, r: int) -> int:  # fmt: skip
        px, py, index = sample_pixel(sp, tid)
        share = wp.float64(1.0) / wp.float64(sp.spp)
        m = r
        for k in range(sp.spp):
            key = estimate_key(sp.seed, index, k)
            lv, lvl, i, j, lv2, lvl2, i2, j2 = draws(levels, d, f, s, t, axes, src, sp, key, px, py, k, max_texels)
            a = site(levels, lv, lvl, i, j, src)
            if lv2 >= 0:
                m = put_row(rows, m, lv, a[0], a[1], a[2], share * wp.float64(F(1.0) - f))
                a2 = site(levels, lv2, lvl2, i2, j2, src)
                m = put_row(rows, m, lv2, a2[0], a2[1], a2[2], share * wp.float64(f))
            else:
                m = put_row(rows, m, lv, a[0], a[1], a[2], share)
        return m

    return estimate_trace


@kernel_factory
def stochastic_trace_kernel(kind: Stochastic, min_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str,
                            stochastic_lod: bool, blue: bool):  # fmt: skip
    """``trace_stochastic(tex, params, sp, uv, lod_base, lod_stride, duv_dx, duv_dy, rows, start)``.

    The arguments of ``stochastic_kernel`` before its outputs; writes ``rows.count[sample]``, the rows
    from ``rows.start[sample]`` on (the lookup's ``texels`` stat).
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    SP = stochastic_params(F)
    pieces = make_stochastic_2d(kind, min_filter, wrap_u, wrap_v, precision, stochastic_lod, blue)
    trace = make_estimate_trace(F, pieces.look.draws, pieces.source.site, V4)

    @wp.kernel(enable_backward=False, module="unique", module_options=quick_build_options())
    def trace_stochastic(tex: args.MipStorage, params: args.SamplerParams, sp: SP, uv: wp.array(dtype=V2),
                         lod_base: wp.array(dtype=F), lod_stride: int, duv_dx: wp.array(dtype=V2),
                         duv_dy: wp.array(dtype=V2), rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        s, t, axes, d, f, lam, pushed = pieces.locate(tex, params, uv, lod_base, lod_stride, duv_dx, duv_dy, tid)
        r0 = rows.start[tid]
        r = trace(tex.levels, d, f, s, t, axes, params.border, sp, tid, params.max_texels, rows, r0)
        rows.count[tid] = r - r0

    return trace_stochastic


@kernel_factory
def stochastic_cube_trace_kernel(kind: Stochastic, min_filter: Filter, seamless: bool, precision: str,
                                 stochastic_lod: bool, blue: bool):  # fmt: skip
    """``trace_cube_stochastic(tex, params, sp, dirs, lod_base, lod_stride, ddx, ddy, rows, start)``.

    The arguments of ``stochastic_cube_kernel`` before its outputs; writes ``rows.count`` (none for
    the zero direction).
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    SP = stochastic_params(F)
    fn = cube_funcs(F)
    pieces = make_stochastic_cube(kind, min_filter, seamless, precision, stochastic_lod, blue)
    trace = make_estimate_trace(F, pieces.look.draws, pieces.source.site, int)

    @wp.kernel(enable_backward=False, module="unique", module_options=quick_build_options())
    def trace_cube_stochastic(tex: args.MipStorage, params: args.SamplerParams, sp: SP, dirs: wp.array(dtype=fn.vec3),
                              lod_base: wp.array(dtype=F), lod_stride: int, ddx: wp.array(dtype=fn.vec3),
                              ddy: wp.array(dtype=fn.vec3), rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        face, s, t, axes, d, f, lam, pushed = pieces.locate(tex, params, dirs, lod_base, lod_stride, ddx, ddy, tid)
        r0 = rows.start[tid]
        r = r0
        if face >= 0:
            r = trace(tex.levels, d, f, s, t, axes, face, sp, tid, params.max_texels, rows, r0)
        rows.count[tid] = r - r0

    return trace_cube_stochastic
