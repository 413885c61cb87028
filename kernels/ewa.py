"""Elliptical weighted average (Heckbert 1989), blended over two levels as PBRT-v4 does.

Per lookup: the footprint's exact ellipse (kernels/footprint.py: major axis a, minor axis b, in
level-0 texels), the minor axis raised to major / maxAniso (eccentricity clamp),
λ = clamp(log2 |b| + bias, min_lod, max_lod), at least 0; levels d = floor(λ) and d + 1 blended by
frac(λ) (d = q alone once λ >= q). At level k, with the axes in that level's texels, Heckbert's
coefficients (the +1 adds the unit-circle reconstruction filter)

    A = a_v^2 + b_v^2 + 1,  B = -2 (a_u a_v + b_u b_v),  C = a_u^2 + b_u^2 + 1,  F = A C - B^2 / 4

give Q(s, t) = A s^2 + B s t + C t^2 for a texel at offset (s, t) from the lookup centre; texels with
Q < F get the weight exp(-alpha Q / F) - exp(-alpha), alpha = 2 (zero on the ellipse), and the result
is the weighted mean. The weight is evaluated here, in the kernel.

Work bound: when the ellipse's bounding box at level d holds more than ``max_texels`` texels, d
(and d + 1) move one level coarser until it fits; ``coarser`` counts those steps. At the last level
the box is clipped to a square of floor(sqrt(max_texels))^2 texels around the texel nearest the centre
(the weights still normalise), so the bound is never exceeded.

The loop and the lookup (``make_ewa_filter``) take the texel source as a plug-in (a level-table entry
and a fetch of grid texel (i, j) for any integers): ``make_texture_source`` plugs in the 2D texture's wrap
modes, kernels/cube_ewa.py a cube face that re-projects the texels falling off it.
"""


import functools
import math
from types import SimpleNamespace

import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.footprint import footprint_funcs
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.texel import make_coord_func, make_reduce_func, make_texel_funcs, make_wrap_func, vector_types
from sampling.kernels.types import EWA_STATS, Precision, Wrap, kernel_factory

EWA_ALPHA = 2.0
_MAX_HALF_EXTENT = 1.0e6  # keeps float-to-int conversions of the box defined for any input


@functools.cache
def make_ewa_box(F: type, wrap_u: Wrap, wrap_v: Wrap):
    """``ewa_box(lvl, s, t, a, b) -> (s0, s1, t0, t1, cs, ct, A, B, C, count)``.

    The ellipse with axes a, b (uv units) around (s, t) at level ``lvl = (offset, w, h)``, in that
    level's texel indices (bounding box [s0, s1] x [t0, t1], centre (cs, ct)), coefficients divided by F.
    """
    V2 = vector_types(F)[0]
    texel_coord = make_coord_func(F)
    reduce_s = make_reduce_func(F, wrap_u)
    reduce_t = make_reduce_func(F, wrap_v)
    limit = F(_MAX_HALF_EXTENT)

    @wp.func
    def ewa_box(lvl: wp.vec3i, s: F, t: F, a: V2, b: V2):
        w = lvl[1]
        h = lvl[2]
        i0, fa = texel_coord(reduce_s(s), w, F(0.5))
        j0, fb = texel_coord(reduce_t(t), h, F(0.5))
        cs = F(i0) + fa  # the centre in texel-index units: texel (i, j) sits at (i, j)
        ct = F(j0) + fb
        a0 = a[0] * F(w)
        a1 = a[1] * F(h)
        b0 = b[0] * F(w)
        b1 = b[1] * F(h)
        # Axes longer than `limit` level texels are scaled down (same shape): the box is clipped to
        # max_texels around the centre anyway, where the weights are flat to within (side/limit)^2,
        # and float32 squares of 1e19+ texels would overflow (A = inf, inv_f = 0, weights NaN).
        m = wp.max(wp.max(wp.abs(a0), wp.abs(a1)), wp.max(wp.abs(b0), wp.abs(b1)))
        if m > limit:
            k = limit / m
            a0 = a0 * k
            a1 = a1 * k
            b0 = b0 * k
            b1 = b1 * k
        A = a1 * a1 + b1 * b1 + F(1.0)
        B = F(-2.0) * (a0 * a1 + b0 * b1)
        C = a0 * a0 + b0 * b0 + F(1.0)
        # AC − B²/4 by Lagrange's identity: the direct difference cancels catastrophically in float32
        # for large ellipses (|a| ~ 1e4 texels: both terms ~1e16), giving F <= 0 and 0/0 colours.
        cross = a0 * b1 - a1 * b0
        inv_f = F(1.0) / (cross * cross + a0 * a0 + a1 * a1 + b0 * b0 + b1 * b1 + F(1.0))
        A = A * inv_f
        B = B * inv_f
        C = C * inv_f
        det = F(4.0) * A * C - B * B
        uw = wp.min(F(2.0) * wp.sqrt(det * C) / det, limit)
        vw = wp.min(F(2.0) * wp.sqrt(A * det) / det, limit)
        s0 = int(wp.ceil(cs - uw))
        s1 = int(wp.floor(cs + uw))
        t0 = int(wp.ceil(ct - vw))
        t1 = int(wp.floor(ct + vw))
        count = F(s1 - s0 + 1) * F(t1 - t0 + 1)
        return s0, s1, t0, t1, cs, ct, A, B, C, count

    return ewa_box


