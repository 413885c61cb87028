"""Texel traces of 2D lookups (GL's and the cubic filters, profiles, probes): the rows (level, x, y, weight) read.

The GL trace kernel takes each sample's λ (after bias and clamps, from the lookup's own stats) and
the anisotropic one the lookup kernel's own arguments, and both take the levels, texels and
weights from the same ``@wp.func`` pieces the lookups filter with:
:func:`~sampling.kernels.gl_filter.make_minify_levels` for the levels and
:func:`~sampling.kernels.gl_filter.make_level_taps` for the texels and weights (both with a
profile's knobs), ``make_aniso_probes`` (kernels/aniso.py) for the probes; so a trace is the
lookup's, not a second model of it. Each sample writes its rows from ``rows.start[sample]`` on,
as many as the lookup's ``texels`` stat counted.
"""

import functools
from types import SimpleNamespace
from typing import Any

import warp as wp

from sampling.kernels.aniso import make_aniso_probes
from sampling.kernels.args import lookup_args
from sampling.kernels.build import quick_build_options
from sampling.kernels.cubic import make_cubic_axis
from sampling.kernels.gl_filter import make_level_taps, make_minify_levels
from sampling.kernels.texel import make_texel_funcs, vector_types
from sampling.kernels.types import (
    SPEC_KNOBS,
    Anisotropy,
    Coords,
    Filter,
    FilterKnobs,
    MipRounding,
    Precision,
    Wrap,
    kernel_factory,
)
from sampling.kernels.weighted_probes import make_probe_weight


@wp.struct
class TraceOut:
    """Where a trace kernel writes: per sample its first row and row count; per row level, x, y, face, weight.

    The GL and probe kernels of 2D lookups write no count (their rows are the lookup's texel count).
    """

    start: wp.array(dtype=wp.int32)
    count: wp.array(dtype=wp.int32)
    level: wp.array(dtype=wp.int32)
    x: wp.array(dtype=wp.int32)
    y: wp.array(dtype=wp.int32)
    face: wp.array(dtype=wp.int32)
    weight: wp.array(dtype=wp.float32)


@wp.func
def put_row(rows: TraceOut, r: int, level: int, face: int, x: int, y: int, weight: Any) -> int:
    """Writes row r, its weight rounded to float32; returns the next row."""
    rows.level[r] = level
    rows.face[r] = face
    rows.x[r] = x
    rows.y[r] = y
    rows.weight[r] = wp.float32(weight)
    return r + 1


@functools.cache
def make_level_trace(F: type, linear: bool, wrap_u: Wrap, wrap_v: Wrap, weight_bits: int = 0,
                     coords: Coords = Coords.EXACT):  # fmt: skip
    """``level_trace(levels, k, face, s, t, weight, rows, r) -> r'``: GL NEAREST or LINEAR's rows in level k.

    Rows r.. get the texels the level filter reads, in its order (bilinear: (i0, j0), (i1, j0),
    (i0, j1), (i1, j1)), each weighted by its filter weight times ``weight``; returns the next row.
    The taps are the level filter's own (``make_level_taps``, with a profile's weight rounding and
    texel-coordinate knobs). ``face`` is 0: the 2D traces share the cube traces' signature.
    """
    taps = make_level_taps(F, linear, wrap_u, wrap_v, weight_bits, coords)

    if linear:

        @wp.func
        def level_trace(levels: wp.array(dtype=wp.vec3i), k: int, face: int, s: F, t: F, weight: F, rows: TraceOut,
                        r: int) -> int:  # fmt: skip
            i0, i1, j0, j1, a, b = taps(levels[k], s, t)
            one = F(1.0)
            r1 = put_row(rows, r, k, face, i0, j0, weight * ((one - a) * (one - b)))
            r2 = put_row(rows, r1, k, face, i1, j0, weight * (a * (one - b)))
            r3 = put_row(rows, r2, k, face, i0, j1, weight * ((one - a) * b))
            return put_row(rows, r3, k, face, i1, j1, weight * (a * b))

    else:

        @wp.func
        def level_trace(levels: wp.array(dtype=wp.vec3i), k: int, face: int, s: F, t: F, weight: F, rows: TraceOut,
                        r: int) -> int:  # fmt: skip
            i, j = taps(levels[k], s, t)
            return put_row(rows, r, k, face, i, j, weight)

    return level_trace


