"""LOD variants of implementation profiles: approximate ρ, approximate log2, per-quad LOD.

Each variant is a ``@wp.func`` chosen when the kernel is built (part of its cache key), so a
profile's LOD pre-pass holds only the code it runs. The exact variants are the foundation's
(``sampling.kernels.lod``); see docs/profiles.md for where each approximation comes from.

- ρ: ``exact`` (lengths of the scaled derivative vectors), ``max_abs`` (max over both axes of
  max(|∂s/∂x|, |∂s/∂y|), the lower bound GL allows; Mesa softpipe), ``sum`` (mu + mv, the upper bound).
- log2: ``exact``; ``piecewise``, llvmpipe's lp_build_fast_log2 applied to ρ² and halved:
  λ = ((e − 1) + m) / 2 for ρ² = m·2^e, m in [1, 2), the sum rounded to F; ``table``, softpipe's
  util_fast_log2 of ρ: e + T[round(256·(m − 1))] with T[i] = log2(1 + i/256) (257 entries).
- exponent level: llvmpipe's nearest-mip level without bias or clamps, (e + 1) >> 1 for ρ² = m·2^e,
  which is round-half-up of the exact log2 ρ.
"""


import functools
from types import SimpleNamespace

import numpy as np
import warp as wp

from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.texel import vector_types
from sampling.profiles import LOG2_MODES, RHO_MODES


def log2_table() -> np.ndarray:
    """Softpipe's log2_table: log2(1 + i/256) for i = 0..256, computed in double, stored as float32."""
    return np.log2(1.0 + np.arange(257) / 256.0).astype(np.float32)


# What the drivers' bit-level log2 reads from +inf (exponent field 255 − 127, mantissa 1.0): a ρ or
# ρ² that overflows float32 (|d|·size beyond ~1.8e19 for ρ²) gives λ = 64 (ρ², llvmpipe) or 128
# (ρ, softpipe), beyond every level, instead of −inf (level 0).
INF_BITS_EXPONENT = 128


@functools.cache
def make_float_bits_funcs(F: type) -> SimpleNamespace:
    """``exponent(x) -> int`` = floor(log2 x) exactly, and ``mantissa(x, e) -> F`` = x / 2^e, for x > 0.

    Warp has no float bit casts, so the exponent comes from log2 and is corrected against exact
    powers of two (pow(2, e) is exact for integer e in the normal range).
    """

    @wp.func
    def exponent(x: F) -> int:
        e = int(wp.floor(wp.log2(x)))
        p = wp.pow(F(2.0), F(e))
        if p > x:
            e -= 1
        elif p * F(2.0) <= x:
            e += 1
        return e

    @wp.func
    def mantissa(x: F, e: int) -> F:
        return x / wp.pow(F(2.0), F(e))

    return SimpleNamespace(exponent=exponent, mantissa=mantissa)


@functools.cache
def make_rho2_func(F: type, rho: str):
    """``rho2(dx, dy, size) -> F``: ρ² of the chosen ρ (exact: without the square root)."""
    V2, _ = vector_types(F)
    if rho == "exact":

        @wp.func
        def rho2(dx: V2, dy: V2, size: V2) -> F:
            ax = wp.cw_mul(dx, size)
            ay = wp.cw_mul(dy, size)
            return wp.max(wp.dot(ax, ax), wp.dot(ay, ay))

    elif rho in ("max_abs", "sum"):
        use_sum = rho == "sum"

        @wp.func
        def rho2(dx: V2, dy: V2, size: V2) -> F:
            mu = wp.max(wp.abs(dx[0]), wp.abs(dy[0])) * size[0]
            mv = wp.max(wp.abs(dx[1]), wp.abs(dy[1])) * size[1]
            r = wp.max(mu, mv)
            if wp.static(use_sum):
                r = mu + mv
            return r * r

    else:
        raise ValueError(f"rho: expected one of {RHO_MODES}, got {rho!r}")
    return rho2


@functools.cache
def make_rho_func(F: type, rho: str):
    """``rho(dx, dy, size) -> F``: ρ itself (max_abs / sum need no square root)."""
    V2, _ = vector_types(F)
    if rho == "exact":
        return make_lod_funcs(F).rho
    use_sum = rho == "sum"

    @wp.func
    def rho_abs(dx: V2, dy: V2, size: V2) -> F:
        mu = wp.max(wp.abs(dx[0]), wp.abs(dy[0])) * size[0]
        mv = wp.max(wp.abs(dx[1]), wp.abs(dy[1])) * size[1]
        r = wp.max(mu, mv)
        if wp.static(use_sum):
            r = mu + mv
        return r

    return rho_abs


