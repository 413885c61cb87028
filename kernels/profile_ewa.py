"""Softpipe's anisotropic filter (Mesa 22.3 sp_tex_sample.c, mip_filter_linear_aniso + img_filter_2d_ewa).

Heckbert's EWA, as softpipe implements it, in its own float32 operation order (Warp does not fuse
multiply-adds, so the incremental ellipse value q and hence the table index come out the same):

- Px² = ∂s/∂x² + ∂t/∂x², Py² likewise (level-0 texel units); Pmax², Pmin² their max and min, and
  Pmin² = Pmax² / max_anisotropy² where the eccentricity exceeds max_anisotropy².
- λ = ½·util_fast_log2(Pmin²) + bias (the 257-entry table log2), clamped to [min_lod, max_lod];
  ONE level, d = (int)λ; d >= q reads the last level with NEAREST at the sample point.
- At level d (derivatives scaled by 2^-d): A = vx² + vy² + 1, B = −2(ux·vx + uy·vy),
  C = ux² + uy² + 1, F = AC − B²/4; the bounding box half-sizes 2/d'·sqrt(d'·C·F) and
  2/d'·sqrt(A·d'·F) with d' = 4AC − B²; A, B, C scaled by 1023/F (in double); every texel (u, v) of
  the box with q = A·U² + B·U·V + C·V² < 1024 (U, V from the texel to the sample point, q updated
  incrementally along each row) adds weight LUT[int(q)], LUT[i] = exp(−2·i/1023) (1024 entries,
  no "minus the value at the edge"), NEAREST texels; the result is Σ w·texel / Σ w.
"""

import functools
from types import SimpleNamespace

import numpy as np
import warp as wp

from sampling.kernels.args import lookup_args
from sampling.kernels.lod import make_float_bits_funcs
from sampling.kernels.texel import make_texel_funcs, vector_types
from sampling.kernels.types import Wrap, kernel_factory

WEIGHT_LUT_SIZE = 1024


def weight_lut() -> np.ndarray:
    """Softpipe's weightLut: expf(−2·i/1023) for i = 0..1023 (float32)."""
    r2 = np.arange(WEIGHT_LUT_SIZE, dtype=np.float32) / np.float32(WEIGHT_LUT_SIZE - 1)
    return np.exp(-2.0 * r2.astype(np.float64)).astype(np.float32)


