"""Bicubic texel filters within one mip level: Catmull-Rom (VK_EXT_filter_cubic) and the cubic B-spline.

With x = u·w − 1/2 (as GL LINEAR), i = floor(x), α = frac(x), the 4x4 texels i − 1 .. i + 2 (and
likewise along v) are weighted by the product of the per-axis weights

    Catmull-Rom:  ½·[−α³ + 2α² − α,  3α³ − 5α² + 2,  −3α³ + 4α² + α,  α³ − α²]
    B-spline:     ⅙·[(1 − α)³,  3α³ − 6α² + 4,  −3α³ + 3α² + 3α + 1,  α³]

(VK_EXT_filter_cubic's matrix ½[[0, 2, 0, 0], [−1, 0, 1, 0], [2, −5, 4, −1], [−1, 3, −3, 1]] applied
to [1, α, α², α³]; the B-spline's weights are non-negative, so it never overshoots, and blurs more).
Each tap's index goes through the sampler's wrap function exactly as a bilinear tap's does
(kernels/texel.py), so every wrap mode (border included) behaves as it does for LINEAR. On a cube
face the taps go through the cube fetch instead (kernels/cube_fetch.py): seamless across edges and
corners, or clamped to the face. The lookups and the texel traces take the taps and their weights
from ``make_cubic_axis``.
"""

import functools
from typing import Any

import warp as wp

from sampling.kernels.texel import make_coord_func, make_texel_funcs, texel_address, vector_types
from sampling.kernels.types import Wrap


@functools.cache
def make_cubic_weights(F: type, bspline: bool):
    """``weights(alpha) -> vec4``: the four taps' weights of one axis (they sum to 1)."""
    V4 = wp.types.vector(4, F)

    if bspline:

        @wp.func
        def cubic_weights(a: F) -> V4:
            a2 = a * a
            a3 = a2 * a
            b = F(1.0) - a
            six = F(6.0)
            return V4(b * b * b / six, (F(3.0) * a3 - F(6.0) * a2 + F(4.0)) / six,
                      (F(-3.0) * a3 + F(3.0) * a2 + F(3.0) * a + F(1.0)) / six, a3 / six)  # fmt: skip

        return cubic_weights

    @wp.func
    def catmull_rom_weights(a: F) -> V4:
        a2 = a * a
        a3 = a2 * a
        half = F(0.5)
        return V4((-a3 + F(2.0) * a2 - a) * half, (F(3.0) * a3 - F(5.0) * a2 + F(2.0)) * half,
                  (F(-3.0) * a3 + F(4.0) * a2 + a) * half, (a3 - a2) * half)  # fmt: skip

    return catmull_rom_weights


@functools.cache
def make_cubic_level_filter(F: type, bspline: bool, wrap_u: Wrap, wrap_v: Wrap, weight_bits: int = 0):
    """``filter(texels, levels, k, s, t, border) -> (color, 16)``: the 4x4 cubic filter within level k.

    ``weight_bits``: α rounded to that many fraction bits (:func:`make_cubic_axis`).
    """
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    V4 = tx.V4
    axis = make_cubic_axis(F, bspline, weight_bits)

    @wp.func
    def cubic_level_filter(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F,
                           border: V4):  # fmt: skip
        lvl = levels[k]
        w = lvl[1]
        h = lvl[2]
        i0, wu = axis(tx.reduce_u(s), w)
        j0, wv = axis(tx.reduce_v(t), h)
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        for dj in range(4):
            j = tx.wrap_v(j0 + dj, h)
            row = V4(F(0.0), F(0.0), F(0.0), F(0.0))
            for di in range(4):
                row += wu[di] * tx.fetch(texels, lvl, tx.wrap_u(i0 + di, w), j, border)
            c += wv[dj] * row
        return c, 16

    return cubic_level_filter


@functools.cache
def make_cubic_axis(F: type, bspline: bool, weight_bits: int = 0):
    """``axis(x, size) -> (i, weights)``: the first of the four taps i .. i + 3 along one axis and their weights.

    ``x`` is the texel coordinate in [0, 1] (reduced by the wrap mode in 2D, the face's s or t on a
    cube); i = ⌊x·size − ½⌋ − 1. ``weight_bits`` > 0 (a profile's fixed-point knob) rounds α to that
    many fraction bits first, as for bilinear weights; α = 1 then gives the weights of α = 0 one
    texel on, so no tap index moves.
    """
    texel_coord = make_coord_func(F)
    weights = make_cubic_weights(F, bspline)
    scale = float(2**weight_bits)

    @wp.func
    def cubic_axis(x: F, size: int):
        i, a = texel_coord(x, size, F(0.5))
        if wp.static(weight_bits > 0):
            a = wp.floor(a * F(scale) + F(0.5)) / F(scale)
        return i - 1, weights(a)

    return cubic_axis


@functools.cache
def make_cube_cubic_level_filter(F: type, bspline: bool, fetch: Any):
    """``filter(texels, levels, k, s, t, face) -> (color, 16)``: the 4x4 cubic filter within level k of a face.

    ``fetch`` is the cube fetch of the lookup's seamless mode with a reach of two texels
    (``make_cube_fetch(F, seamless, corner, 2)``, kernels/cube_fetch.py); footprints inside the face
    read the level directly.
    """
    V4 = vector_types(F)[1]
    axis = make_cubic_axis(F, bspline)

    @wp.func
    def cube_cubic_level_filter(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F,
                                face: int):  # fmt: skip
        lvl = levels[6 * k + face]
        size = lvl[1]
        i0, wu = axis(s, size)
        j0, wv = axis(t, size)
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        if i0 >= 0 and j0 >= 0 and i0 + 3 < size and j0 + 3 < size:
            # Inside the face (the common case): no edge logic.
            for dj in range(4):
                row = V4(F(0.0), F(0.0), F(0.0), F(0.0))
                for di in range(4):
                    row += wu[di] * texels[texel_address(lvl, i0 + di, j0 + dj)]
                c += wv[dj] * row
            return c, 16
        for dj in range(4):
            row = V4(F(0.0), F(0.0), F(0.0), F(0.0))
            for di in range(4):
                row += wu[di] * fetch(texels, levels, k, face, i0 + di, j0 + dj)
            c += wv[dj] * row
        return c, 16

    return cube_cubic_level_filter

