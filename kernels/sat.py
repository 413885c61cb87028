"""Summed-area-table box filter (Crow 1984) over level 0, in float64.

The table S (built in Python, sampling/filtering.py) holds S[j, i] = sum of texels [0, i) x [0, j)
of one tile (level 0, or its mirrored 2W x 2H tile for the mirror modes). Interpolating S bilinearly
between its integer corners is the exact integral of the piecewise-constant (box-reconstructed)
texture from the origin, so the mean over any axis-aligned box [x0, x1] x [y0, y1] (texel units) is

    (S(x1, y1) - S(x0, y1) - S(x1, y0) + S(x0, y0)) / ((x1 - x0) (y1 - y0)).

Wrap modes extend S beyond the tile exactly, axis by axis, as a short linear combination of in-tile
values (repeat: q S(n) + S(r); clamp_to_edge: S(x_c) + e (S(edge + 1) - S(edge)); mirror_clamp: the
mirrored tile's repeat inside [-W, W] and the clamp beyond); clamp_to_border adds
border * (the box's area outside the texture).

The box is the bounding box of the pixel's footprint parallelogram: centre (u W, v H), half-widths
h_u = (|du/dx| + |du/dy|) W / 2 and h_v = (|dv/dx| + |dv/dy|) H / 2, each at least 1/2 (one texel, so
a magnified lookup is the box-of-box tent: bilinear filtering in the interior).
"""


import functools
from types import SimpleNamespace

import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.texel import vector_types
from sampling.kernels.types import FOOTPRINT_STATS, Precision, Wrap, kernel_factory

V4D = wp.vec4d


@functools.cache
def make_axis_terms(wrap: Wrap):
    """The per-axis extension of a tile's cumulative sum G beyond the tile, for one wrap mode.

    Returns a namespace of ``count`` (K) and ``terms(x, n) -> (coef, pos)`` (vec4d each, K entries used) with
    int_0^x g(ext(t)) dt = sum_k coef_k G(pos_k), n the level-0 size along the axis.
    """
    zero = wp.float64(0.0)
    if wrap in (Wrap.REPEAT, Wrap.MIRRORED_REPEAT):
        tile = 2.0 if wrap == Wrap.MIRRORED_REPEAT else 1.0

        @wp.func
        def terms(x: wp.float64, n: int):
            period = wp.float64(tile) * wp.float64(n)
            q = wp.floor(x / period)
            return V4D(q, wp.float64(1.0), zero, zero), V4D(period, x - q * period, zero, zero)

        return SimpleNamespace(count=2, terms=terms)
    if wrap == Wrap.CLAMP_TO_EDGE:

        @wp.func
        def terms(x: wp.float64, n: int):
            xc = wp.clamp(x, zero, wp.float64(n))
            e = x - xc
            edge = wp.float64(0.0)
            if x > zero:
                edge = wp.float64(n - 1)
            return V4D(wp.float64(1.0), e, -e, zero), V4D(xc, edge + wp.float64(1.0), edge, zero)

        return SimpleNamespace(count=3, terms=terms)
    if wrap == Wrap.MIRROR_CLAMP_TO_EDGE:

        @wp.func
        def terms(x: wp.float64, n: int):
            fn = wp.float64(n)
            xc = wp.clamp(x, -fn, fn)
            e = x - xc
            period = wp.float64(2.0) * fn
            q = wp.floor(xc / period)
            # both edges of [-W, W] hold texel W - 1, which the mirrored tile has at W - 1
            return V4D(q, wp.float64(1.0), e, -e), V4D(period, xc - q * period, fn, fn - wp.float64(1.0))

        return SimpleNamespace(count=4, terms=terms)

    @wp.func
    def terms(x: wp.float64, n: int):  # CLAMP_TO_BORDER: the part inside; the kernel adds the rest
        return V4D(wp.float64(1.0), zero, zero, zero), V4D(wp.clamp(x, zero, wp.float64(n)), zero, zero, zero)

    return SimpleNamespace(count=1, terms=terms)


