"""Stochastic filtering's one-texel draws: the texel each filter picks, per level and per estimate.

A filter's draw picks texel i with probability w_i, its weight in the deterministic filter (the
filters and their draws: kernels/stochastic.py's module docstring). ``make_pick`` draws one texel on
one level, ``make_draws`` the texels of one estimate over the level or two λ reads; the lookups
(kernels/stochastic.py) fetch them and the texel traces (kernels/trace_stochastic.py) record them.
"""

import functools
import math

import warp as wp

from sampling.kernels.ewa import EWA_ALPHA, make_ewa_box, make_ewa_filter
from sampling.kernels.noise import make_uniform, stochastic_params
from sampling.kernels.texel import make_coord_func, make_reduce_func, vector_types
from sampling.kernels.types import Stochastic, Wrap

# Rejection tries of one EWA draw. The acceptance rate is at least ~9% (a one-texel ellipse, where
# the half-texel margin dominates the rectangle), so 256 tries all fail with probability < 1e-10;
# then the texel nearest the centre is read.
EWA_TRIES = 256
# The dimensions of the second level's draws start here (the first level's at 1, the level pick is 0).
SECOND_LEVEL_STREAM = 1 << 16
@wp.func
def bspline_offset(a: wp.float64, u: wp.float64) -> int:
    """The texel (−1, 0, 1, 2 from ⌊x⌋) the cubic B-spline weights at fraction ``a`` give uniform ``u``."""
    one = wp.float64(1.0)
    c = (one - a) * (one - a) * (one - a) / wp.float64(6.0)
    if u < c:
        return -1
    c += (wp.float64(4.0) - wp.float64(6.0) * a * a + wp.float64(3.0) * a * a * a) / wp.float64(6.0)
    if u < c:
        return 0
    c += (one + wp.float64(3.0) * a + wp.float64(3.0) * a * a - wp.float64(3.0) * a * a * a) / wp.float64(6.0)
    if u < c:
        return 1
    return 2


