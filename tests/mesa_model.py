"""A NumPy model of 2D textureGrad on float textures: GL 4.6 exact, and Mesa 22.3's llvmpipe and softpipe.

Written from the GL 4.6 formulas (§8.14) and from reading Mesa 22.3's sampler code (see
docs/profiles.md for where each behaviour comes from), independently of texsim's kernels, so the
GL cross-check can tell a wrong model of a driver (this file vs GL) from a wrong kernel (texsim
vs this file). Texel filtering is done in float64 from float32-exact texel coordinates; LOD
arithmetic is done in float32 where the driver does it in float32, because λ's rounding decides
mip levels.
"""

from __future__ import annotations

import numpy as np

f32 = np.float32


# ---------------------------------------------------------------------------------------------
# log2 variants


def log2_fast(x: np.ndarray) -> np.ndarray:
    """llvmpipe's lp_build_fast_log2: (exponent − 1) + mantissa in [1, 2), added in float32."""
    x = np.asarray(x, dtype=f32)
    m, e = np.frexp(x)  # x = m·2^e, m in [0.5, 1)
    out = (e - 2).astype(f32) + (2 * m).astype(f32)
    return np.where(x > 0, out, f32(-np.inf)).astype(f32)


_LOG2_TABLE = np.log2(1.0 + np.arange(257) / 256.0).astype(f32)


def log2_table(x: np.ndarray) -> np.ndarray:
    """softpipe's util_fast_log2: exponent + log2_table[mantissa rounded to 8 bits] (257 entries)."""
    x = np.ascontiguousarray(x, dtype=f32)
    bits = x.view(np.int32)
    epart = (((bits & 0x7F800000) >> 23) - 127).astype(f32)
    index = ((bits & 0x007FFFFF) + (1 << 14)) >> 15
    return (epart + _LOG2_TABLE[index]).astype(f32)


# ---------------------------------------------------------------------------------------------
# LOD selection


def quantize_lod_bias(bias: float) -> float:
    """Mesa's util_quantize_lod_bias: clamp to [−16, 16], roundf(bias·256)/256 (half away from 0)."""
    b = float(np.clip(bias, -16.0, 16.0)) * 256.0
    return float(np.sign(b) * np.floor(abs(b) + 0.5) / 256.0)


def _quad_broadcast(a: np.ndarray) -> np.ndarray:
    """Give every pixel of each aligned 2x2 quad the value of the quad's pixel (2a, 2b)."""
    out = a.copy()
    out[1::2, :] = a[0::2, :][: out[1::2, :].shape[0]]
    out[:, 1::2] = out[:, 0::2][:, : out[:, 1::2].shape[1]]
    return out


