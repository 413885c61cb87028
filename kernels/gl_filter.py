"""GL's texture filtering as ``@wp.func`` pieces: within one level, across levels, and the result's format.

GL 4.6 §8.14: magnification filters level 0 with ``mag_filter``; minification uses ``min_filter``,
choosing and blending mip levels as §8.14.3 says. The 2D lookup kernels (kernels/sample2d.py), the
anisotropic probes (kernels/aniso.py), the cube maps (kernels/cube_sample.py) and the texel traces
(kernels/trace.py) compose these.

Implementation profiles are knobs of the same pieces (:class:`~sampling.kernels.types.FilterKnobs`,
docs/profiles.md), each a variant chosen when the kernel is built; the defaults compile to GL's:

- nearest-mip rounding: ``spec`` ceil(λ + 1/2) − 1, ``half_up`` floor(λ + 1/2) (softpipe, Warp's
  builtin), ``even`` round half to even (llvmpipe's lp_build_iround), ``exponent`` the level the LOD
  pre-pass computed from ρ²'s exponent (llvmpipe without bias or LOD clamps).
- fixed-point filtering: bilinear weights round(w·2^b)/2^b and the mip fraction floor(f·2^b)/2^b,
  output rounded to ``output_bits``-bit unorm.
- texel coordinates (``coords``): ``float32`` forms s·size − 1/2 in float32 on the unreduced s
  under REPEAT, as softpipe does; ``float32_pot`` does so on power-of-two sizes and on s − floor(s)
  (float32) on others, as llvmpipe does.
- brilinear: levels blend only in a band of width 1/factor around λ = d + 1/2.
- blend order (``lerp_blend``): the drivers' c1 + f·(c2 − c1) instead of GL's (1 − f)·c1 + f·c2.
"""


import functools

import warp as wp

from sampling.kernels.cubic import make_cubic_level_filter
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.texel import make_texel_funcs, vector_types
from sampling.kernels.types import SPEC_KNOBS, Coords, Filter, FilterKnobs, MipRounding, Wrap


@functools.cache
def make_axis_coord_func(F: type, wrap: Wrap, coords: str):
    """``axis_coord(s, size, half) -> (i, alpha)`` along one axis under the profile's ``coords``.

    ``"exact"``: GL's (s reduced, s·size − half formed in float64; kernels/texel.py). ``"float32"`` under
    REPEAT: softpipe's wrap_linear_repeat / wrap_nearest_repeat, u = s·size − half in float32 on
    the unreduced s; the product is formed in float64 (exact) and rounded once, so no fused
    multiply-add can skip that rounding. |u| >= 2^24 is an integer: reduced modulo size there
    (alpha 0), so the index stays an int32. Other wraps keep the exact arithmetic (softpipe's
    mirror and clamp wraps reduce or clamp first; measured against it). ``"float32_pot"``: the same
    on power-of-two sizes (llvmpipe's lp_build_sample_wrap_linear / _nearest wrap those with an
    AND), and on other sizes the same arithmetic on lp_build_fract_safe's s − floor(s), rounded to
    float32 and kept below 1.
    """
    tx = make_texel_funcs(F, wrap, wrap)
    texel_coord, reduce_s = tx.texel_coord, tx.reduce_u
    if coords == Coords.EXACT or wrap != Wrap.REPEAT:

        @wp.func
        def axis_coord(s: F, size: int, half: F):
            return texel_coord(reduce_s(s), size, half)

        return axis_coord

    reduce_npot = coords == Coords.FLOAT32_POT

    @wp.func
    def axis_coord(s: F, size: int, half: F):
        x = wp.float64(s)
        if wp.static(reduce_npot):
            if (size & (size - 1)) != 0:
                s32 = wp.float32(s)
                x = wp.float64(wp.min(s32 - wp.floor(s32), wp.float32(0.99999994)))
        u = wp.float32(wp.float32(x * wp.float64(size)) - wp.float32(half))
        if not wp.isfinite(u):
            return 0, F(0.0)
        x = wp.float64(u)
        if wp.abs(x) >= wp.float64(16777216.0):
            return int(x - wp.float64(size) * wp.floor(x / wp.float64(size))), F(0.0)
        fx = wp.floor(x)
        return int(fx), F(x - fx)

    return axis_coord