@functools.cache
def make_texel_trace(F: type, f: Filter, wrap_u: Wrap, wrap_v: Wrap, knobs: FilterKnobs = SPEC_KNOBS):
    """``level_trace(levels, k, face, s, t, weight, rows, r) -> r'``: the rows filter ``f`` reads in level k.

    As ``make_texel_filter`` (kernels/gl_filter.py) filters: GL's NEAREST or LINEAR
    (:func:`make_level_trace`), or the 4x4 cubic taps of ``make_cubic_axis`` (kernels/cubic.py;
    α rounded by a profile's ``weight_bits``) in the lookup's order, t outer, s inner.
    """
    if not f.texel_filter_is_cubic:
        return make_level_trace(F, f.texel_filter_is_linear, wrap_u, wrap_v, knobs.weight_bits, knobs.coords)
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    axis = make_cubic_axis(F, f.is_bspline, knobs.weight_bits)

    @wp.func
    def cubic_level_trace(levels: wp.array(dtype=wp.vec3i), k: int, face: int, s: F, t: F, weight: F,
                          rows: TraceOut, r: int) -> int:  # fmt: skip
        lvl = levels[k]
        i0, wu = axis(tx.reduce_u(s), lvl[1])
        j0, wv = axis(tx.reduce_v(t), lvl[2])
        m = r
        for dj in range(4):
            j = tx.wrap_v(j0 + dj, lvl[2])
            for di in range(4):
                m = put_row(rows, m, k, face, tx.wrap_u(i0 + di, lvl[1]), j, weight * (wv[dj] * wu[di]))
        return m

    return cubic_level_trace


# What the traces of GL's and the cubic filters choose at run time (:func:`filter_codes`): the
# texel filter within a level, and how minification picks its levels.
TEXEL_NEAREST, TEXEL_LINEAR, TEXEL_CATMULL_ROM, TEXEL_BSPLINE = 0, 1, 2, 3
MIP_NONE, MIP_NEAREST, MIP_LINEAR = 0, 1, 2
# A filter of each texel filter and of each level choice, whose pieces the run-time traces branch between.
TEXEL_FILTERS = (Filter.NEAREST, Filter.LINEAR, Filter.CUBIC, Filter.BSPLINE)
MIP_FILTERS = (Filter.NEAREST, Filter.NEAREST_MIPMAP_NEAREST, Filter.NEAREST_MIPMAP_LINEAR)


def filter_codes(min_filter: Filter, mag_filter: Filter) -> tuple[int, int, int]:
    """(mag's texel filter, min's texel filter, min's level choice): the ``filters`` argument of the GL traces.

    The texel filters are ``TEXEL_*`` (NEAREST; LINEAR and LINEAR_MIPMAP_*; the Catmull-Rom and the
    B-spline filters), the level choice ``MIP_*`` (level 0; the nearest level; two levels blended).
    """

    def texel(f: Filter) -> int:
        if f.texel_filter_is_cubic:
            return TEXEL_BSPLINE if f.is_bspline else TEXEL_CATMULL_ROM
        return TEXEL_LINEAR if f.texel_filter_is_linear else TEXEL_NEAREST

    mip = MIP_LINEAR if min_filter.blends_levels else MIP_NEAREST if min_filter.uses_mipmaps else MIP_NONE
    return texel(Filter(mag_filter)), texel(Filter(min_filter)), mip


def make_filter_choice_trace(F: type, texel_traces: tuple, minify: tuple):
    """``probe_trace(levels, q, face, s, t, lam, level_in, weight, rows, r, filters) -> r'``: one probe's rows.

    GL 4.6 §8.14, as ``make_mip_filter`` (kernels/gl_filter.py) and ``make_cube_probe``
    (kernels/cube_fetch.py) filter: magnification (λ <= 0) reads level 0 with the mag filter's level
    trace, minification the levels the min filter's level choice picks (``level_in``: the pre-pass's
    level, for ``mip_rounding="exponent"``) with its level trace, blended by f (weights 1 − f, f).
    The filters are ``filters`` (a vec3i of :func:`filter_codes`), chosen at run time:
    ``texel_traces`` are the level traces of ``TEXEL_FILTERS``, ``minify`` the ``minify_levels`` of
    ``MIP_FILTERS``, each the very piece the lookup filters with. A trace is never timed, and one
    kernel for every filter is one module to build instead of one per filter pair.
    """
    near, linear, catmull_rom, bspline = texel_traces
    level0, nearest_level, two_levels = minify

    @wp.func
    def texel_trace(code: int, levels: wp.array(dtype=wp.vec3i), k: int, face: int, s: F, t: F, weight: F,
                    rows: TraceOut, r: int) -> int:  # fmt: skip
        if code == 1:  # TEXEL_LINEAR
            return linear(levels, k, face, s, t, weight, rows, r)
        if code == 2:  # TEXEL_CATMULL_ROM
            return catmull_rom(levels, k, face, s, t, weight, rows, r)
        if code == 3:  # TEXEL_BSPLINE
            return bspline(levels, k, face, s, t, weight, rows, r)
        return near(levels, k, face, s, t, weight, rows, r)

    @wp.func
    def minify_levels(mode: int, lam: F, q: int, level_in: int):
        if mode == 2:  # MIP_LINEAR
            return two_levels(lam, q, level_in)
        if mode == 1:  # MIP_NEAREST
            return nearest_level(lam, q, level_in)
        return level0(lam, q, level_in)

    @wp.func
    def probe_trace(levels: wp.array(dtype=wp.vec3i), q: int, face: int, s: F, t: F, lam: F, level_in: int,
                    weight: F, rows: TraceOut, r: int, filters: wp.vec3i) -> int:  # fmt: skip
        if lam <= F(0.0):
            return texel_trace(filters[0], levels, 0, face, s, t, weight, rows, r)
        k1, k2, f = minify_levels(filters[2], lam, q, level_in)
        if k2 < 0:
            return texel_trace(filters[1], levels, k1, face, s, t, weight, rows, r)
        r1 = texel_trace(filters[1], levels, k1, face, s, t, weight * (F(1.0) - f), rows, r)
        return texel_trace(filters[1], levels, k2, face, s, t, weight * f, rows, r1)

    return probe_trace


