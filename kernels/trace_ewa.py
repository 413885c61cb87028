"""Texel traces of the EWA lookups (2D, cube maps, the drivers' EWA): the rows (level, face, x, y, weight) they read.

The trace walks the lookup's own pieces of :func:`~sampling.kernels.ewa.make_ewa_filter`: the
levels and axes (``ewa_levels``), the clipped bounding box (``clipped_box``), the texels inside the
ellipse (``texel_r2`` < 1) and their weights (``texel_weight``), in the lookup's loop order (rows of
the box, then columns), and the texel source's ``site`` (which texel a grid texel reads: wrapped in
2D, re-projected onto its neighbour face on a cube). A row's weight is the texel's EWA weight over
the level's weight sum (the lookup's normalisation) times the level's blend weight, so a sample's
weights sum to 1 and the row count is the lookup's ``texels`` stat (a texel at r² just below 1,
whose weight rounds to 0, is read by the lookup and is a row). The drivers' EWA (softpipe,
llvmpipe) is traced the same way from its own pieces (kernels/profile_ewa.py).
"""

from types import SimpleNamespace

import warp as wp

from sampling.kernels.args import lookup_args
from sampling.kernels.cube import cube_funcs
from sampling.kernels.cube_ewa import make_cube_ewa_source
from sampling.kernels.ewa import make_ewa_box, make_ewa_filter, make_texture_source
from sampling.kernels.profile_ewa import make_driver_ewa
from sampling.kernels.texel import vector_types
from sampling.kernels.trace import TraceOut, make_level_trace, put_row
from sampling.kernels.types import Precision, Wrap, kernel_factory


def make_ewa_trace(F: type, ewa: SimpleNamespace, site, Src: type) -> SimpleNamespace:
    """The EWA trace pieces over one texel source (``ewa``: a :func:`make_ewa_filter` namespace).

    Returns a namespace of:
        level_trace(levels, k, s, t, a, b, src, max_texels, weight, rows, r) -> r': the rows of
            ``ewa_level`` at level k, each weighted by its normalised EWA weight times ``weight``.
        lookup_trace(levels, q, s, t, ax, ay, size, params, max_texels, src, rows, r) -> r': the
            rows of ``ewa_lookup`` (level d, and d + 1 blended by f).
    """
    V2, V4 = vector_types(F)
    if F is not wp.float32:  # a row's raw weight is stored exactly before its scaling only in float32
        raise ValueError(f"precision: EWA traces are float32, got {F.__name__}")

    @wp.func
    def level_trace(levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, a: V2, b: V2, src: Src, max_texels: int,
                    weight: F, rows: TraceOut, r: int) -> int:  # fmt: skip
        lvl, s0, s1, t0, t1, cs, ct, A, B, C = ewa.clipped_box(levels, k, s, t, a, b, src, max_texels)
        # The lookup divides by the float64 weight sum at the end: the rows get their raw weights
        # (float32 values, so stored exactly) and are scaled once the sum is known, as the lookup
        # scales its colour sum; one pass over the box.
        weights = wp.float64(0.0)
        row = r
        for jt in range(t0, t1 + 1):
            dt = F(jt) - ct
            for it in range(s0, s1 + 1):
                r2 = ewa.texel_r2(A, B, C, F(it) - cs, dt)
                if r2 < F(1.0):
                    w = ewa.texel_weight(r2)
                    weights += w
                    at = site(levels, k, lvl, it, jt, src)
                    row = put_row(rows, row, k, at[0], at[1], at[2], w)
        scale = wp.float64(weight) / weights
        for i in range(r, row):
            rows.weight[i] = wp.float32(wp.float64(rows.weight[i]) * scale)
        return row

    @wp.func
    def lookup_trace(levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, ax: V2, ay: V2, size: V2, params: V4,
                     max_texels: int, src: Src, rows: TraceOut, r: int) -> int:  # fmt: skip
        a, b, d, f, first = ewa.ewa_levels(levels, q, s, t, ax, ay, size, params, max_texels, src)
        if f > F(0.0):
            r1 = level_trace(levels, d, s, t, a, b, src, max_texels, F(1.0) - f, rows, r)
            return level_trace(levels, d + 1, s, t, a, b, src, max_texels, f, rows, r1)
        return level_trace(levels, d, s, t, a, b, src, max_texels, F(1.0), rows, r)

    return SimpleNamespace(level_trace=level_trace, lookup_trace=lookup_trace)


