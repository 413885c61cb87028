"""Texel addressing: GL wrap modes, texel coordinates and fetches (GL 4.6 §8.14.2, Table 8.20).

``make_texel_funcs(F, wrap_u, wrap_v)`` returns the ``@wp.func`` pieces for one scalar type and one
pair of wrap modes; every 2D and cube kernel composes these, so the addressing rules live here once.

Float32 care: ``u·W − 1/2`` loses sub-texel bits once ``|u·W|`` is large. Periodic modes first
reduce ``s`` to (−period, period) (``s − floor(s)`` is exact for |s| >= 1, and smaller ``s`` is left
alone, since ``1 + s`` would round away its low bits), clamping modes clamp ``s`` to [−2, 2] (every
texel index beyond that clamps to the same edge or border texel), and ``s·size − 1/2`` is formed in
float64, where it is exact, so the fraction α carries one rounding to ``F`` instead of the error of
``u·W``'s float32 rounding (see docs/conventions.md).
"""

import functools
from types import SimpleNamespace

import numpy as np
import warp as wp

from sampling.kernels.types import Wrap

# Texels are stored in TILE x TILE tiles, row-major tiles of row-major texels (docs/architecture.md):
# a footprint that walks diagonally across a level then stays within few cache lines, as GPU
# texture layouts do. Measured on the rotated benchmark pattern: +40% bilinear throughput over
# plain row-major (and -25% on the screen-aligned pattern, which row-major favours).
TILE_SHIFT = 3
TILE = 1 << TILE_SHIFT


@wp.func
def texel_address(lvl: wp.vec3i, i: int, j: int) -> int:
    """Index of texel (i, j), 0 <= i < w, 0 <= j < h, of the level ``lvl = (offset, w, h)``."""
    tiles_w = (lvl[1] + (TILE - 1)) >> TILE_SHIFT
    tile = (j >> TILE_SHIFT) * tiles_w + (i >> TILE_SHIFT)
    return lvl[0] + (tile << (2 * TILE_SHIFT)) + ((j & (TILE - 1)) << TILE_SHIFT) + (i & (TILE - 1))


def vector_types(F: type) -> tuple[type, type]:
    """The 2- and 4-vectors of scalar type ``F`` (wp.float32 or wp.float64)."""
    return wp.types.vector(2, F), wp.types.vector(4, F)


@wp.func
def wrap_period(i: int, period: int) -> int:
    """``i`` modulo ``period`` in [0, period), for any integer ``i``.

    The texel indices of a reduced coordinate (and its bilinear neighbour) lie in [−period, 2·period),
    where one conditional step is exact; only other indices pay for the modulo, an integer division
    of 14-30 cycles on x86 that four wraps per bilinear tap made a large part of a lookup's arithmetic.
    """
    r = i
    if r < 0:
        r += period
    elif r >= period:
        r -= period
    if r < 0 or r >= period:
        r = i % period
        if r < 0:
            r += period
    return r


@functools.cache
def make_finite_func(F: type):
    """``finite(x) -> bool``: x is neither ±inf nor NaN, inline.

    ``wp.isfinite`` is a call into Warp's runtime on the CPU (with a vzeroupper around it); the
    comparison is the same predicate (false for NaN, since every comparison with NaN is).
    """
    largest = float(np.finfo(np.float32 if F == wp.float32 else np.float64).max)

    @wp.func
    def finite(x: F) -> bool:
        return wp.abs(x) <= F(largest)

    return finite


@functools.cache
def make_wrap_func(wrap: Wrap):
    """The integer wrap function of one mode: ``wrap(i, size) -> i'`` (Table 8.20).

    Out-of-range results are possible only for CLAMP_TO_BORDER (−1 or size), meaning "border".
    """
    if wrap == Wrap.REPEAT:

        @wp.func
        def wrap_index(i: int, size: int) -> int:
            return wrap_period(i, size)

    elif wrap == Wrap.CLAMP_TO_EDGE:

        @wp.func
        def wrap_index(i: int, size: int) -> int:
            return wp.clamp(i, 0, size - 1)

    elif wrap == Wrap.CLAMP_TO_BORDER:

        @wp.func
        def wrap_index(i: int, size: int) -> int:
            return wp.clamp(i, -1, size)

    elif wrap == Wrap.MIRRORED_REPEAT:

        @wp.func
        def wrap_index(i: int, size: int) -> int:
            a = wrap_period(i, 2 * size) - size
            if a < 0:
                a = -(1 + a)
            return (size - 1) - a

    elif wrap == Wrap.MIRROR_CLAMP_TO_EDGE:

        @wp.func
        def wrap_index(i: int, size: int) -> int:
            a = i
            if a < 0:
                a = -(1 + a)
            return wp.clamp(a, 0, size - 1)

    else:  # pragma: no cover - the enum is closed
        raise ValueError(f"wrap: unsupported mode {wrap!r}")
    return wrap_index