def _plain_taps(linear: bool, wrap_u: Wrap, wrap_v: Wrap, weight_bits: int, coords: Coords) -> bool:
    """True when a level filter is GL's exact NEAREST / LINEAR of kernels/texel.py (no knob changes it)."""
    plain = coords == Coords.EXACT or Wrap.REPEAT not in (wrap_u, wrap_v)
    return plain and (weight_bits == 0 or not linear)


@functools.cache
def make_level_taps(F: type, linear: bool, wrap_u: Wrap, wrap_v: Wrap, weight_bits: int = 0,
                    coords: Coords = Coords.EXACT):  # fmt: skip
    """``taps(lvl, s, t)``: the texels :func:`make_level_filter` reads in level ``lvl`` = (offset, w, h).

    LINEAR: ``(i0, i1, j0, j1, a, b)``, the wrapped columns and rows and the weight fractions
    (texel (i1, j0) weighs a·(1 − b)), after the ``weight_bits`` rounding; NEAREST: ``(i, j)``.
    Indices are −1 or the size for CLAMP_TO_BORDER's border. The level filters and the texel
    traces (kernels/trace.py) both take their taps from here.
    """
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    if _plain_taps(linear, wrap_u, wrap_v, weight_bits, coords):
        return tx.bilinear_taps if linear else tx.nearest_texel
    wrap_i, wrap_j = tx.wrap_u, tx.wrap_v
    coord_s = make_axis_coord_func(F, wrap_u, coords)
    coord_t = make_axis_coord_func(F, wrap_v, coords)
    scale = float(2**weight_bits)
    rounds = weight_bits > 0

    if not linear:

        @wp.func
        def nearest_taps(lvl: wp.vec3i, s: F, t: F):
            iu, au = coord_s(s, lvl[1], F(0.0))
            jv, av = coord_t(t, lvl[2], F(0.0))
            return wrap_i(iu, lvl[1]), wrap_j(jv, lvl[2])

        return nearest_taps

    @wp.func
    def rounded_taps(lvl: wp.vec3i, s: F, t: F):
        w = lvl[1]
        h = lvl[2]
        i0, a = coord_s(s, w, F(0.5))
        j0, b = coord_t(t, h, F(0.5))
        if wp.static(rounds):
            # A weight of 1 after rounding moves the whole tap to the next texel, as fixed-point hardware does.
            a = wp.floor(a * F(scale) + F(0.5)) / F(scale)
            b = wp.floor(b * F(scale) + F(0.5)) / F(scale)
        return wrap_i(i0, w), wrap_i(i0 + 1, w), wrap_j(j0, h), wrap_j(j0 + 1, h), a, b

    return rounded_taps


@functools.cache
def make_level_filter(F: type, linear: bool, wrap_u: Wrap, wrap_v: Wrap, weight_bits: int = 0,
                      coords: Coords = Coords.EXACT):  # fmt: skip
    """``filter(texels, levels, k, s, t, border) -> (color, texels_read)`` within mip level k.

    GL's NEAREST or LINEAR (kernels/texel.py) by default; bilinear weights rounded to
    ``weight_bits`` fraction bits and texel coordinates formed as ``coords`` says
    (:func:`make_axis_coord_func`) under those profile knobs; the taps of :func:`make_level_taps`.
    """
    tx = make_texel_funcs(F, wrap_u, wrap_v)
    V4 = tx.V4
    if _plain_taps(linear, wrap_u, wrap_v, weight_bits, coords):
        texel_filter = tx.bilinear if linear else tx.nearest
        taps = 4 if linear else 1

        @wp.func
        def level_filter(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, border: V4):
            return texel_filter(texels, levels[k], s, t, border), taps

        return level_filter
    level_taps = make_level_taps(F, linear, wrap_u, wrap_v, weight_bits, coords)

    if not linear:

        @wp.func
        def nearest_filter(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, border: V4
        ):
            lvl = levels[k]
            i, j = level_taps(lvl, s, t)
            return tx.fetch(texels, lvl, i, j, border), 1

        return nearest_filter

    @wp.func
    def rounded_level_filter(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, border: V4
    ):
        lvl = levels[k]
        i0, i1, j0, j1, a, b = level_taps(lvl, s, t)
        return tx.bilinear_of(texels, lvl, i0, i1, j0, j1, a, b, border), 4

    return rounded_level_filter