@functools.cache
def make_ewa_filter(F: type, ewa_box, level_entry, fetch, Src: type):
    """The EWA texel loop and lookup over a pluggable texel source (2D texture or cube face).

    The source is described by two ``@wp.func``:
        level_entry(levels, k, src) -> vec3i: the (offset, w, h) entry of level k (the grid the
            ellipse is laid on);
        fetch(texels, levels, k, lvl, i, j, src) -> vec4: texel (i, j) of that grid for any integer
            i, j (the source wraps, clamps or re-projects them), lvl = level_entry(levels, k, src).
    ``src`` (of type ``Src``) is what the source needs besides the arrays: the 2D border colour, the
    cube face.

    Returns a namespace of:
        ewa_level(texels, levels, k, s, t, a, b, src, max_texels) -> (colour, texels_read) at level k.
        clipped_box(levels, k, s, t, a, b, src, max_texels) -> (lvl, s0, s1, t0, t1, cs, ct, A, B, C):
            the texels the ellipse covers at level k (kernels/stochastic.py draws one of them).
        ewa_levels(levels, q, s, t, ax, ay, size, params, max_texels, src) -> (a, b, d, f, first):
            the axes and the levels ``ewa_lookup`` reads (d, and d + 1 with weight f).
        ewa_lookup(texels, levels, q, s, t, ax, ay, size, params, max_texels, src)
            -> (colour, λ used, texels_read, levels_read, coarser): the whole lookup from the
            level-0 texel-space derivative vectors ax, ay, the level-0 size (W, H) and params
            (vec4: clamped bias, min_lod, max_lod, max_anisotropy).
    """
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    ellipse_axes = footprint_funcs(F).ellipse_axes
    alpha = F(EWA_ALPHA)
    # An F constant: wp.exp at Python scope computes in float32, and Warp keeps (and hashes) a
    # Python float closure constant only to float32 precision.
    edge = F(math.exp(-EWA_ALPHA))

    @wp.func
    def clipped_box(levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, a: V2, b: V2, src: Src, max_texels: int):
        """ewa_box at level k, clipped to a square of at most max_texels (only the last level needs it)."""
        lvl = level_entry(levels, k, src)
        s0, s1, t0, t1, cs, ct, A, B, C, count = ewa_box(lvl, s, t, a, b)
        if count > F(max_texels):
            side = int(wp.floor(wp.sqrt(F(max_texels))))
            ns = int(wp.floor(cs + F(0.5))) - (side - 1) / 2  # keeps the nearest texel, weight > 0
            nt = int(wp.floor(ct + F(0.5))) - (side - 1) / 2
            s0 = wp.max(s0, ns)
            s1 = wp.min(s1, ns + side - 1)
            t0 = wp.max(t0, nt)
            t1 = wp.min(t1, nt + side - 1)
        return lvl, s0, s1, t0, t1, cs, ct, A, B, C

    @wp.func
    def texel_r2(A: F, B: F, C: F, ds: F, dt: F) -> F:
        """Q / F of the texel at offset (ds, dt) from the centre: below 1 inside the ellipse."""
        return A * ds * ds + B * ds * dt + C * dt * dt

    @wp.func
    def texel_weight(r2: F) -> wp.float64:
        """EWA's weight exp(−α r²) − exp(−α) of a texel inside the ellipse (r² < 1)."""
        return wp.float64(wp.exp(-alpha * r2) - edge)

    @wp.func
    def ewa_level(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, a: V2, b: V2, src: Src,
        max_texels: int,
    ):
        lvl, s0, s1, t0, t1, cs, ct, A, B, C = clipped_box(levels, k, s, t, a, b, src, max_texels)
        # The sums run in float64 whatever F is: up to max_texels (4096) float32 additions would
        # drift by up to (K − 1)·u (3.6e-6 relative measured on a constant texture, against a bound
        # of 1e-6); one rounding to F at the end instead. Scalar CPU code: no extra cost to speak of.
        total = wp.vec4d()
        weights = wp.float64(0.0)
        read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        for jt in range(t0, t1 + 1):
            dt = F(jt) - ct
            for it in range(s0, s1 + 1):
                # The r² < 1 test stays in the loop, before the exp (a weight function returning 0
                # outside and tested > 0 ran 0.98x).
                r2 = texel_r2(A, B, C, F(it) - cs, dt)
                if r2 < F(1.0):
                    wgt = texel_weight(r2)
                    texel = fetch(texels, levels, k, lvl, it, jt, src)
                    total += wgt * wp.vec4d(texel)
                    weights += wgt
                    read += 1
        return V4(total / weights), read

    @wp.func
    def ewa_levels(levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, ax: V2, ay: V2, size: V2, params: V4,
                   max_texels: int, src: Src):  # fmt: skip
        """(a, b, d, f, first): clamped axes (uv units), level d, the weight f of d + 1, d before any push."""
        major, minor, cu, cv = ellipse_axes(ax[0], ax[1], ay[0], ay[1])
        minor = wp.max(minor, major / params[3])  # eccentricity clamp
        a = V2(cu * major / size[0], cv * major / size[1])
        b = V2(-cv * minor / size[0], cu * minor / size[1])
        lam = wp.max(lod.clamp_lod(lod.lod_base(minor), params[0], params[1], params[2]), F(0.0))
        d = q
        f = F(0.0)
        if lam < F(q):
            d = int(wp.floor(lam))
            f = lam - F(d)
        first = d
        searching = bool(True)  # noqa: UP018 - Warp: a mutable local, not a constant
        for k in range(first, q):
            if searching:
                s0, s1, t0, t1, cs, ct, A, B, C, count = ewa_box(level_entry(levels, k, src), s, t, a, b)
                if count > F(max_texels):
                    d = k + 1
                else:
                    searching = False
        if d >= q:
            f = F(0.0)
        return a, b, d, f, first

    @wp.func
    def ewa_lookup(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, ax: V2, ay: V2,
        size: V2, params: V4, max_texels: int, src: Src,
    ):
        a, b, d, f, first = ewa_levels(levels, q, s, t, ax, ay, size, params, max_texels, src)
        c, n = ewa_level(texels, levels, d, s, t, a, b, src, max_texels)
        nl = int(1)  # noqa: UP018 - Warp: a mutable local, not a constant
        if f > F(0.0):
            c2, n2 = ewa_level(texels, levels, d + 1, s, t, a, b, src, max_texels)
            c = (F(1.0) - f) * c + f * c2
            n += n2
            nl = 2
        return c, F(d) + f, n, nl, d - first

    return SimpleNamespace(ewa_level=ewa_level, ewa_lookup=ewa_lookup, ewa_levels=ewa_levels, clipped_box=clipped_box,
                           texel_r2=texel_r2, texel_weight=texel_weight)  # fmt: skip


