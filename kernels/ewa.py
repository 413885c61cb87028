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
"""


import functools

import warp as wp

from sampling.kernels.footprint import footprint_funcs
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.sample2d import scalar_type
from sampling.kernels.texel import make_coord_func, make_reduce_func, make_texel_funcs, make_wrap_func, vector_types
from sampling.sampler import Wrap

EWA_ALPHA = 2.0
_MAX_HALF_EXTENT = 1.0e6  # keeps float-to-int conversions of the box defined for any input


@functools.cache
def make_ewa_funcs(F: type, wrap_u: Wrap, wrap_v: Wrap):
    """``(ewa_box, ewa_level)`` ``@wp.func`` pieces for one scalar type and wrap pair.

    ewa_box(lvl, s, t, a, b) -> (s0, s1, t0, t1, cs, ct, A, B, C, count): the ellipse with axes a, b
        (uv units) around (s, t) at level ``lvl``, in that level's texel indices, coefficients divided by F.
    ewa_level(texels, lvl, s, t, a, b, border, max_texels) -> (colour, texels_read).
    """
    V2, V4 = vector_types(F)
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    texel_coord = make_coord_func(F)
    reduce_s = make_reduce_func(F, wrap_u)
    reduce_t = make_reduce_func(F, wrap_v)
    wrap_i = make_wrap_func(wrap_u)
    wrap_j = make_wrap_func(wrap_v)
    alpha = F(EWA_ALPHA)
    edge = wp.exp(-EWA_ALPHA)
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
        A = a1 * a1 + b1 * b1 + F(1.0)
        B = F(-2.0) * (a0 * a1 + b0 * b1)
        C = a0 * a0 + b0 * b0 + F(1.0)
        inv_f = F(1.0) / (A * C - F(0.25) * B * B)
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

    @wp.func
    def ewa_level(texels: wp.array(dtype=V4), lvl: wp.vec3i, s: F, t: F, a: V2, b: V2, border: V4, max_texels: int):
        s0, s1, t0, t1, cs, ct, A, B, C, count = ewa_box(lvl, s, t, a, b)
        if count > F(max_texels):  # only at the last level: clip to a square of at most max_texels
            side = int(wp.floor(wp.sqrt(F(max_texels))))
            ns = int(wp.floor(cs + F(0.5))) - (side - 1) / 2  # keeps the nearest texel, weight > 0
            nt = int(wp.floor(ct + F(0.5))) - (side - 1) / 2
            s0 = wp.max(s0, ns)
            s1 = wp.min(s1, ns + side - 1)
            t0 = wp.max(t0, nt)
            t1 = wp.min(t1, nt + side - 1)
        total = V4()
        weights = F(0.0)
        read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        for jt in range(t0, t1 + 1):
            dt = F(jt) - ct
            jj = wrap_j(jt, lvl[2])
            for it in range(s0, s1 + 1):
                ds = F(it) - cs
                r2 = A * ds * ds + B * ds * dt + C * dt * dt
                if r2 < F(1.0):
                    wgt = wp.exp(-alpha * r2) - F(edge)
                    total += wgt * tx.fetch(texels, lvl, wrap_i(it, lvl[1]), jj, border)
                    weights += wgt
                    read += 1
        return total / weights, read

    return ewa_box, ewa_level


@functools.cache
def ewa_kernel(wrap_u: Wrap, wrap_v: Wrap, precision: str, with_stats: bool):
    """The EWA lookup kernel.

    Arguments, in order: texels, levels, q, uv, dx, dy, size (vec2 W, H), params (vec4: clamped bias,
    min_lod, max_lod, max_anisotropy), max_texels (int), border, out, stats lam, probes, texels_read,
    levels_read, coarser (N int32; length 1 and unwritten without stats), start index.
    """
    F = scalar_type(precision)
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    (ellipse_axes,) = footprint_funcs(F)
    ewa_box, ewa_level = make_ewa_funcs(F, wrap_u, wrap_v)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_ewa(
        texels: wp.array(dtype=V4),
        levels: wp.array(dtype=wp.vec3i),
        q: int,
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        size: V2,
        params: V4,
        max_texels: int,
        border: V4,
        out: wp.array(dtype=V4),
        st_lod: wp.array(dtype=F),
        st_probes: wp.array(dtype=wp.int32),
        st_texels: wp.array(dtype=wp.int32),
        st_levels: wp.array(dtype=wp.int32),
        st_coarser: wp.array(dtype=wp.int32),
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        ax = wp.cw_mul(duv_dx[tid], size)
        ay = wp.cw_mul(duv_dy[tid], size)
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
                s0, s1, t0, t1, cs, ct, A, B, C, count = ewa_box(levels[k], p[0], p[1], a, b)
                if count > F(max_texels):
                    d = k + 1
                else:
                    searching = False
        pushed = d - first
        if d >= q:
            f = F(0.0)
        c, n = ewa_level(texels, levels[d], p[0], p[1], a, b, border, max_texels)
        nl = int(1)  # noqa: UP018 - Warp: a mutable local, not a constant
        if f > F(0.0):
            c2, n2 = ewa_level(texels, levels[d + 1], p[0], p[1], a, b, border, max_texels)
            c = (F(1.0) - f) * c + f * c2
            n += n2
            nl = 2
        out[tid] = c
        if wp.static(with_stats):
            st_lod[tid] = F(d) + f
            st_probes[tid] = 1
            st_texels[tid] = n
            st_levels[tid] = nl
            st_coarser[tid] = pushed

    return sample_ewa