@functools.cache
def make_sat_funcs(wrap_u: Wrap, wrap_v: Wrap, precision: str) -> SimpleNamespace:
    """The SAT lookup's pieces, shared by the lookup kernel and its trace (kernels/trace_sat.py).

    Returns a namespace of the axes' ``terms_u``, ``terms_v`` (:func:`make_axis_terms`) and counts
    ``ku``, ``kv``, the table tile factors ``tile_u``, ``tile_v`` (2 for the mirror modes), and:
        box(params, uv, dx, dy) -> (x0, x1, y0, y1): the footprint's box in level-0 texels.
        table_taps(wt, ht, x, y) -> (i, j, fx, fy): the table entries (i, j) .. (i + 1, j + 1) the
            bilinear interpolation of S at (x, y) reads, and its fractions.
        outside(x, y, pu, pv) -> float64: CLAMP_TO_BORDER's area of [0, x] x [0, y] off the texture
            (pu, pv: the axes' positions), which takes the border colour.
        extended(table, w, h, x, y, border) -> vec4d: S of the wrapped texture at (x, y).
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    f64 = wp.float64
    axis_u, axis_v = make_axis_terms(wrap_u), make_axis_terms(wrap_v)
    ku, terms_u, kv, terms_v = axis_u.count, axis_u.terms, axis_v.count, axis_v.terms
    tile_u = 2 if wrap_u in (Wrap.MIRRORED_REPEAT, Wrap.MIRROR_CLAMP_TO_EDGE) else 1
    tile_v = 2 if wrap_v in (Wrap.MIRRORED_REPEAT, Wrap.MIRROR_CLAMP_TO_EDGE) else 1
    border_u = wrap_u == Wrap.CLAMP_TO_BORDER
    border_v = wrap_v == Wrap.CLAMP_TO_BORDER
    period_u = {Wrap.REPEAT: 1.0, Wrap.MIRRORED_REPEAT: 2.0}.get(wrap_u, 0.0)
    period_v = {Wrap.REPEAT: 1.0, Wrap.MIRRORED_REPEAT: 2.0}.get(wrap_v, 0.0)

    @wp.func
    def table_taps(wt: int, ht: int, x: f64, y: f64):
        i = wp.clamp(int(wp.floor(x)), 0, wt - 1)
        j = wp.clamp(int(wp.floor(y)), 0, ht - 1)
        return i, j, x - f64(i), y - f64(j)

    @wp.func
    def table_at(table: wp.array(dtype=V4D), wt: int, ht: int, x: f64, y: f64) -> V4D:
        i, j, fx, fy = table_taps(wt, ht, x, y)
        row = wt + 1
        s00 = table[j * row + i]
        s10 = table[j * row + i + 1]
        s01 = table[(j + 1) * row + i]
        s11 = table[(j + 1) * row + i + 1]
        one = f64(1.0)
        return (one - fx) * (one - fy) * s00 + fx * (one - fy) * s10 + (one - fx) * fy * s01 + fx * fy * s11

    @wp.func
    def outside(x: f64, y: f64, pu: V4D, pv: V4D) -> f64:
        xin = x
        yin = y
        if wp.static(border_u):
            xin = pu[0]
        if wp.static(border_v):
            yin = pv[0]
        return x * y - xin * yin

    @wp.func
    def extended(table: wp.array(dtype=V4D), w: int, h: int, x: f64, y: f64, border: V4D) -> V4D:
        cu, pu = terms_u(x, w)
        cv, pv = terms_v(y, h)
        total = V4D()
        for a in range(wp.static(ku)):
            for b in range(wp.static(kv)):
                total += (cu[a] * cv[b]) * table_at(table, w * tile_u, h * tile_v, pu[a], pv[b])
        if wp.static(border_u or border_v):
            total += outside(x, y, pu, pv) * border
        return total

    @wp.func
    def box(params: args.SamplerParams, uv: V2, dx: V2, dy: V2):
        width = int(params.size[0])
        height = int(params.size[1])
        s = f64(uv[0])
        t = f64(uv[1])
        if wp.static(period_u > 0.0):  # whole periods change nothing: keep the coordinates small
            s = s - f64(period_u) * wp.floor(s / f64(period_u))
        if wp.static(period_v > 0.0):
            t = t - f64(period_v) * wp.floor(t / f64(period_v))
        fw = f64(width)
        fh = f64(height)
        hu = wp.max(f64(0.5) * (wp.abs(f64(dx[0])) + wp.abs(f64(dy[0]))) * fw, f64(0.5))
        hv = wp.max(f64(0.5) * (wp.abs(f64(dx[1])) + wp.abs(f64(dy[1]))) * fh, f64(0.5))
        cx = s * fw
        cy = t * fh
        # Clamping modes: every box wholly beyond the texture (and its mirror) reads the same edge or
        # border, so the centre is clamped there; otherwise x1 − x0 is lost to rounding once
        # |u·W| / hu > 2^53 (|u| ~ 1e20) and the mean is 0/0.
        if wp.static(period_u == 0.0):
            cx = wp.clamp(cx, -(f64(2.0) * fw + hu + f64(1.0)), f64(2.0) * fw + hu + f64(1.0))
        if wp.static(period_v == 0.0):
            cy = wp.clamp(cy, -(f64(2.0) * fh + hv + f64(1.0)), f64(2.0) * fh + hv + f64(1.0))
        return cx - hu, cx + hu, cy - hv, cy + hv

    return SimpleNamespace(terms_u=terms_u, terms_v=terms_v, ku=ku, kv=kv, tile_u=tile_u, tile_v=tile_v,
                           bordered=border_u or border_v, box=box, table_taps=table_taps, outside=outside,
                           extended=extended)  # fmt: skip


@kernel_factory
def sat_kernel(wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool):
    """The SAT lookup kernel.

    ``sample_sat(params, table, uv, duv_dx, duv_dy, out, start)`` (records: kernels/args.py): table
    (vec4d, (Ht+1) x (Wt+1) row-major) over level 0 of size params.size; SAT has no LOD, so
    params.lod is not read. Writes out.color, and out.lod (0), out.probes, out.texels, out.levels
    with stats.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, FOOTPRINT_STATS)
    sat = make_sat_funcs(wrap_u, wrap_v, precision)
    reads = 4 * 4 * sat.ku * sat.kv

    @wp.kernel(enable_backward=False, module="unique")
    def sample_sat(
        params: args.SamplerParams,
        table: wp.array(dtype=V4D),
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        width = int(params.size[0])
        height = int(params.size[1])
        border = V4D(params.border)
        x0, x1, y0, y1 = sat.box(params, uv[tid], duv_dx[tid], duv_dy[tid])
        total = (
            sat.extended(table, width, height, x1, y1, border)
            - sat.extended(table, width, height, x0, y1, border)
            - sat.extended(table, width, height, x1, y0, border)
            + sat.extended(table, width, height, x0, y0, border)
        )
        out.color[tid] = V4(total / ((x1 - x0) * (y1 - y0)))
        write_stats(out, tid, F(0.0), 1, reads, 1, 0)

    return sample_sat