@functools.cache
def make_profile_lod_funcs(F: type, rho: str, log2: str) -> SimpleNamespace:
    """The λ functions of one (rho, log2) variant.

    ``lod_base(dx, dy, size, table) -> F`` (λbase), ``exponent_level(dx, dy, size) -> int`` and
    ``lod_from_rho(rho, table) -> F`` (λbase of a given ρ).

    ``table`` is the :func:`log2_table` array (read only by ``log2="table"``). Zero or NaN ρ gives
    −inf, as the foundation's ``lod_base`` does; a ρ (ρ²) that overflowed to +inf gives the
    drivers' log2 of +inf's bits (``INF_BITS_EXPONENT``).
    """
    if log2 not in LOG2_MODES:
        raise ValueError(f"log2: expected one of {LOG2_MODES}, got {log2!r}")
    V2, _ = vector_types(F)
    bits = make_float_bits_funcs(F)
    base = make_lod_funcs(F)
    rho2_f = make_rho2_func(F, rho)
    rho_f = make_rho_func(F, rho)

    if log2 == "exact":

        @wp.func
        def lod_base(dx: V2, dy: V2, size: V2, table: wp.array(dtype=F)) -> F:
            return base.lod_base(rho_f(dx, dy, size))

    elif log2 == "piecewise":

        @wp.func
        def lod_base(dx: V2, dy: V2, size: V2, table: wp.array(dtype=F)) -> F:
            r2 = rho2_f(dx, dy, size)
            if not r2 > F(0.0):  # zero or NaN
                return F(-wp.inf)
            if not wp.isfinite(r2):
                return F(INF_BITS_EXPONENT) * F(0.5)
            e = bits.exponent(r2)
            return (F(e - 1) + bits.mantissa(r2, e)) * F(0.5)

    else:

        @wp.func
        def lod_base(dx: V2, dy: V2, size: V2, table: wp.array(dtype=F)) -> F:
            r = rho_f(dx, dy, size)
            if not r > F(0.0):
                return F(-wp.inf)
            if not wp.isfinite(r):
                return F(INF_BITS_EXPONENT) + table[0]
            e = bits.exponent(r)
            index = int(wp.floor((bits.mantissa(r, e) - F(1.0)) * F(256.0) + F(0.5)))
            return F(e) + table[wp.clamp(index, 0, 256)]

    @wp.func
    def lod_from_rho(r: F, table: wp.array(dtype=F)) -> F:
        # λbase of a ρ given directly (cube maps' max-component ρ), with this profile's log2
        if not (r > F(0.0) and wp.isfinite(r)):
            return F(-wp.inf)
        if wp.static(log2 == "exact"):
            return wp.log2(r)
        if wp.static(log2 == "piecewise"):
            r2 = r * r
            if not wp.isfinite(r2):
                return F(INF_BITS_EXPONENT) * F(0.5)
            e2 = bits.exponent(r2)
            return (F(e2 - 1) + bits.mantissa(r2, e2)) * F(0.5)
        e = bits.exponent(r)
        index = int(wp.floor((bits.mantissa(r, e) - F(1.0)) * F(256.0) + F(0.5)))
        return F(e) + table[wp.clamp(index, 0, 256)]

    @wp.func
    def exponent_level(dx: V2, dy: V2, size: V2) -> int:
        r2 = rho2_f(dx, dy, size)
        if not r2 > F(1.0):
            return 0
        if not wp.isfinite(r2):
            return (INF_BITS_EXPONENT + 1) // 2
        return (bits.exponent(r2) + 1) // 2

    return SimpleNamespace(lod_base=lod_base, exponent_level=exponent_level, lod_from_rho=lod_from_rho)


@functools.cache
def profile_lod_kernel(precision: str, rho: str, log2: str, per_quad: bool, exponent_levels: bool):
    """The LOD pre-pass of a profile: λbase (and the exponent level) per sample.

    Arguments, in order: dx, dy (N vec2), size (W, H) as vec2, table (257 scalars), image (vec2i:
    width and height of the sample grid, read with ``per_quad``), out (N scalars), out_level (N
    int32, length 1 and unwritten without ``exponent_levels``), start index.

    With ``per_quad`` every sample of an aligned 2x2 block of the (height, width) grid takes the
    derivatives of the block's first sample (row 2a, column 2b): llvmpipe's per-quad LOD keeps
    element 0 of each quad (lp_build_pack_aos_scalars(..., 0)).
    """
    F = wp.float32 if precision == "float32" else wp.float64
    V2, _ = vector_types(F)
    lod = make_profile_lod_funcs(F, rho, log2)

    @wp.kernel(enable_backward=False, module="unique")
    def profile_lod(
        dx: wp.array(dtype=V2),
        dy: wp.array(dtype=V2),
        size: V2,
        table: wp.array(dtype=F),
        image: wp.vec2i,
        out: wp.array(dtype=F),
        out_level: wp.array(dtype=wp.int32),
        start: int,
    ):
        tid = wp.tid() + start
        src = tid
        if wp.static(per_quad):
            col = tid % image[0]
            row = (tid // image[0]) % image[1]
            src = tid - (row % 2) * image[0] - (col % 2)
        out[tid] = lod.lod_base(dx[src], dy[src], size, table)
        if wp.static(exponent_levels):
            out_level[tid] = wp.int32(lod.exponent_level(dx[src], dy[src], size))

    return profile_lod