@functools.cache
def make_reduce_func(F: type, wrap: Wrap):
    """``reduce(s) -> s'``: a coordinate that addresses the same texels with fewer bits to lose.

    Non-finite ``s`` (which the Python boundary rejects) maps to 0, so no input can reach an
    undefined float-to-int conversion.
    """
    finite = make_finite_func(F)
    if wrap == Wrap.REPEAT:

        @wp.func
        def reduce_coord(s: F) -> F:
            if not finite(s):
                return F(0.0)
            if s >= F(1.0) or s < F(-1.0):  # exact only for |s| >= 1; smaller s need no reduction
                return s - wp.floor(s)
            return s

    elif wrap == Wrap.MIRRORED_REPEAT:

        @wp.func
        def reduce_coord(s: F) -> F:
            if not finite(s):
                return F(0.0)
            if s >= F(2.0) or s < F(-2.0):  # exact only for |s| >= 2
                return s - F(2.0) * wp.floor(s * F(0.5))
            return s

    else:

        @wp.func
        def reduce_coord(s: F) -> F:
            if not finite(s):
                return F(0.0)
            return wp.clamp(s, F(-2.0), F(2.0))

    return reduce_coord


@functools.cache
def make_coord_func(F: type):
    """``texel_coord(f, size, half) -> (i, alpha)`` with i + alpha = f·size − half, 0 <= alpha < 1.

    ``half`` is 0.5 for LINEAR (GL's u − 1/2) and 0 for NEAREST; ``f`` must be reduced (|f| <= 2).
    The product is formed in float64 whatever ``F`` is: a float32 ``f`` times an integer size below
    2^24 is exact there, so i is exact and alpha is rounded once, to ``F``. On the CPU (scalar code)
    this costs the same as float32 arithmetic and less than a float32 two-product.
    """

    @wp.func
    def texel_coord(f: F, size: int, half: F):
        x = wp.float64(f) * wp.float64(size) - wp.float64(half)
        fx = wp.floor(x)
        return int(fx), F(x - fx)

    return texel_coord


# Below this |s·size| (exact in float32 for a power-of-two size), s·size − 1/2 and its neighbour fit an int32.
UNREDUCED_LIMIT = 2.0**30


@functools.cache
def make_linear_axis_func(F: type, wrap: Wrap):
    """``linear_axis(s, size) -> (i0, i1, alpha)``: GL LINEAR's two texel indices (wrapped) and weight.

    Float32 under REPEAT with a power-of-two size (every level of a power-of-two texture) and
    |s·size| below ``UNREDUCED_LIMIT``: s is not reduced and the wrap is a mask. s·size − 1/2 is
    exact in float64 for any float32 s with |s| >= 1 (at most 25 significant bits), smaller s are
    not reduced on the other path either, and moving s by whole periods moves i by multiples of
    size and leaves alpha as it is: the result is the reduced path's, bit for bit, in about half its
    instructions (no floor and subtraction for the reduction, a mask instead of two wraps). Float64
    keeps the reduction, since s·size − 1/2 of a 53-bit s can round where the reduced one does not.
    """
    reduce_s = make_reduce_func(F, wrap)
    texel_coord = make_coord_func(F)
    wrap_i = make_wrap_func(wrap)
    fast = wrap == Wrap.REPEAT and F == wp.float32

    @wp.func
    def linear_axis(s: F, size: int):
        if wp.static(fast):
            # NaN and ±inf fail the comparison and take the reduction, which maps them to 0.
            if (size & (size - 1)) == 0 and wp.abs(s) * F(size) < F(UNREDUCED_LIMIT):
                i, a = texel_coord(s, size, F(0.5))
                return i & (size - 1), (i + 1) & (size - 1), a
        i0, a0 = texel_coord(reduce_s(s), size, F(0.5))
        return wrap_i(i0, size), wrap_i(i0 + 1, size), a0

    return linear_axis