@functools.cache
def make_driver_ewa(wrap_u: Wrap, wrap_v: Wrap, variant: str = "softpipe") -> SimpleNamespace:
    """The drivers' EWA as ``@wp.func`` pieces, shared by the lookup kernel and its texel trace (float32).

    Returns a namespace of:
        lod(params, dx, dy, table) -> (lam, level0, dudx, dvdx, dudy, dvdy): λ, its level (not yet
            clamped to the last one) and the level-0 texel-space derivatives.
        ellipse(levels, level0, p, dudx, dvdx, dudy, dvdy, size0) -> (lvl, A, B, C, ddq, tex_u,
            tex_v, u0, u1, v0, v1, U, pot_u, pot_v): the scaled quadratic form, the sample point in
            level texels, the bounding box and the start U of every row.
        row_q(A, B, C, U, V) -> (q, dq): q at the row's first texel and its first increment.
        lut_index(q) -> int: the weight table entry of q (< 1024).
        texel_site(lvl, u, v, pot_u, pot_v) -> (i, j): the texel grid texel (u, v) reads (NEAREST,
            wrapped; the border is −1 or the size).
    """
    F = wp.float32
    args = lookup_args(F)
    V2 = vector_types(F)[0]
    lp = variant == "llvmpipe"
    if variant not in ("softpipe", "llvmpipe"):
        raise ValueError(f"variant: expected 'softpipe' or 'llvmpipe', got {variant!r}")
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    bits = make_float_bits_funcs(F)

    @wp.func
    def fast_log2(x: F, table: wp.array(dtype=F)) -> F:
        if not (x > F(0.0) and wp.isfinite(x)):
            return F(-wp.inf)
        if wp.static(lp):  # lp_build_fast_log2: (exponent − 1) + mantissa
            return bits.piecewise_log2(x)
        return bits.table_log2(x, table)  # util_fast_log2: exponent + table[mantissa rounded to 8 bits]

    wrap_i, wrap_j = tx.wrap_u, tx.wrap_v
    repeat_u, repeat_v = wrap_u == Wrap.REPEAT, wrap_v == Wrap.REPEAT
    edge_u, edge_v = wrap_u == Wrap.CLAMP_TO_EDGE, wrap_v == Wrap.CLAMP_TO_EDGE

    @wp.func
    def lp_nearest_index(s: F, size: int, pot0: bool, repeat: bool, edge: bool) -> int:
        # lp_build_sample_wrap_nearest: REPEAT is floor(s·size) & (size − 1) when level 0 is a power
        # of two, else trunc(fract_safe(s)·size); CLAMP_TO_EDGE clamps floor(s·size).
        if repeat:
            if pot0:
                return int(wp.floor(s * F(size))) & (size - 1)
            f = wp.min(s - wp.floor(s), F(0.99999994))
            return int(f * F(size))
        i = int(wp.floor(s * F(size)))
        if edge:
            return wp.clamp(i, 0, size - 1)
        return i

    @wp.func
    def texel_site(lvl: wp.vec3i, u: int, v: int, pot_u: bool, pot_v: bool):
        if wp.static(lp):  # texel (u, v) read at u/width (its left edge, not its centre)
            i = lp_nearest_index(F(u) / F(lvl[1]), lvl[1], pot_u, wp.static(repeat_u), wp.static(edge_u))
            j = lp_nearest_index(F(v) / F(lvl[2]), lvl[2], pot_v, wp.static(repeat_v), wp.static(edge_v))
            if not wp.static(repeat_u or edge_u):
                i = wrap_i(i, lvl[1])
            if not wp.static(repeat_v or edge_v):
                j = wrap_j(j, lvl[2])
            return i, j
        return tx.nearest_texel(lvl, (F(u) + F(0.5)) / F(lvl[1]), (F(v) + F(0.5)) / F(lvl[2]))

    @wp.func
    def lod(params: args.SamplerParams, dx: V2, dy: V2, table: wp.array(dtype=F)):
        lod_params = params.lod
        dudx = dx[0] * params.size[0]
        dvdx = dx[1] * params.size[1]
        dudy = dy[0] * params.size[0]
        dvdy = dy[1] * params.size[1]
        px2 = dudx * dudx + dvdx * dvdx
        py2 = dudy * dudy + dvdy * dvdy
        pmax2 = px2
        pmin2 = py2
        if px2 < py2:
            pmax2 = py2
            pmin2 = px2
        max_ecc = lod_params[3] * lod_params[3]
        if wp.static(lp):
            if pmax2 > pmin2 * max_ecc:
                pmin2 = pmax2 / max_ecc
        elif pmax2 / pmin2 > max_ecc:
            pmin2 = pmax2 / max_ecc
        lam = wp.clamp(F(0.5) * fast_log2(pmin2, table) + lod_params[0], lod_params[1], lod_params[2])
        if not (lam >= lod_params[1]):  # NaN (zero derivatives): the lowest λ allowed
            lam = lod_params[1]
        return lam, int(wp.max(lam, F(0.0))), dudx, dvdx, dudy, dvdy

    @wp.func
    def ellipse(levels: wp.array(dtype=wp.vec3i), level0: int, p: V2, dudx: F, dvdx: F, dudy: F, dvdy: F,
                size0: wp.vec2i):  # fmt: skip
        lvl = levels[level0]
        scaling = F(1.0) / F(1 << level0)
        ux = dudx * scaling
        vx = dvdx * scaling
        uy = dudy * scaling
        vy = dvdy * scaling
        A = vx * vx + vy * vy + F(1.0)
        B = F(-2.0) * (ux * vx + uy * vy)
        C = ux * ux + uy * uy + F(1.0)
        Fe = A * C - B * B / F(4.0)
        d = (-B) * B + F(4.0) * C * A
        box_u = F(2.0) / d * wp.sqrt(d * C * Fe)
        box_v = F(2.0) / d * wp.sqrt(A * d * Fe)
        if wp.static(lp):
            form_scale32 = F(1023.0) / Fe
            A = A * form_scale32
            B = B * form_scale32
            C = C * form_scale32
        else:
            form_scale = wp.float64(1023.0) / wp.float64(Fe)
            A = F(wp.float64(A) * form_scale)
            B = F(wp.float64(B) * form_scale)
            C = F(wp.float64(C) * form_scale)
        ddq = F(2.0) * A
        tex_u = F(-0.5) + p[0] * F(size0[0]) * scaling
        tex_v = F(-0.5) + p[1] * F(size0[1]) * scaling
        u0 = int(wp.floor(tex_u - box_u))
        u1 = int(wp.ceil(tex_u + box_u))
        v0 = int(wp.floor(tex_v - box_v))
        v1 = int(wp.ceil(tex_v + box_v))
        U = F(u0) - tex_u
        pot_u = (size0[0] & (size0[0] - 1)) == 0
        pot_v = (size0[1] & (size0[1] - 1)) == 0
        return lvl, A, B, C, ddq, tex_u, tex_v, u0, u1, v0, v1, U, pot_u, pot_v

    @wp.func
    def row_q(A: F, B: F, C: F, U: F, V: F):
        dq = A * (F(2.0) * U + F(1.0)) + B * V
        q_base = A * U * U
        if wp.static(lp):
            q_base = (U * U) * A
        return (C * V + B * U) * V + q_base, dq

    @wp.func
    def lut_index(qv: F) -> int:
        qc = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        if qv >= F(0.0):
            qc = int(qv)
        return wp.min(qc, 1023)

    return SimpleNamespace(lod=lod, ellipse=ellipse, row_q=row_q, lut_index=lut_index, texel_site=texel_site)