def make_texel_filter(F: type, f: Filter, wrap_u: Wrap, wrap_v: Wrap, knobs: FilterKnobs = SPEC_KNOBS):
    """The within-level filter of ``f`` with ``knobs``: 4x4 cubic (kernels/cubic.py), or GL's NEAREST / LINEAR.

    The cubic filters take ``weight_bits`` (their α rounded) and keep GL's exact coordinates
    (``coords`` models softpipe, which has no cubic filter).
    """
    if f.texel_filter_is_cubic:
        return make_cubic_level_filter(F, f.is_bspline, wrap_u, wrap_v, knobs.weight_bits)
    return make_level_filter(F, f.texel_filter_is_linear, wrap_u, wrap_v, knobs.weight_bits, knobs.coords)


@functools.cache
def make_nearest_level_func(F: type, mip_rounding: str):
    """``nearest_level(lam, q, level_in) -> int`` for one rounding rule (λ > 0 here)."""
    if mip_rounding == MipRounding.SPEC:
        spec = make_lod_funcs(F).nearest_level

        @wp.func
        def nearest_level(lam: F, q: int, level_in: int) -> int:
            return spec(lam, q)

    elif mip_rounding in (MipRounding.HALF_UP, MipRounding.EVEN):
        to_even = mip_rounding == MipRounding.EVEN

        @wp.func
        def nearest_level(lam: F, q: int, level_in: int) -> int:
            x = wp.min(lam, F(q + 1))
            r = wp.floor(x + F(0.5))
            if wp.static(to_even):
                if r - x == F(0.5) and int(r) % 2 != 0:
                    r -= F(1.0)
            return wp.clamp(int(r), 0, q)

    elif mip_rounding == MipRounding.EXPONENT:

        @wp.func
        def nearest_level(lam: F, q: int, level_in: int) -> int:
            return wp.clamp(level_in, 0, q)

    else:
        raise ValueError(f"mip_rounding: expected one of {tuple(MipRounding)}, got {mip_rounding!r}")
    return nearest_level


@functools.cache
def make_mip_blend_func(F: type, fraction_bits: int, brilinear: float):
    """``blend(lam, q) -> (d1, f)``: the first level and the weight of level d1 + 1, for λ > 0.

    GL: d1 = floor(λ), f = frac(λ), (q, 0) once λ >= q. ``fraction_bits`` floors f to that many
    bits; ``brilinear`` (a factor > 1) blends only within 1/(2·factor) of frac(λ) = 1/2 (llvmpipe's
    lp_build_brilinear_lod) and reads one level elsewhere, which is the taps it saves.
    """
    scale = float(2**fraction_bits)
    factor = max(brilinear, 1.0)

    @wp.func
    def blend(lam: F, q: int):
        x = lam
        if wp.static(brilinear > 0.0):
            x = lam + ((F(factor) - F(0.5)) / F(factor) - F(0.5))
        if x >= F(q):
            return q, F(0.0)
        d1 = int(wp.floor(x))
        f = x - F(d1)
        if wp.static(brilinear > 0.0):
            f = wp.max(f * F(factor) + (F(1.0) - F(factor)), F(0.0))
        if wp.static(fraction_bits > 0):
            f = wp.floor(f * F(scale)) / F(scale)
        return d1, f

    return blend