@kernel_factory
def trace_kernel(wrap_u: Wrap, wrap_v: Wrap, precision: str, knobs: FilterKnobs = SPEC_KNOBS):
    """``trace_2d(tex, uv, lam, level_in, filters, rows, start)``: the rows of GL's lookups and the cubic filters'.

    ``lam`` is each sample's λ after bias and clamps (the lookup's ``lod`` stat); ``filters`` the
    lookup's min and mag filters as :func:`filter_codes` (a vec3i); ``knobs`` the lookup kernel's (a
    profile's mip rounding, weight and fraction bits, brilinear, coordinates); ``level_in`` the LOD
    pre-pass's level per sample, read by ``mip_rounding="exponent"`` only (else a length-1 array).
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    gl_trace = gl_filter_choice_trace(F, wrap_u, wrap_v, knobs)
    exponent = knobs.mip_rounding == MipRounding.EXPONENT

    @wp.kernel(enable_backward=False, module="unique", module_options=quick_build_options())
    def trace_2d(tex: args.MipStorage, uv: wp.array(dtype=V2), lam: wp.array(dtype=F),
                 level_in: wp.array(dtype=wp.int32), filters: wp.vec3i, rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        p = uv[tid]
        d_in = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if wp.static(exponent):
            d_in = level_in[tid]
        gl_trace(tex.levels, tex.q, 0, p[0], p[1], lam[tid], d_in, F(1.0), rows, rows.start[tid], filters)

    return trace_2d


@functools.cache
def make_probe_weights(F: type, weighted: bool) -> SimpleNamespace:
    """The anisotropic lookups' probes, as they place and normalise them.

    Returns a namespace of:
        offset(i, n, g) -> (offset, weight): probe i (1..n). Equal weights: i/(n + 1) − 1/2 of the
            axis (the lookups' ``F(i) * inv - F(0.5)``, rounded alike), weight 1; the weighted
            schemes: ``make_probe_weight``'s offset and weight of probe i − 1.
        weight_sum(n, g) -> float64: what the lookups divide their probe sum by: N for equal
            weights, the weighted schemes' Σ of their N weights (the lookups sum them as they
            filter, a trace needs the sum before its first row).
    """
    probe_weight = make_probe_weight(F)

    @wp.func
    def offset(i: int, n: int, g: wp.float64):
        if wp.static(weighted):
            return probe_weight(i - 1, n, g)
        return F(i) * (F(1.0) / F(n + 1)) - F(0.5), wp.float64(1.0)

    @wp.func
    def weight_sum(n: int, g: wp.float64) -> wp.float64:
        total = wp.float64(n)
        if wp.static(weighted):
            total = wp.float64(0.0)
            for i in range(n):
                o, w = probe_weight(i, n, g)
                total += w
        return total

    return SimpleNamespace(offset=offset, weight_sum=weight_sum)


@functools.cache
def make_scheme_choice_probes(wrap_u: Wrap, wrap_v: Wrap, precision: str) -> SimpleNamespace:
    """The anisotropic lookups' probe plans and weights with the scheme chosen at run time.

    Returns a namespace of ``aniso_probes(scheme, params, uv, dx, dy)`` (``make_aniso_probes`` of
    the ``Anisotropy`` value ``scheme``), ``offset(scheme, i, n, g)`` and ``weight_sum(scheme, n,
    g)`` (:func:`make_probe_weights` of its weighting): each scheme's own pieces, picked per launch.
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    gl, vulkan, ellipse, feline, ewa_probes = (make_aniso_probes(a, wrap_u, wrap_v, precision) for a in Anisotropy)

    @wp.func
    def aniso_probes(scheme: int, params: args.SamplerParams, uv: V2, dx: V2, dy: V2):
        if scheme == 1:  # Anisotropy.VULKAN
            return vulkan(params, uv, dx, dy)
        if scheme == 2:  # Anisotropy.ELLIPSE
            return ellipse(params, uv, dx, dy)
        if scheme == 3:  # Anisotropy.FELINE
            return feline(params, uv, dx, dy)
        if scheme == 4:  # Anisotropy.EWA_PROBES
            return ewa_probes(params, uv, dx, dy)
        return gl(params, uv, dx, dy)

    weights = make_scheme_choice_weights(F)
    return SimpleNamespace(aniso_probes=aniso_probes, offset=weights.offset, weight_sum=weights.weight_sum)