def select_levels(ddx: np.ndarray, ddy: np.ndarray, size: tuple[int, int], n_levels: int, min_filter: str,
                  *, lod_bias: float = 0.0, min_lod: float = -1000.0, max_lod: float = 1000.0,
                  driver: str = "spec", per_quad: bool = False) -> tuple[np.ndarray, ...]:
    """Per pixel (level0, level1, weight of level1, magnify) as ``driver`` computes them.

    Args:
        ddx: (..., 2) derivatives of (u, v) along x, normalised coordinates.
        ddy: (..., 2) along y.
        size: (W, H) of level 0.
        n_levels: Number of mip levels present.
        min_filter: GL minification filter name.
        lod_bias: GL_TEXTURE_LOD_BIAS.
        min_lod: GL_TEXTURE_MIN_LOD.
        max_lod: GL_TEXTURE_MAX_LOD.
        driver: ``"spec"``, ``"llvmpipe"`` or ``"softpipe"``.
    """
    W, H = size
    last = n_levels - 1
    mip = min_filter.split("_mipmap_")[1] if "_mipmap_" in min_filter else "none"
    if driver == "spec":
        ux, vx, uy, vy = (np.asarray(a, np.float64) for a in (ddx[..., 0] * W, ddx[..., 1] * H,
                                                               ddy[..., 0] * W, ddy[..., 1] * H))
        rho = np.maximum(np.hypot(ux, vx), np.hypot(uy, vy))
        with np.errstate(divide="ignore"):
            lam = np.log2(rho) + lod_bias
        lam = np.clip(lam, min_lod, max_lod)
        magnify = lam <= 0
        if mip == "nearest":
            lvl = np.clip(np.ceil(lam + 0.5) - 1, 0, last).astype(int)
            return lvl, lvl, np.zeros_like(lam), magnify
        if mip == "linear":
            fl = np.floor(lam)
            l0 = np.clip(fl, 0, last).astype(int)
            l1 = np.clip(fl + 1, 0, last).astype(int)
            frac = np.where(fl >= last, 0.0, lam - fl)
            return l0, l1, np.where(magnify, 0.0, frac), magnify
        zero = np.zeros(lam.shape, int)
        return zero, zero, np.zeros_like(lam), magnify

    # Gallium: st/mesa passes min_lod = max(GL min_lod, 0); glTexParameter stores the bias through
    # util_quantize_lod_bias (nearest 1/256, clamped to ±16).
    g_min = f32(max(min_lod, 0.0))
    g_max = f32(max_lod)
    g_bias = f32(quantize_lod_bias(lod_bias))
    dx, dy = np.asarray(ddx, f32), np.asarray(ddy, f32)
    Wf, Hf = f32(W), f32(H)
    if driver == "softpipe":
        # compute_lambda_2d_explicit_gradients: max-abs ρ, util_fast_log2; no sampler bias under TXD.
        maxx = np.maximum(np.abs(dx[..., 0]), np.abs(dy[..., 0])) * Wf
        maxy = np.maximum(np.abs(dx[..., 1]), np.abs(dy[..., 1])) * Hf
        lam = log2_table(np.maximum(maxx, maxy))
        lam = np.clip(lam, g_min, g_max)  # compute_lambda_lod
        magnify = lam <= 0
        if mip == "nearest":
            lvl = np.minimum((lam + f32(0.5)).astype(np.int64), last)
            return lvl, lvl, np.zeros(lam.shape), magnify
        if mip == "linear":
            l0 = lam.astype(np.int64)  # (int)lod
            top = l0 >= last
            frac = (lam - np.floor(lam)).astype(np.float64)
            return (np.where(top, last, l0), np.where(top, last, l0 + 1), np.where(top | magnify, 0.0, frac),
                    magnify)
        zero = np.zeros(lam.shape, int)
        return zero, zero, np.zeros(lam.shape), magnify

    if driver != "llvmpipe":
        raise ValueError(f"unknown driver {driver!r}")
    # lp_build_rho with no_rho_approx (the default since GALLIVM_PERF_RHO_APPROX is opt-in):
    # ρ² = max(ux² + vx², uy² + vy²) in float32, per pixel, then the quad takes pixel 0's value.
    ux, vx, uy, vy = dx[..., 0] * Wf, dx[..., 1] * Hf, dy[..., 0] * Wf, dy[..., 1] * Hf
    rho2 = np.maximum(ux * ux + vx * vx, uy * uy + vy * vy).astype(f32)
    if per_quad:
        rho2 = _quad_broadcast(rho2)
    simple = lod_bias == 0.0 and g_min <= 0 and g_max >= 14  # no post-log2 adjustment in the shader
    if mip == "none":
        zero = np.zeros(rho2.shape, int)
        return zero, zero, np.zeros(rho2.shape), ~(rho2 > 1)
    if mip == "nearest" and simple:
        _, e = np.frexp(rho2)  # exponent(ρ²) + 1
        lvl = np.clip((e - 1 + 1) >> 1, 0, last)
        magnify = rho2 <= 1
        return lvl, lvl, np.zeros(rho2.shape), magnify
    lam = (log2_fast(rho2) * f32(0.5)).astype(f32)
    if g_bias != 0:
        lam = (lam + g_bias).astype(f32)
    if g_max < 14:
        lam = np.minimum(lam, g_max)
    if g_min > 0:
        lam = np.maximum(lam, g_min)
    magnify = ~(lam > 0)
    if mip == "nearest":
        lvl = np.clip(np.rint(lam), 0, last).astype(int)  # lp_build_iround: cvtps2dq, ties to even
        return lvl, lvl, np.zeros(lam.shape), magnify
    if mip == "linear":
        fl = np.floor(lam)
        l0 = fl.astype(np.int64)
        frac = (lam - fl).astype(np.float64)
        low, top = l0 < 0, l0 >= last
        l0c = np.clip(l0, 0, last)
        l1c = np.where(low | top, l0c, np.minimum(l0 + 1, last))
        return l0c, l1c, np.where(low | top, 0.0, frac), magnify
    zero = np.zeros(lam.shape, int)
    return zero, zero, np.zeros(lam.shape), magnify


# ---------------------------------------------------------------------------------------------
# Texel filtering (GL 4.6 §8.14.2, wrap modes of Table 8.20)