@kernel_factory
def softpipe_ewa_kernel(wrap_u: Wrap, wrap_v: Wrap, with_stats: bool, variant: str = "softpipe"):
    """The kernel (float32 only: it reproduces the drivers' float32 arithmetic).

    ``variant="llvmpipe"`` is gallivm's port of the same filter (lp_build_pmin + lp_build_sample_aniso):
    λ = ½·fast_log2(Pmin²) (the piecewise log2), the level clamped instead of falling back to
    NEAREST at the last level, the LUT scale 1023/F in float, q's start A·U·U as (U·U)·A, texel
    (u, v) read at u/width (its left edge, not its centre), and bilinear at the sample point when
    no texel has weight. The pieces: :func:`make_driver_ewa`.

    ``softpipe_ewa(tex, params, uv, dx, dy, table, lut, out, start)`` (records: kernels/args.py):
    uv and its derivatives (N vec2), the log2 table (257) and the weight LUT (1024). Writes
    out.color, and out.lod, out.texels, out.levels with stats.
    """
    F = wp.float32
    args = lookup_args(F)
    V2, V4 = vector_types(F)
    lp = variant == "llvmpipe"
    ewa = make_driver_ewa(wrap_u, wrap_v, variant)
    tx = make_texel_funcs(F, wrap_u, wrap_v)

    @wp.kernel(enable_backward=False, module="unique")
    def softpipe_ewa(
        tex: args.MipStorage,
        params: args.SamplerParams,
        uv: wp.array(dtype=V2),
        dx: wp.array(dtype=V2),
        dy: wp.array(dtype=V2),
        table: wp.array(dtype=F),
        lut: wp.array(dtype=F),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        texels = tex.texels
        levels = tex.levels
        q = tex.q
        border = params.border
        size0 = wp.vec2i(int(params.size[0]), int(params.size[1]))
        lam, level0, dudx, dvdx, dudy, dvdy = ewa.lod(params, dx[tid], dy[tid], table)
        if wp.static(with_stats):
            out.lod[tid] = lam
            out.levels[tid] = 1
        if wp.static(lp):
            level0 = wp.min(level0, q)
        elif level0 >= q:
            out.color[tid] = tx.nearest(texels, levels[q], p[0], p[1], border)
            if wp.static(with_stats):
                out.texels[tid] = 1
            return
        lvl, A, B, C, ddq, tex_u, tex_v, u0, u1, v0, v1, U, pot_u, pot_v = ewa.ellipse(
            levels, level0, p, dudx, dvdx, dudy, dvdy, size0
        )
        num = V4()
        den = F(0.0)
        count = int(0)  # noqa: UP018 - Warp needs int() for a variable changed inside a loop
        for v in range(v0, v1 + 1):
            qv, dq = ewa.row_q(A, B, C, U, F(v) - tex_v)
            for u in range(u0, u1 + 1):
                if qv < F(1024.0):
                    w = lut[ewa.lut_index(qv)]
                    i, j = ewa.texel_site(lvl, u, v, pot_u, pot_v)
                    num = num + w * tx.fetch(texels, lvl, i, j, border)
                    den += w
                    count += 1
                qv += dq
                dq += ddq
        if den <= F(0.0):  # no texel inside the ellipse: the drivers read the sample point instead
            if wp.static(lp):
                out.color[tid] = tx.bilinear(texels, lvl, p[0], p[1], border)
                count = 4
            else:
                out.color[tid] = tx.nearest(texels, lvl, p[0], p[1], border)
                count = 1
        else:
            out.color[tid] = num / den
        if wp.static(with_stats):
            out.texels[tid] = count

    return softpipe_ewa
