"""An independent float64 NumPy model of GL 4.6 §8.14 texture lookups, written from the spec.

It shares no code with texsim's kernels: texel coordinates are computed directly as u·W − 1/2 in
float64, wraps from Table 8.20, levels from §8.14.3, mip levels from the box filter's area overlap.
"""

import numpy as np

from sampling.sampler import MAX_ANISOTROPY_PROBES

MAX_LOD_BIAS = 16.0


def gl_mod(a, b):
    return a - b * np.floor_divide(a, b)


def mirror(a):
    return np.where(a >= 0, a, -(1 + a))


def wrap(i, size, mode):
    """Table 8.20 on integer texel indices; returns (index, inside) with inside False for border."""
    if mode == "repeat":
        r = gl_mod(i, size)
    elif mode == "clamp_to_edge":
        r = np.clip(i, 0, size - 1)
    elif mode == "clamp_to_border":
        r = np.clip(i, -1, size)
    elif mode == "mirrored_repeat":
        r = (size - 1) - mirror(gl_mod(i, 2 * size) - size)
    elif mode == "mirror_clamp_to_edge":
        r = np.clip(mirror(i), 0, size - 1)
    else:
        raise ValueError(mode)
    inside = (r >= 0) & (r < size)
    return np.clip(r, 0, size - 1), inside


def box_axis_weights(n):
    """(m, n) matrix: output texel i averages the inputs it overlaps, weighted by overlap length."""
    if n == 1:
        return np.ones((1, 1))
    m = n // 2
    w = np.zeros((m, n))
    for i in range(m):
        lo, hi = i * n / m, (i + 1) * n / m
        for k in range(n):
            w[i, k] = max(0.0, min(hi, k + 1) - max(lo, k))
    return w / w.sum(axis=1, keepdims=True)


def box_downsample(level):
    h, w, _ = level.shape
    return np.einsum("ij,jkc,lk->ilc", box_axis_weights(h), level.astype(np.float64), box_axis_weights(w))


def fetch(level, i, j, wrap_u, wrap_v, border):
    h, w, c = level.shape
    ii, in_u = wrap(i, w, wrap_u)
    jj, in_v = wrap(j, h, wrap_v)
    texel = level[jj, ii].astype(np.float64)
    inside = (in_u & in_v)[:, None]
    return np.where(inside, texel, np.asarray(border[:c], dtype=np.float64))


def filter_level(level, uv, linear, wrap_u, wrap_v, border):
    h, w, _ = level.shape
    u = uv[:, 0].astype(np.float64) * w
    v = uv[:, 1].astype(np.float64) * h
    if not linear:
        return fetch(level, np.floor(u).astype(np.int64), np.floor(v).astype(np.int64), wrap_u, wrap_v, border)
    i0 = np.floor(u - 0.5).astype(np.int64)
    j0 = np.floor(v - 0.5).astype(np.int64)
    a = (u - 0.5 - np.floor(u - 0.5))[:, None]
    b = (v - 0.5 - np.floor(v - 0.5))[:, None]
    t = lambda di, dj: fetch(level, i0 + di, j0 + dj, wrap_u, wrap_v, border)  # noqa: E731
    return (1 - a) * (1 - b) * t(0, 0) + a * (1 - b) * t(1, 0) + (1 - a) * b * t(0, 1) + a * b * t(1, 1)


def lam_from_grads(dx, dy, w, h):
    sx = np.hypot(dx[:, 0].astype(np.float64) * w, dx[:, 1].astype(np.float64) * h)
    sy = np.hypot(dy[:, 0].astype(np.float64) * w, dy[:, 1].astype(np.float64) * h)
    with np.errstate(divide="ignore"):
        return np.log2(np.maximum(sx, sy))


def final_lambda(lam_base, bias, min_lod, max_lod):
    lam = lam_base + np.clip(bias, -MAX_LOD_BIAS, MAX_LOD_BIAS)
    return np.clip(lam, min_lod, max_lod)