@functools.cache
def make_texture_source(F: type, wrap_u: Wrap, wrap_v: Wrap):
    """A 2D texture as a texel source of :func:`make_ewa_filter` (src = the border colour).

    Returns a namespace of ``level_entry``, ``site`` (which texel grid texel (i, j) is: (face 0,
    x, y) wrapped by the modes, x or y −1 or the size for the border) and ``fetch`` (its value).
    """
    V4 = vector_types(F)[1]
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    wrap_i = make_wrap_func(wrap_u)
    wrap_j = make_wrap_func(wrap_v)

    @wp.func
    def level_entry(levels: wp.array(dtype=wp.vec3i), k: int, border: V4) -> wp.vec3i:
        return levels[k]

    @wp.func
    def site(levels: wp.array(dtype=wp.vec3i), k: int, lvl: wp.vec3i, i: int, j: int, border: V4) -> wp.vec3i:
        return wp.vec3i(0, wrap_i(i, lvl[1]), wrap_j(j, lvl[2]))

    @wp.func
    def fetch(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, lvl: wp.vec3i, i: int, j: int, border: V4
    ) -> V4:
        at = site(levels, k, lvl, i, j, border)
        return tx.fetch(texels, lvl, at[1], at[2], border)

    return SimpleNamespace(level_entry=level_entry, site=site, fetch=fetch)


@kernel_factory
def ewa_kernel(wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool):
    """The EWA lookup kernel.

    ``sample_ewa(tex, params, uv, duv_dx, duv_dy, out, start)`` (records: kernels/args.py); reads
    params.max_texels. Writes out.color, and out.lod, out.probes, out.texels, out.levels,
    out.coarser with stats.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    source = make_texture_source(F, wrap_u, wrap_v)
    ewa_lookup = make_ewa_filter(F, make_ewa_box(F, wrap_u, wrap_v), source.level_entry, source.fetch, V4).ewa_lookup
    write_stats = make_stats_writer(F, with_stats, EWA_STATS)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_ewa(
        tex: args.MipStorage,
        params: args.SamplerParams,
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        size = params.size
        ax = wp.cw_mul(duv_dx[tid], size)
        ay = wp.cw_mul(duv_dy[tid], size)
        c, lam, n, nl, pushed = ewa_lookup(tex.texels, tex.levels, tex.q, p[0], p[1], ax, ay, size, params.lod,
                                           params.max_texels, params.border)  # fmt: skip
        out.color[tid] = c
        write_stats(out, tid, lam, 1, n, nl, pushed)

    return sample_ewa
