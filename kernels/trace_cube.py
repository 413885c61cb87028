"""Texel traces of cube-map lookups: the rows (level, face, x, y, weight) their filters and probes read.

As kernels/trace.py for 2D lookups: the face selection, level choice and (seamless) texel sites
come from the same ``@wp.func`` pieces the cube lookups filter with (kernels/cube.py,
kernels/cube_fetch.py, kernels/gl_filter.py), so a trace is the lookup's, not a second model of it.
"""

import functools

import warp as wp

from sampling.kernels.args import lookup_args
from sampling.kernels.build import quick_build_options
from sampling.kernels.cube import cube_funcs
from sampling.kernels.cube_fetch import make_cube_sites
from sampling.kernels.cube_sample import make_cube_aniso_plan
from sampling.kernels.cubic import make_cubic_axis
from sampling.kernels.gl_filter import make_minify_levels
from sampling.kernels.texel import make_coord_func
from sampling.kernels.trace import (
    MIP_FILTERS,
    TEXEL_FILTERS,
    TraceOut,
    filter_codes,
    make_filter_choice_trace,
    make_scheme_choice_weights,
    put_row,
)
from sampling.kernels.types import Anisotropy, CubeCorner, CubeFaceTies, Filter, Precision, kernel_factory


@functools.cache
def make_put_sites(F: type, seamless: bool, corner: str = CubeCorner.MEAN, reach: int = 1):
    """``put_sites(levels, k, face, i, j, weight, rows, r) -> r'``: the rows of one tap's texel sites.

    The sites of ``make_cube_sites`` (kernels/cube_fetch.py) with ``reach``, each of the n texels
    a seamless corner reads getting weight / n (a third each; ``corner="across_s"`` reads one).
    """
    sites = make_cube_sites(seamless, corner, reach)

    @wp.func
    def put_sites(levels: wp.array(dtype=wp.vec3i), k: int, face: int, i: int, j: int, weight: F, rows: TraceOut,
                  r: int) -> int:  # fmt: skip
        n, a0, a1, a2 = sites(levels, k, face, i, j)
        w = weight / F(n)
        for m in range(n):
            a = a0
            if m == 1:
                a = a1
            if m == 2:
                a = a2
            put_row(rows, r + m, k, a[0], a[1], a[2], w)
        return r + n

    return put_sites


@functools.cache
def make_cube_level_trace(F: type, linear: bool, seamless: bool, corner: str = CubeCorner.MEAN):
    """``level_trace(levels, k, face, s, t, weight, rows, r) -> r'``: a cube level filter's rows.

    The taps of ``make_cube_level_filter`` (kernels/cube_fetch.py), each the rows of :func:`make_put_sites`.
    """
    texel_coord = make_coord_func(F)
    put_sites = make_put_sites(F, seamless, corner)

    half = 0.5 if linear else 0.0  # GL's u − 1/2 for LINEAR

    @wp.func
    def level_trace(levels: wp.array(dtype=wp.vec3i), k: int, face: int, s: F, t: F, weight: F, rows: TraceOut,
                    r: int) -> int:  # fmt: skip
        size = levels[6 * k + face][1]
        i0, a = texel_coord(s, size, F(half))
        j0, b = texel_coord(t, size, F(half))
        if wp.static(linear):
            one = F(1.0)
            r1 = put_sites(levels, k, face, i0, j0, weight * ((one - a) * (one - b)), rows, r)
            r2 = put_sites(levels, k, face, i0 + 1, j0, weight * (a * (one - b)), rows, r1)
            r3 = put_sites(levels, k, face, i0, j0 + 1, weight * ((one - a) * b), rows, r2)
            return put_sites(levels, k, face, i0 + 1, j0 + 1, weight * (a * b), rows, r3)
        return put_sites(levels, k, face, wp.min(i0, size - 1), wp.min(j0, size - 1), weight, rows, r)

    return level_trace


@functools.cache
def make_cube_texel_trace(F: type, f: Filter, seamless: bool, corner: str = CubeCorner.MEAN):
    """``level_trace(levels, k, face, s, t, weight, rows, r) -> r'``: the rows filter ``f`` reads on a face.

    As ``make_cube_texel_filter`` (kernels/cube_fetch.py) filters: GL's NEAREST or LINEAR
    (:func:`make_cube_level_trace`), or the 4x4 cubic taps of ``make_cubic_axis``, each the rows of
    :func:`make_put_sites` with the lookup's reach of two texels.
    """
    if not f.texel_filter_is_cubic:
        return make_cube_level_trace(F, f.texel_filter_is_linear, seamless, corner)
    axis = make_cubic_axis(F, f.is_bspline)
    put_sites = make_put_sites(F, seamless, corner, 2)

    @wp.func
    def cube_cubic_level_trace(levels: wp.array(dtype=wp.vec3i), k: int, face: int, s: F, t: F, weight: F,
                               rows: TraceOut, r: int) -> int:  # fmt: skip
        size = levels[6 * k + face][1]
        i0, wu = axis(s, size)
        j0, wv = axis(t, size)
        m = r
        for dj in range(4):
            for di in range(4):
                m = put_sites(levels, k, face, i0 + di, j0 + dj, weight * (wv[dj] * wu[di]), rows, m)
        return m

    return cube_cubic_level_trace


def cube_filter_choice_trace(F: type, seamless: bool, corner: str = CubeCorner.MEAN):
    """:func:`~sampling.kernels.trace.make_filter_choice_trace` of the cube level traces and GL's level choices."""
    texel_traces = tuple(make_cube_texel_trace(F, f, seamless, corner) for f in TEXEL_FILTERS)
    return make_filter_choice_trace(F, texel_traces, tuple(make_minify_levels(F, f) for f in MIP_FILTERS))