def gl_sample(levels, uv, lam, min_filter, mag_filter="linear", wrap_u="repeat", wrap_v="repeat", border=(0, 0, 0, 0)):
    """Colours (N, C) for uv (N, 2) at final λ (N,), levels a list of (h, w, C) arrays (level 0 first)."""
    n = uv.shape[0]
    q = len(levels) - 1
    out = np.zeros((n, levels[0].shape[2]))
    mag = lam <= 0
    lin = lambda name: name.startswith("linear")  # noqa: E731
    if mag.any():
        out[mag] = filter_level(levels[0], uv[mag], mag_filter == "linear", wrap_u, wrap_v, border)
    mi = ~mag
    if not mi.any():
        return out
    if "mipmap" not in min_filter:
        out[mi] = filter_level(levels[0], uv[mi], lin(min_filter), wrap_u, wrap_v, border)
        return out
    idx = np.nonzero(mi)[0]
    lm = lam[idx]
    if min_filter.endswith("mipmap_nearest"):
        d = np.where(lm <= 0.5, 0, np.where(lm <= q + 0.5, np.ceil(lm + 0.5) - 1, q)).astype(int)
        for k in np.unique(d):
            sel = idx[d == k]
            out[sel] = filter_level(levels[k], uv[sel], lin(min_filter), wrap_u, wrap_v, border)
        return out
    d1 = np.where(lm >= q, q, np.floor(lm)).astype(int)
    d2 = np.where(lm >= q, q, d1 + 1)
    f = np.where(lm >= q, 0.0, lm - np.floor(lm))[:, None]
    for k in np.unique(d1):
        sel = d1 == k
        out[idx[sel]] += (1 - f[sel]) * filter_level(levels[k], uv[idx[sel]], lin(min_filter), wrap_u, wrap_v, border)
    for k in np.unique(d2):
        sel = d2 == k
        out[idx[sel]] += f[sel] * filter_level(levels[k], uv[idx[sel]], lin(min_filter), wrap_u, wrap_v, border)
    return out


def aniso_probe_plan(dx, dy, size, scheme, max_aniso, bias):
    """EXT_texture_filter_anisotropic / Vulkan / ellipse-axis probes for one sample.

    ``dx``, ``dy``: the coordinate derivatives (normalised); ``size``: texels per unit (W, H).
    Returns (N probes, λ of each probe, the probe axis in normalised units): N = min(ceil(Pmax/Pmin),
    maxAniso) (Pmin = 0: maxAniso), λ' = log2(Pmax/N); Vulkan: η = min(Pmax/Pmin, maxAniso), N = ceil(η),
    λ' = log2(Pmax/η); ellipse: Pmax, Pmin the singular values, the axis along the major one.
    """
    max_aniso = min(max_aniso, MAX_ANISOTROPY_PROBES)  # the implementation's maximum degree
    ax, ay = dx * size, dy * size
    px, py = np.hypot(*ax), np.hypot(*ay)
    pmax, pmin = max(px, py), min(px, py)
    lam = final_lambda(np.log2(pmax) if pmax > 0 else -np.inf, bias, -1000, 1000)
    n, rho, axis = 1, pmax, np.zeros(2)
    if lam > 0:
        axis = dx if px >= py else dy
        if scheme == "ellipse":
            U, S, _ = np.linalg.svd(np.array([[ax[0], ay[0]], [ax[1], ay[1]]]))
            pmax, pmin = S
            axis = S[0] * U[:, 0] / size
        if scheme == "vulkan":
            eta = max(min(pmax / pmin, max_aniso) if pmin > 0 else max_aniso, 1.0)
            n, rho = int(np.ceil(eta)), pmax / eta
        else:
            slack = 1e-12 if scheme == "ellipse" else 0.0
            n = min(np.ceil(pmax / pmin - slack), np.floor(max_aniso)) if pmin > 0 else np.floor(max_aniso)
            n = int(max(n, 1))
            rho = pmax / n
        if n > 1:
            lam = final_lambda(np.log2(rho), bias, -1000, 1000)
    return n, lam, axis