@functools.cache
def make_texel_funcs(F: type, wrap_u: Wrap, wrap_v: Wrap) -> SimpleNamespace:
    """The addressing and filtering pieces for scalar type ``F`` and wrap modes (u, v).

    Returns a namespace with ``@wp.func`` members:
        fetch(texels, lvl, i, j, border) -> vec4: texel (i, j) of the level ``lvl = (offset, w, h)``,
            or ``border`` when (i, j) is outside it. (i, j) must come from this namespace's wrap
            functions, which keep them in bounds for any integer input.
        nearest(texels, lvl, s, t, border) -> vec4: GL NEAREST within one level.
        bilinear(texels, lvl, s, t, border) -> vec4: GL LINEAR within one level.
        bilinear_of(texels, lvl, i0, i1, j0, j1, α, β, border) -> vec4: the same weighted sum of given taps.
        nearest_texel(lvl, s, t) -> (i, j) and bilinear_taps(lvl, s, t) -> (i0, i1, j0, j1, α, β):
            the texels those two read (what a texel trace records).
    """
    V2, V4 = vector_types(F)
    wrap_i = make_wrap_func(wrap_u)
    wrap_j = make_wrap_func(wrap_v)
    reduce_s = make_reduce_func(F, wrap_u)
    reduce_t = make_reduce_func(F, wrap_v)
    texel_coord = make_coord_func(F)
    linear_u = make_linear_axis_func(F, wrap_u)
    linear_v = make_linear_axis_func(F, wrap_v)

    # Only CLAMP_TO_BORDER's wrap yields indices outside the level (meaning "border"); every other
    # wrap function maps any integer into [0, size − 1], so only border axes pay for the check.
    border_u = wrap_u == Wrap.CLAMP_TO_BORDER
    border_v = wrap_v == Wrap.CLAMP_TO_BORDER

    @wp.func
    def fetch(texels: wp.array(dtype=V4), lvl: wp.vec3i, i: int, j: int, border: V4) -> V4:
        if wp.static(border_u):
            if i < 0 or i >= lvl[1]:
                return border
        if wp.static(border_v):
            if j < 0 or j >= lvl[2]:
                return border
        return texels[texel_address(lvl, i, j)]

    @wp.func
    def nearest_texel(lvl: wp.vec3i, s: F, t: F):
        """The texel (i, j) GL NEAREST reads, wrapped."""
        iu, au = texel_coord(reduce_s(s), lvl[1], F(0.0))
        jv, av = texel_coord(reduce_t(t), lvl[2], F(0.0))
        return wrap_i(iu, lvl[1]), wrap_j(jv, lvl[2])

    @wp.func
    def nearest(texels: wp.array(dtype=V4), lvl: wp.vec3i, s: F, t: F, border: V4) -> V4:
        i, j = nearest_texel(lvl, s, t)
        return fetch(texels, lvl, i, j, border)

    @wp.func
    def bilinear_taps(lvl: wp.vec3i, s: F, t: F):
        """GL LINEAR's texels (i0, i1, j0, j1), wrapped, and the weights (α, β) of i1 and j1."""
        i0, i1, a = linear_u(s, lvl[1])
        j0, j1, b = linear_v(t, lvl[2])
        return i0, i1, j0, j1, a, b

    @wp.func
    def bilinear_of(texels: wp.array(dtype=V4), lvl: wp.vec3i, i0: int, i1: int, j0: int, j1: int, a: F, b: F,
                    border: V4) -> V4:  # fmt: skip
        t00 = fetch(texels, lvl, i0, j0, border)
        t10 = fetch(texels, lvl, i1, j0, border)
        t01 = fetch(texels, lvl, i0, j1, border)
        t11 = fetch(texels, lvl, i1, j1, border)
        one = F(1.0)
        return ((one - a) * (one - b)) * t00 + (a * (one - b)) * t10 + ((one - a) * b) * t01 + (a * b) * t11

    @wp.func
    def bilinear(texels: wp.array(dtype=V4), lvl: wp.vec3i, s: F, t: F, border: V4) -> V4:
        i0, i1, j0, j1, a, b = bilinear_taps(lvl, s, t)
        return bilinear_of(texels, lvl, i0, i1, j0, j1, a, b, border)

    return SimpleNamespace(
        V2=V2, V4=V4, fetch=fetch, nearest=nearest, bilinear=bilinear, bilinear_of=bilinear_of, texel_coord=texel_coord,
        nearest_texel=nearest_texel, bilinear_taps=bilinear_taps,
        wrap_u=wrap_i, wrap_v=wrap_j, reduce_u=reduce_s, reduce_v=reduce_t,
    )