@functools.cache
def make_pick(F: type, kind: Stochastic, wrap_u: Wrap, wrap_v: Wrap, level_entry, fetch, Src: type,
              blue: bool):  # fmt: skip
    """``pick(levels, lv, s, t, axes, src, sp, key, px, py, k, stream, max_texels) -> (lvl, i, j)``: one texel.

    The grid texel (i, j) of level lv drawn (``lvl`` its level entry), before the texel source maps
    it to the texel it reads (``fetch`` / ``site``). ``axes``: EWA's clamped ellipse axes (a, b) in
    uv units (other kinds ignore it); ``stream``: the first random dimension the draw uses. The
    texel source (``level_entry``, ``fetch``, ``Src``) is kernels/ewa.py's plug-in: a 2D texture's
    wraps or a cube face's re-projection.
    """
    V2, V4 = vector_types(F)
    SP = stochastic_params(F)
    uniform = make_uniform(F, blue)
    texel_coord = make_coord_func(F)
    reduce_s = make_reduce_func(F, wrap_u)
    reduce_t = make_reduce_func(F, wrap_v)

    if kind == Stochastic.EWA:
        ewa = make_ewa_filter(F, make_ewa_box(F, wrap_u, wrap_v), level_entry, fetch, Src)
        alpha = F(EWA_ALPHA)
        edge = F(math.exp(-EWA_ALPHA))
        margin = F(math.sqrt(0.5))

        @wp.func
        def pick_ewa(levels: wp.array(dtype=wp.vec3i), lv: int, s: F, t: F, axes: V4, src: Src, sp: SP,
                     key: wp.uint32, px: int, py: int, k: int, stream: int, max_texels: int):  # fmt: skip
            a = V2(axes[0], axes[1])
            b = V2(axes[2], axes[3])
            lvl, s0, s1, t0, t1, cs, ct, A, B, C = ewa.clipped_box(levels, lv, s, t, a, b, src, max_texels)
            # The quadratic form's eigen-frame: Q(x) >= λ_i (x·e_i)², so |x·e_i| <= 1/sqrt(λ_i) on the ellipse.
            mean = F(0.5) * (A + C)
            rad = wp.sqrt(F(0.25) * (A - C) * (A - C) + F(0.25) * B * B)
            theta = F(0.5) * wp.atan2(B, A - C)
            e1 = V2(wp.cos(theta), wp.sin(theta))
            h1 = F(1.0) / wp.sqrt(wp.max(mean + rad, F(1.0e-30))) + margin
            h2 = F(1.0) / wp.sqrt(wp.max(mean - rad, F(1.0e-30))) + margin
            ci = int(wp.floor(cs + F(0.5)))
            cj = int(wp.floor(ct + F(0.5)))
            # Proposals cover every texel EWA sums (the box, clipped by the texel bound, within the
            # ellipse): uniform over the ellipse's eigen-frame rectangle, or over the box's texels
            # when those are fewer (a clipped box is a small part of its ellipse: proposals over
            # the whole rectangle would all miss it).
            ns = s1 - s0 + 1
            nt = t1 - t0 + 1
            in_box = F(ns) * F(nt) < F(4.0) * h1 * h2
            found = bool(False)  # noqa: UP018 - Warp: a mutable local, not a constant
            attempt = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
            while not found and attempt < EWA_TRIES:
                dim = stream + 3 * attempt
                attempt += 1
                u1 = uniform(sp, key, px, py, k, dim)
                u2 = uniform(sp, key, px, py, k, dim + 1)
                i = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
                j = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
                if in_box:
                    i = s0 + wp.min(int(u1 * F(ns)), ns - 1)
                    j = t0 + wp.min(int(u2 * F(nt)), nt - 1)
                else:
                    x1 = (F(2.0) * u1 - F(1.0)) * h1
                    x2 = (F(2.0) * u2 - F(1.0)) * h2
                    i = int(wp.floor(cs + x1 * e1[0] - x2 * e1[1] + F(0.5)))
                    j = int(wp.floor(ct + x1 * e1[1] + x2 * e1[0] + F(0.5)))
                if i >= s0 and i <= s1 and j >= t0 and j <= t1:
                    r2 = ewa.texel_r2(A, B, C, F(i) - cs, F(j) - ct)
                    if r2 < F(1.0):
                        u = uniform(sp, key, px, py, k, dim + 2)
                        if u * (F(1.0) - edge) < wp.exp(-alpha * r2) - edge:
                            ci = i
                            cj = j
                            found = True
            return lvl, ci, cj

        return pick_ewa

    if kind == Stochastic.BILINEAR:

        @wp.func
        def axis_pick(a: F, u: F, sigma: F, v: F) -> int:
            if u < a:
                return 1
            return 0

    elif kind == Stochastic.BSPLINE:

        @wp.func
        def axis_pick(a: F, u: F, sigma: F, v: F) -> int:
            return bspline_offset(wp.float64(a), wp.float64(u))

    elif kind == Stochastic.GAUSSIAN:

        @wp.func
        def axis_pick(a: F, u: F, sigma: F, v: F) -> int:
            # One coordinate of a Box–Muller pair (u, v); the other axis gets the sine of the same pair.
            g = sigma * wp.sqrt(F(-2.0) * wp.log(F(1.0) - u)) * wp.cos(F(2.0 * math.pi) * v)
            return int(wp.floor(a + F(0.5) + g))

    else:  # pragma: no cover - the enum is closed
        raise ValueError(f"stochastic: unsupported kind {kind!r}")
    gaussian = kind == Stochastic.GAUSSIAN

    @wp.func
    def pick(levels: wp.array(dtype=wp.vec3i), lv: int, s: F, t: F, axes: V4, src: Src, sp: SP, key: wp.uint32,
             px: int, py: int, k: int, stream: int, max_texels: int):  # fmt: skip
        lvl = level_entry(levels, lv, src)
        i0, a = texel_coord(reduce_s(s), lvl[1], F(0.5))
        j0, b = texel_coord(reduce_t(t), lvl[2], F(0.5))
        u = uniform(sp, key, px, py, k, stream)
        v = uniform(sp, key, px, py, k, stream + 1)
        di = axis_pick(a, u, sp.sigma, v)
        dj = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        if wp.static(gaussian):
            dj = axis_pick(b, u, sp.sigma, v + F(0.75))  # cos(2π(v + ¾)) = sin(2πv)
        else:
            dj = axis_pick(b, v, sp.sigma, u)
        return lvl, i0 + di, j0 + dj

    return pick


@functools.cache
def make_draws(F: type, pick, Src: type, stochastic_lod: bool, blue: bool):
    """``draws(levels, d, f, s, t, axes, src, sp, key, px, py, k, max_texels)``: the texels of estimate k.

    Returns (lv, lvl, i, j, lv2, lvl2, i2, j2): the grid texel drawn on level lv (d, or with
    ``stochastic_lod`` d + 1 with probability f), and when two levels blend (f > 0, no
    ``stochastic_lod``) the one drawn on lv2 = d + 1, weighted f against 1 − f; lv2 = −1 otherwise.
    The lookup fetches them and the texel trace records them.
    """
    V4 = vector_types(F)[1]
    SP = stochastic_params(F)
    uniform = make_uniform(F, blue)

    @wp.func
    def draws(levels: wp.array(dtype=wp.vec3i), d: int, f: F, s: F, t: F, axes: V4, src: Src, sp: SP,
              key: wp.uint32, px: int, py: int, k: int, max_texels: int):  # fmt: skip
        lv = d
        if wp.static(stochastic_lod):
            if uniform(sp, key, px, py, k, 0) < f:
                lv = d + 1
        lvl, i, j = pick(levels, lv, s, t, axes, src, sp, key, px, py, k, 1, max_texels)
        lv2 = int(-1)  # noqa: UP018 - Warp: a mutable local, not a constant
        lvl2 = lvl
        i2 = i
        j2 = j
        if wp.static(not stochastic_lod):
            if f > F(0.0):
                lv2 = d + 1
                lvl2, i2, j2 = pick(levels, lv2, s, t, axes, src, sp, key, px, py, k, SECOND_LEVEL_STREAM, max_texels)
        return lv, lvl, i, j, lv2, lvl2, i2, j2

    return draws