@functools.cache
def make_scheme_choice_weights(F: type) -> SimpleNamespace:
    """``offset(scheme, i, n, g)``, ``weight_sum(scheme, n, g)``: :func:`make_probe_weights` by the scheme."""
    equal, weighted = make_probe_weights(F, False), make_probe_weights(F, True)

    @wp.func
    def offset(scheme: int, i: int, n: int, g: wp.float64):
        if scheme >= 3:  # Anisotropy.FELINE, EWA_PROBES: Anisotropy.weighted
            return weighted.offset(i, n, g)
        return equal.offset(i, n, g)

    @wp.func
    def weight_sum(scheme: int, n: int, g: wp.float64) -> wp.float64:
        if scheme >= 3:
            return weighted.weight_sum(n, g)
        return equal.weight_sum(n, g)

    return SimpleNamespace(offset=offset, weight_sum=weight_sum)


def gl_filter_choice_trace(F: type, wrap_u: Wrap, wrap_v: Wrap, knobs: FilterKnobs = SPEC_KNOBS):
    """:func:`make_filter_choice_trace` of the 2D level traces and level choices with ``knobs``."""
    return make_filter_choice_trace(F, tuple(make_texel_trace(F, f, wrap_u, wrap_v, knobs) for f in TEXEL_FILTERS),
                                    tuple(make_minify_levels(F, f, knobs) for f in MIP_FILTERS))  # fmt: skip


@kernel_factory
def aniso_trace_kernel(min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str,
                       knobs: FilterKnobs = SPEC_KNOBS):  # fmt: skip
    """``trace_aniso(tex, params, uv, duv_dx, duv_dy, scheme, rows, start)``: the rows of anisotropic lookups.

    The arguments of ``aniso_kernel`` (kernels/aniso.py) before its outputs, then its scheme (an
    ``Anisotropy`` value); the probes are placed by the scheme's ``make_aniso_probes``, each a GL
    lookup weighted 1/N (the weighted schemes: its ``make_probe_weight`` weight over their sum, as
    the lookup normalises them). ``knobs``: the lookup kernel's (a profile's, on each probe; its
    output rounding is not a weight, so Σ weight·texel is the lookup before it). The min and mag
    filters are constants of the kernel, which the compiler folds into the probe loop (chosen at
    run time there, they made this trace 30-50 % slower); the scheme, chosen once per sample, costs
    nothing measurable at run time.
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    probes = make_scheme_choice_probes(wrap_u, wrap_v, precision)
    gl_trace = gl_filter_choice_trace(F, wrap_u, wrap_v, knobs)
    mag_code, min_code, mip_code = filter_codes(min_filter, mag_filter)

    @wp.kernel(enable_backward=False, module="unique")
    def trace_aniso(tex: args.MipStorage, params: args.SamplerParams, uv: wp.array(dtype=V2),
                    duv_dx: wp.array(dtype=V2), duv_dy: wp.array(dtype=V2), scheme: int, rows: TraceOut,
                    start: int):  # fmt: skip
        tid = wp.tid() + start
        filters = wp.vec3i(wp.static(mag_code), wp.static(min_code), wp.static(mip_code))
        p, lam, n, d, g = probes.aniso_probes(scheme, params, uv[tid], duv_dx[tid], duv_dy[tid])
        weight_sum = probes.weight_sum(scheme, n, g)
        r = rows.start[tid]
        for i in range(1, n + 1):
            offset, w = probes.offset(scheme, i, n, g)
            r = gl_trace(tex.levels, tex.q, 0, p[0] + offset * d[0], p[1] + offset * d[1], lam, 0,
                         F(w / weight_sum), rows, r, filters)  # fmt: skip

    return trace_aniso
