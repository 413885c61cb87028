"""Level of detail (GL 4.6 §8.14.1) and mip-level selection (§8.14.3).

ρ = max(|∂(u·W, v·H)/∂x|, |∂(u·W, v·H)/∂y|), λbase = log2 ρ, λ = clamp(λbase + bias, min_lod, max_lod)
with the bias clamped to ±MAX_TEXTURE_LOD_BIAS. λ <= 0 magnifies. NEAREST_MIPMAP levels:
d = ceil(λ + 1/2) − 1 clamped to [0, q]; LINEAR_MIPMAP levels: floor(λ) and floor(λ) + 1 blended by
frac(λ), both q once λ >= q.
"""


import functools
from types import SimpleNamespace

import warp as wp

from sampling.kernels.texel import vector_types

# GL's MAX_TEXTURE_LOD_BIAS as Mesa reports it; the spec requires at least 2.
MAX_TEXTURE_LOD_BIAS = 16.0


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
