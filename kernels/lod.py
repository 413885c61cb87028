"""Level of detail (GL 4.6 §8.14.1) and mip-level selection (§8.14.3).

ρ = max(|∂(u·W, v·H)/∂x|, |∂(u·W, v·H)/∂y|), λbase = log2 ρ, λ = clamp(λbase + bias, min_lod, max_lod)
with the bias clamped to ±MAX_TEXTURE_LOD_BIAS (kernels/types.py). λ <= 0 magnifies. NEAREST_MIPMAP levels:
d = ceil(λ + 1/2) − 1 clamped to [0, q]; LINEAR_MIPMAP levels: floor(λ) and floor(λ) + 1 blended by
frac(λ), both q once λ >= q.

The implementation profiles' LOD knobs live here too (docs/profiles.md), each a ``@wp.func`` chosen
when a kernel is built, so the exact variant compiles to GL's formula and nothing else:

- ρ: ``exact`` (lengths of the scaled derivative vectors), ``max_abs`` (max over both axes of
  max(|∂s/∂x|, |∂s/∂y|), the lower bound GL allows; Mesa softpipe), ``sum`` (mu + mv, the upper bound).
- log2: ``exact``; ``piecewise``, llvmpipe's lp_build_fast_log2 applied to ρ² and halved:
  λ = ((e − 1) + m) / 2 for ρ² = m·2^e, m in [1, 2), the sum rounded to F; ``table``, softpipe's
  util_fast_log2 of ρ: e + T[round(256·(m − 1))] with T[i] = log2(1 + i/256) (257 entries).
- exponent level: llvmpipe's nearest-mip level without bias or clamps, (e + 1) >> 1 for ρ² = m·2^e,
  which is round-half-up of the exact log2 ρ.
- per-quad LOD: every sample of an aligned 2x2 block of the sample grid takes the derivatives of the
  block's first sample (llvmpipe keeps element 0 of each quad: lp_build_pack_aos_scalars(..., 0)).
"""


import functools
from types import SimpleNamespace

import numpy as np
import warp as wp

from sampling.kernels.texel import vector_types
from sampling.kernels.types import Log2, Precision, Rho, kernel_factory


@functools.cache
def make_lod_funcs(F: type) -> SimpleNamespace:
    """The λ pieces for scalar type ``F``.

    Returns a namespace with ``@wp.func`` members:
        rho(dx, dy, size) -> F: GL's ρ from the uv derivatives and the level-0 size (W, H).
        lod_base(rho) -> F: log2 ρ; −inf for ρ = 0 and for non-finite ρ that is not +inf (NaN
            derivatives, rejected at the Python boundary, behave like zero derivatives).
        clamp_lod(lam_base, bias, min_lod, max_lod) -> F: λ (``bias`` already clamped).
        nearest_level(lam, q) -> int: the NEAREST_MIPMAP level.
    """
    V2, _ = vector_types(F)

    @wp.func
    def rho(dx: V2, dy: V2, size: V2) -> F:
        # The squares are formed in float64 whatever F is: in float32 they overflow once a scaled
        # derivative passes ~1.8e19 and underflow below ~1e-19 (λ would become ±inf, i.e. max_lod
        # or min_lod, instead of log2 ρ). Squares of float32 values neither overflow nor underflow
        # in float64, so ρ is rounded once, to F (one scalar op more on the CPU; see docs/stability.md).
        ax0 = wp.float64(dx[0]) * wp.float64(size[0])
        ax1 = wp.float64(dx[1]) * wp.float64(size[1])
        ay0 = wp.float64(dy[0]) * wp.float64(size[0])
        ay1 = wp.float64(dy[1]) * wp.float64(size[1])
        return F(wp.sqrt(wp.max(ax0 * ax0 + ax1 * ax1, ay0 * ay0 + ay1 * ay1)))

    @wp.func
    def lod_base(r: F) -> F:
        if r > F(0.0):
            return wp.log2(r)
        return F(-wp.inf)

    @wp.func
    def clamp_lod(lam_base: F, bias: F, min_lod: F, max_lod: F) -> F:
        lam = lam_base + bias
        if not (lam >= min_lod):  # also catches NaN
            return min_lod
        if lam > max_lod:
            return max_lod
        return lam

    @wp.func
    def nearest_level(lam: F, q: int) -> int:
        # λ is finite and > 0 here (minification); capping it at q + 1 keeps the conversion defined
        # whatever max_lod is. ceil(λ + 1/2) − 1 is evaluated as ceil(λ − 1/2), the same in exact
        # arithmetic: λ − 1/2 is exact in float32 for 1/4 <= λ < 2^23, but λ + 1/2 rounds when it
        # crosses a power of two (1.5 + 1 ulp + 0.5 ties to 2.0), which picked level 1 instead of 2.
        return wp.clamp(int(wp.ceil(wp.min(lam, F(q + 1)) - F(0.5))), 0, q)

    return SimpleNamespace(rho=rho, lod_base=lod_base, clamp_lod=clamp_lod, nearest_level=nearest_level)


def log2_table() -> np.ndarray:
    """Softpipe's log2_table: log2(1 + i/256) for i = 0..256, computed in double, stored as float32."""
    return np.log2(1.0 + np.arange(257) / 256.0).astype(np.float32)