def _wrap(i: np.ndarray, n: int, mode: str) -> np.ndarray:
    """Integer texel index after the wrap mode; -1 marks a border texel."""
    if mode == "repeat":
        return np.mod(i, n)
    if mode == "clamp_to_edge":
        return np.clip(i, 0, n - 1)
    if mode == "clamp_to_border":
        return np.where((i < 0) | (i >= n), -1, i)
    if mode == "mirrored_repeat":
        m = np.mod(i, 2 * n)
        return np.where(m >= n, 2 * n - 1 - m, m)
    if mode == "mirror_clamp_to_edge":
        return np.clip(np.where(i < 0, -1 - i, i), 0, n - 1)
    raise ValueError(f"unknown wrap {mode!r}")


def _fetch(level: np.ndarray, i: np.ndarray, j: np.ndarray, border: np.ndarray) -> np.ndarray:
    h, w = level.shape[:2]
    out = level[np.clip(j, 0, h - 1), np.clip(i, 0, w - 1)].astype(np.float64)
    return np.where(((i < 0) | (j < 0))[..., None], border, out)


def _texel_space(s: np.ndarray, size: int, half: float, wrap: str, driver: str) -> np.ndarray:
    """s·size − half as ``driver`` forms it.

    Exact (float64) for the spec and for wraps other than REPEAT. Under REPEAT both Mesa drivers
    use float32: softpipe's wrap_linear_repeat / wrap_nearest_repeat multiply and subtract on the
    unreduced s; llvmpipe's lp_build_sample_wrap_linear / _nearest do the same on power-of-two sizes
    (the wrap is then an AND) and reduce first on other sizes (lp_build_fract_safe: s − floor(s),
    kept below 1).
    """
    if wrap != "repeat" or driver == "spec":
        return s.astype(np.float64) * size - half
    s32 = s.astype(f32)
    if driver == "llvmpipe" and size & (size - 1):
        s32 = np.minimum((s32 - np.floor(s32)).astype(f32), f32(1.0 - 2.0**-24))
    return ((s32 * f32(size)).astype(f32) - f32(half)).astype(f32).astype(np.float64)


def filter_level(level: np.ndarray, uv: np.ndarray, filt: str, wrap_s: str, wrap_t: str,
                 border: np.ndarray, driver: str = "spec") -> np.ndarray:
    """NEAREST or LINEAR lookup of one level at normalised ``uv`` (..., 2), float64 result."""
    h, w = level.shape[:2]
    half = 0.0 if filt == "nearest" else 0.5
    x = _texel_space(uv[..., 0], w, half, wrap_s, driver)
    y = _texel_space(uv[..., 1], h, half, wrap_t, driver)
    if filt == "nearest":
        i, j = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
        return _fetch(level, _wrap(i, w, wrap_s), _wrap(j, h, wrap_t), border)
    i0, j0 = np.floor(x).astype(int), np.floor(y).astype(int)
    a, b = (x - i0)[..., None], (y - j0)[..., None]
    i1, j1 = _wrap(i0 + 1, w, wrap_s), _wrap(j0 + 1, h, wrap_t)
    i0, j0 = _wrap(i0, w, wrap_s), _wrap(j0, h, wrap_t)
    return ((1 - a) * (1 - b) * _fetch(level, i0, j0, border) + a * (1 - b) * _fetch(level, i1, j0, border)
            + (1 - a) * b * _fetch(level, i0, j1, border) + a * b * _fetch(level, i1, j1, border))


def sample(levels, uv, ddx, ddy, *, min_filter="linear_mipmap_linear", mag_filter="linear", wrap_s="repeat",
           wrap_t="repeat", lod_bias=0.0, min_lod=-1000.0, max_lod=1000.0, border_color=(0, 0, 0, 0),
           driver="spec"):
    """textureGrad on explicit float32 ``levels`` as ``driver`` does it; float64 (..., 4)."""
    h, w = levels[0].shape[:2]
    l0, l1, frac, magnify = select_levels(ddx, ddy, (w, h), len(levels), min_filter, lod_bias=lod_bias,
                                          min_lod=min_lod, max_lod=max_lod, driver=driver)
    border = np.asarray(border_color, np.float64)
    img_min = min_filter.split("_")[0]
    out = np.zeros(uv.shape[:-1] + (4,))
    if np.any(magnify):
        out[magnify] = filter_level(levels[0], uv[magnify], mag_filter, wrap_s, wrap_t, border, driver)
    for k, level in enumerate(levels):
        for lvl, wgt in ((l0, 1 - frac), (l1, frac)):
            mask = ~magnify & (lvl == k) & (wgt > 0)
            if np.any(mask):
                out[mask] += wgt[mask][:, None] * filter_level(level, uv[mask], img_min, wrap_s, wrap_t, border,
                                                               driver)
    return out