@functools.cache
def make_minify_levels(F: type, min_filter: Filter, knobs: FilterKnobs = SPEC_KNOBS):
    """``minify_levels(lam, q, level_in) -> (k1, k2, f)``: the mip levels minification reads (λ > 0).

    GL 4.6 §8.14.3: level k1, blended with level k2 by weight f for the ``*_MIPMAP_LINEAR`` filters;
    k2 = −1 when one level is read (f = 0 included: GL's sum is then the first level alone). The
    lookups and their texel traces both take their levels from here.
    """
    nearest_level = make_nearest_level_func(F, knobs.mip_rounding)
    blend = make_mip_blend_func(F, knobs.fraction_bits, knobs.brilinear)
    blends, mipmapped = min_filter.blends_levels, min_filter.uses_mipmaps

    @wp.func
    def minify_levels(lam: F, q: int, level_in: int):
        if wp.static(blends):
            d1, f = blend(lam, q)
            if f == F(0.0):
                return d1, -1, f
            return d1, d1 + 1, f
        d = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if wp.static(mipmapped):
            d = nearest_level(lam, q, level_in)
        return d, -1, F(0.0)

    return minify_levels


@functools.cache
def make_mip_filter(F: type, min_filter: Filter, mag, minf, Src: type, knobs: FilterKnobs = SPEC_KNOBS):
    """``mip_filter(texels, levels, q, s, t, lam, src, level_in) -> (color, texels, levels_touched)``.

    GL 4.6 §8.14 over two level filters ``filter(texels, levels, k, s, t, src) -> (color,
    texels_read)``: magnification (λ <= 0) filters level 0 with ``mag``; minification ``minf`` on
    the levels :func:`make_minify_levels` chooses. ``q`` is the last level; ``level_in`` is the
    pre-pass's level, read by ``mip_rounding="exponent"`` only. ``src`` (of type ``Src``) is what
    the level filters need besides the arrays: the 2D border colour (:func:`make_gl_filter`), the
    cube face (kernels/cube_fetch.py).
    """
    minify_levels = make_minify_levels(F, min_filter, knobs)
    V4 = vector_types(F)[1]
    blends, lerp = min_filter.blends_levels, knobs.lerp_blend

    @wp.func
    def mip_filter(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, lam: F,
                   src: Src, level_in: int):  # fmt: skip
        if lam <= F(0.0):
            c, n = mag(texels, levels, 0, s, t, src)
            return c, n, 1
        k1, k2, f = minify_levels(lam, q, level_in)
        c1, n1 = minf(texels, levels, k1, s, t, src)
        if wp.static(blends):
            if k2 >= 0:
                c2, n2 = minf(texels, levels, k2, s, t, src)
                if wp.static(lerp):  # the drivers' operation order (bit-exact against Mesa), not GL's sum
                    return c1 + f * (c2 - c1), n1 + n2, 2
                return (F(1.0) - f) * c1 + f * c2, n1 + n2, 2
        return c1, n1, 1

    return mip_filter


def make_gl_filter(F: type, min_filter: Filter, mag_filter: Filter, wrap_u: Wrap, wrap_v: Wrap,
                   knobs: FilterKnobs = SPEC_KNOBS):  # fmt: skip
    """``gl_filter(texels, levels, q, s, t, lam, border, level_in) -> (color, texels, levels_touched)``.

    :func:`make_mip_filter` over the 2D level filters of ``mag_filter`` and ``min_filter``;
    ``knobs``: the profile's variants of each step (defaults: GL's).
    """
    mag = make_texel_filter(F, mag_filter, wrap_u, wrap_v, knobs)
    minf = make_texel_filter(F, min_filter, wrap_u, wrap_v, knobs)
    return make_mip_filter(F, min_filter, mag, minf, vector_types(F)[1], knobs)


@functools.cache
def make_output_func(F: type, output_bits: int):
    """``finish(c) -> c``: the result rounded to ``output_bits``-bit unorm, as an RGBAn texture returns it."""
    V4 = vector_types(F)[1]
    out_scale = float(2**output_bits - 1)

    @wp.func
    def finish(c: V4) -> V4:
        if wp.static(output_bits > 0):
            r = c
            for k in range(4):
                r[k] = wp.floor(wp.clamp(c[k], F(0.0), F(1.0)) * F(out_scale) + F(0.5)) / F(out_scale)
            return r
        return c

    return finish