@kernel_factory
def ewa_trace_kernel(wrap_u: Wrap, wrap_v: Wrap, precision: str):
    """``trace_ewa(tex, params, uv, duv_dx, duv_dy, rows, start)``: the rows of 2D EWA lookups.

    The arguments of ``ewa_kernel`` (kernels/ewa.py) before its outputs. Writes ``rows.count``.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    source = make_texture_source(F, wrap_u, wrap_v)
    ewa = make_ewa_filter(F, make_ewa_box(F, wrap_u, wrap_v), source.level_entry, source.fetch, V4)
    trace = make_ewa_trace(F, ewa, source.site, V4)

    @wp.kernel(enable_backward=False, module="unique")
    def trace_ewa(tex: args.MipStorage, params: args.SamplerParams, uv: wp.array(dtype=V2),
                  duv_dx: wp.array(dtype=V2), duv_dy: wp.array(dtype=V2), rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        p = uv[tid]
        size = params.size
        r0 = rows.start[tid]
        r = trace.lookup_trace(tex.levels, tex.q, p[0], p[1], wp.cw_mul(duv_dx[tid], size),
                               wp.cw_mul(duv_dy[tid], size), size, params.lod, params.max_texels, params.border,
                               rows, r0)  # fmt: skip
        rows.count[tid] = r - r0

    return trace_ewa


@kernel_factory
def cube_ewa_trace_kernel(seamless: bool, precision: str):
    """``trace_cube_ewa(tex, params, dirs, ddx, ddy, rows, start)``: the rows of cube EWA lookups.

    The arguments of ``cube_ewa_kernel`` (kernels/cube_ewa.py) before its outputs; the ellipse on
    the direction's face, off-face grid texels at their re-projected (or clamped) sites. Writes
    ``rows.count`` (0 for the zero direction).
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    fn = cube_funcs(F)
    source = make_cube_ewa_source(F, seamless)
    ewa = make_ewa_filter(F, make_ewa_box(F, Wrap.CLAMP_TO_EDGE, Wrap.CLAMP_TO_EDGE), source.level_entry, source.fetch,
                          int)  # fmt: skip
    trace = make_ewa_trace(F, ewa, source.site, int)

    @wp.kernel(enable_backward=False, module="unique")
    def trace_cube_ewa(tex: args.MipStorage, params: args.SamplerParams, dirs: wp.array(dtype=fn.vec3),
                       ddx: wp.array(dtype=fn.vec3), ddy: wp.array(dtype=fn.vec3), rows: TraceOut,
                       start: int):  # fmt: skip
        tid = wp.tid() + start
        r0 = rows.start[tid]
        r = r0
        d = dirs[tid]
        face = fn.cube_face(d)
        if face >= 0:
            s, t, ama = fn.face_st(face, d)
            if wp.isfinite(s) and wp.isfinite(t):
                sz = params.size
                ax, ay = fn.face_texel_axes(face, d, ddx[tid], ddy[tid], sz)
                r = trace.lookup_trace(tex.levels, tex.q, s, t, ax, ay, sz, params.lod, params.max_texels, face, rows,
                                       r0)  # fmt: skip
        rows.count[tid] = r - r0

    return trace_cube_ewa


@kernel_factory
def driver_ewa_trace_kernel(wrap_u: Wrap, wrap_v: Wrap, variant: str):
    """``trace_driver_ewa(tex, params, uv, dx, dy, table, lut, rows, start)``: the drivers' EWA rows (float32).

    The arguments of ``softpipe_ewa_kernel`` (kernels/profile_ewa.py) before its outputs, and its
    pieces (:func:`~sampling.kernels.profile_ewa.make_driver_ewa`): λ and the level, the ellipse,
    q along each row as the lookup steps it, the weight table and the NEAREST texel of each grid
    texel; a row weighs LUT[q] over the float32 sum the lookup divides by. The fallbacks read as the
    lookup does: softpipe's NEAREST at the sample point past the last level, and with no texel
    inside the ellipse softpipe's NEAREST or llvmpipe's bilinear there. Writes ``rows.count``.
    """
    F = wp.float32
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    lp = variant == "llvmpipe"
    ewa = make_driver_ewa(wrap_u, wrap_v, variant)
    # The sample point's fallback: llvmpipe's bilinear, softpipe's NEAREST (GL's exact level filters).
    point_rows = make_level_trace(F, lp, wrap_u, wrap_v)

    @wp.kernel(enable_backward=False, module="unique")
    def trace_driver_ewa(tex: args.MipStorage, params: args.SamplerParams, uv: wp.array(dtype=V2),
                         dx: wp.array(dtype=V2), dy: wp.array(dtype=V2), table: wp.array(dtype=F),
                         lut: wp.array(dtype=F), rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        p = uv[tid]
        levels = tex.levels
        q = tex.q
        r0 = rows.start[tid]
        size0 = wp.vec2i(int(params.size[0]), int(params.size[1]))
        lam, level0, dudx, dvdx, dudy, dvdy = ewa.lod(params, dx[tid], dy[tid], table)
        if wp.static(lp):
            level0 = wp.min(level0, q)
        elif level0 >= q:
            rows.count[tid] = point_rows(levels, q, 0, p[0], p[1], F(1.0), rows, r0) - r0
            return
        lvl, A, B, C, ddq, tex_u, tex_v, u0, u1, v0, v1, U, pot_u, pot_v = ewa.ellipse(
            levels, level0, p, dudx, dvdx, dudy, dvdy, size0
        )
        # The lookup's float32 weight sum, added in its order: the rows' weights divide by it.
        den = F(0.0)
        for v in range(v0, v1 + 1):
            qv, dq = ewa.row_q(A, B, C, U, F(v) - tex_v)
            for _u in range(u0, u1 + 1):
                if qv < F(1024.0):
                    den += lut[ewa.lut_index(qv)]
                qv += dq
                dq += ddq
        r = r0
        if den <= F(0.0):
            r = point_rows(levels, level0, 0, p[0], p[1], F(1.0), rows, r0)
        else:
            for v in range(v0, v1 + 1):
                qv, dq = ewa.row_q(A, B, C, U, F(v) - tex_v)
                for u in range(u0, u1 + 1):
                    if qv < F(1024.0):
                        i, j = ewa.texel_site(lvl, u, v, pot_u, pot_v)
                        r = put_row(rows, r, level0, 0, i, j, lut[ewa.lut_index(qv)] / den)
                    qv += dq
                    dq += ddq
        rows.count[tid] = r - r0

    return trace_driver_ewa