# What the drivers' bit-level log2 reads from +inf (exponent field 255 − 127, mantissa 1.0): a ρ or
# ρ² that overflows float32 (|d|·size beyond ~1.8e19 for ρ²) gives λ = 64 (ρ², llvmpipe) or 128
# (ρ, softpipe), beyond every level, instead of −inf (level 0).
INF_BITS_EXPONENT = 128


@functools.cache
def make_float_bits_funcs(F: type) -> SimpleNamespace:
    """The drivers' bit-level log2 pieces, for finite x > 0.

    ``exponent(x) -> int`` = floor(log2 x) exactly; ``mantissa(x, e) -> F`` = x / 2^e;
    ``piecewise_log2(x) -> F`` = (e − 1) + m for x = m·2^e (llvmpipe's lp_build_fast_log2);
    ``table_log2(x, table) -> F`` = e + table[round(256·(m − 1))] (softpipe's util_fast_log2).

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

    @wp.func
    def piecewise_log2(x: F) -> F:
        e = exponent(x)
        return F(e - 1) + mantissa(x, e)

    @wp.func
    def table_log2(x: F, table: wp.array(dtype=F)) -> F:
        e = exponent(x)
        index = int(wp.floor((mantissa(x, e) - F(1.0)) * F(256.0) + F(0.5)))
        return F(e) + table[wp.clamp(index, 0, 256)]

    return SimpleNamespace(exponent=exponent, mantissa=mantissa, piecewise_log2=piecewise_log2,
                           table_log2=table_log2)  # fmt: skip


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
        rho_abs = make_rho_func(F, rho)

        @wp.func
        def rho2(dx: V2, dy: V2, size: V2) -> F:
            r = rho_abs(dx, dy, size)
            return r * r

    else:
        raise ValueError(f"rho: expected one of {tuple(Rho)}, got {rho!r}")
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
    """The λ functions of one (rho, log2) variant (both ``exact``: GL's λ, bit for bit).

    ``lod_base(dx, dy, size, table) -> F`` (λbase), ``exponent_level(dx, dy, size) -> int`` and
    ``lod_from_rho(rho, table) -> F`` (λbase of a given ρ).

    ``table`` is the :func:`log2_table` array (read only by ``log2="table"``). Zero or NaN ρ gives
    −inf, as GL's ``lod_base`` above does; a ρ (ρ²) that overflowed to +inf gives the
    drivers' log2 of +inf's bits (``INF_BITS_EXPONENT``).
    """
    if log2 not in tuple(Log2):
        raise ValueError(f"log2: expected one of {tuple(Log2)}, got {log2!r}")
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
            return bits.piecewise_log2(r2) * F(0.5)

    else:

        @wp.func
        def lod_base(dx: V2, dy: V2, size: V2, table: wp.array(dtype=F)) -> F:
            r = rho_f(dx, dy, size)
            if not r > F(0.0):
                return F(-wp.inf)
            if not wp.isfinite(r):
                return F(INF_BITS_EXPONENT) + table[0]
            return bits.table_log2(r, table)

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
            return bits.piecewise_log2(r2) * F(0.5)
        return bits.table_log2(r, table)

    @wp.func
    def exponent_level(dx: V2, dy: V2, size: V2) -> int:
        r2 = rho2_f(dx, dy, size)
        if not r2 > F(1.0):
            return 0
        if not wp.isfinite(r2):
            return (INF_BITS_EXPONENT + 1) // 2
        return (bits.exponent(r2) + 1) // 2

    return SimpleNamespace(lod_base=lod_base, exponent_level=exponent_level, lod_from_rho=lod_from_rho)


@kernel_factory
def lod_kernel(precision: str, rho: Rho = Rho.EXACT, log2: Log2 = Log2.EXACT, per_quad: bool = False,
               exponent_levels: bool = False):  # fmt: skip
    """The 2D LOD pre-pass: λbase = log2 ρ per sample from its uv derivatives, under the LOD knobs.

    Arguments with the default (GL's) knobs: dx, dy (N vec2), size (W, H) of level 0 as vec2, out
    (N scalars), start index. With any knob set, ``table`` (the 257 :func:`log2_table` scalars) and
    ``image`` (vec2i: width and height of the sample grid, read with ``per_quad``) follow ``size``, and
    ``out_level`` (N int32 exponent levels, length 1 and unwritten without ``exponent_levels``)
    follows ``out``.
    """
    F = Precision(precision).warp
    V2, _ = vector_types(F)
    lod = make_profile_lod_funcs(F, rho, log2)

    if (rho, log2, per_quad, exponent_levels) == (Rho.EXACT, Log2.EXACT, False, False):

        @wp.kernel(enable_backward=False, module="unique")
        def lod_from_grads(
            dx: wp.array(dtype=V2), dy: wp.array(dtype=V2), size: V2, out: wp.array(dtype=F), start: int
        ):
            tid = wp.tid() + start
            out[tid] = lod.lod_base(dx[tid], dy[tid], size, out)  # the exact log2 reads no table

        return lod_from_grads

    @wp.kernel(enable_backward=False, module="unique")
    def lod_from_grads_knobs(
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

    return lod_from_grads_knobs