@kernel_factory
def cube_trace_kernel(seamless: bool, precision: str, corner: str = CubeCorner.MEAN,
                      face_ties: str = CubeFaceTies.ZYX):  # fmt: skip
    """``trace_cube(tex, dirs, lam, filters, rows, start)``: the rows of GL's filters on a cube map.

    As ``cube_sample_kernel`` with the same ``corner`` and ``face_ties`` knobs: the face and (s, t)
    of each direction, then the levels of ``make_minify_levels`` at λ (the lookup's ``lod`` stat),
    with the lookup's min and mag filters given at run time (``filters``:
    :func:`~sampling.kernels.trace.filter_codes`); writes ``rows.count[sample]``, the rows it wrote
    from ``rows.start[sample]`` on (none for the zero direction).
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    fn = cube_funcs(F)
    probe_trace = cube_filter_choice_trace(F, seamless, corner)
    cube_face = fn.cube_face_xyz if face_ties == CubeFaceTies.XYZ else fn.cube_face

    @wp.kernel(enable_backward=False, module="unique", module_options=quick_build_options())
    def trace_cube(tex: args.MipStorage, dirs: wp.array(dtype=fn.vec3), lam: wp.array(dtype=F), filters: wp.vec3i,
                   rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        r0 = rows.start[tid]
        r = r0
        d = dirs[tid]
        face = cube_face(d)
        if face >= 0:
            s, t, ama = fn.face_st(face, d)
            if wp.isfinite(s) and wp.isfinite(t):
                r = probe_trace(tex.levels, tex.q, face, s, t, lam[tid], 0, F(1.0), rows, r, filters)
        rows.count[tid] = r - r0

    return trace_cube


@functools.cache
def make_scheme_choice_cube_plan(precision: str):
    """``plan(scheme, params, face, d, ddx, ddy)``: ``make_cube_aniso_plan``'s plan of the ``Anisotropy`` ``scheme``."""
    F = Precision(precision).warp
    args = lookup_args(F)
    fn = cube_funcs(F)
    gl, vulkan, ellipse, feline, ewa_probes = (make_cube_aniso_plan(a, precision).plan for a in Anisotropy)

    @wp.func
    def plan(scheme: int, params: args.SamplerParams, face: int, d: fn.vec3, ddx: fn.vec3, ddy: fn.vec3):
        if scheme == 1:  # Anisotropy.VULKAN
            return vulkan(params, face, d, ddx, ddy)
        if scheme == 2:  # Anisotropy.ELLIPSE
            return ellipse(params, face, d, ddx, ddy)
        if scheme == 3:  # Anisotropy.FELINE
            return feline(params, face, d, ddx, ddy)
        if scheme == 4:  # Anisotropy.EWA_PROBES
            return ewa_probes(params, face, d, ddx, ddy)
        return gl(params, face, d, ddx, ddy)

    return plan


@kernel_factory
def cube_aniso_trace_kernel(min_filter: Filter, mag_filter: Filter, seamless: bool, precision: str):
    """``trace_cube_aniso(tex, params, dirs, ddx, ddy, scheme, rows, start)``: anisotropic cube lookups' rows.

    The arguments of ``cube_aniso_kernel`` before its outputs, then its scheme (an ``Anisotropy``
    value); the scheme's plan and the probe sites from the same
    :func:`~sampling.kernels.cube_sample.make_cube_aniso_plan`, each probe weighted 1/N (the
    weighted schemes: its ``make_probe_weight`` weight over their sum). Writes ``rows.count``. As
    ``aniso_trace_kernel`` (kernels/trace.py): the filters are constants, the scheme an argument.
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    fn = cube_funcs(F)
    plan = make_scheme_choice_cube_plan(precision)
    probe_site = make_cube_aniso_plan(Anisotropy.GL, precision).probe_site  # the same for every scheme
    probes = make_scheme_choice_weights(F)
    probe_trace = cube_filter_choice_trace(F, seamless)
    mag_code, min_code, mip_code = filter_codes(min_filter, mag_filter)

    @wp.kernel(enable_backward=False, module="unique", module_options=quick_build_options())
    def trace_cube_aniso(tex: args.MipStorage, params: args.SamplerParams, dirs: wp.array(dtype=fn.vec3),
                         ddx: wp.array(dtype=fn.vec3), ddy: wp.array(dtype=fn.vec3), scheme: int, rows: TraceOut,
                         start: int):  # fmt: skip
        tid = wp.tid() + start
        filters = wp.vec3i(wp.static(mag_code), wp.static(min_code), wp.static(mip_code))
        r0 = rows.start[tid]
        r = r0
        d = dirs[tid]
        face = fn.cube_face(d)
        if face >= 0:
            s, t, lam, n, axis, g = plan(scheme, params, face, d, ddx[tid], ddy[tid])
            if wp.isfinite(s) and wp.isfinite(t):
                if n == 1:
                    r = probe_trace(tex.levels, tex.q, face, s, t, lam, 0, F(1.0), rows, r, filters)
                else:
                    weight_sum = probes.weight_sum(scheme, n, g)
                    for i in range(1, n + 1):
                        offset, w = probes.offset(scheme, i, n, g)
                        pf, ps, pt = probe_site(face, s, t, offset, axis)
                        r = probe_trace(tex.levels, tex.q, pf, ps, pt, lam, 0, F(w / weight_sum), rows, r, filters)
        rows.count[tid] = r - r0

    return trace_cube_aniso
