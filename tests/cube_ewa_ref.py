"""Independent float64 NumPy model of EWA on a cube map, written from the formulas (not the kernels).

Per lookup: face and (s, t) from Table 8.19 (cube_ref); ∂(s, t) = (|ma|·∂(sc, tc) − (sc, tc)·∂|ma|)/(2·ma²)
(GL 4.6 eq. 8.12); J = S·[∂(s,t)/∂x, ∂(s,t)/∂y]; its SVD gives the ellipse axes; the minor axis is
raised to major/maxAniso; λ = max(clamp(log2 minor + bias), 0); levels floor(λ) and floor(λ)+1 blended
by frac(λ) (PBRT-v4); the start level moves coarser while the ellipse's bounding box holds more than
``max_texels`` texels. At level k (face size S_k) the ellipse x^T (J_k J_k^T + I)^-1 x < 1 is laid on
the centre face's grid, texel (i, j) at offset (i, j) − (s·S_k − ½, t·S_k − ½), weight
exp(−2 Q) − exp(−2); every grid texel is read by re-projecting its centre's point on the face plane
through face selection (seamless), or clamped to the face (not seamless).
"""

from __future__ import annotations

import numpy as np
from cube_ref import TABLE_8_19, face_st, face_texel_direction, select_face
from glref import final_lambda

ALPHA = 2.0


def st_derivative(r: np.ndarray, dr: np.ndarray) -> np.ndarray:
    """∂(s, t) (N, 2) for direction changes dr at r, on r's face, from eq. 8.12 with |ma|."""
    r, dr = np.asarray(r, np.float64), np.asarray(dr, np.float64)
    face = select_face(r)
    out = np.zeros(r.shape[:-1] + (2,))
    for f, (ax, _sign, (ia, sa), (ib, sb)) in TABLE_8_19.items():
        m = face == f
        ma, dma = r[m, ax], dr[m, ax]
        dama = np.sign(ma) * dma
        for c, (i, sg) in enumerate(((ia, sa), (ib, sb))):
            out[m, c] = (np.abs(ma) * sg * dr[m, i] - sg * r[m, i] * dama) / (2 * ma * ma)
    return out


def grid_texels(level: np.ndarray, face: int, i: np.ndarray, j: np.ndarray, seamless: bool) -> tuple:
    """Texels (n, C) of grid positions (i, j) of ``face``'s plane in level (6, S, S, C), and an off-face mask."""
    size = level.shape[1]
    off = (i < 0) | (i >= size) | (j < 0) | (j >= size)
    if not seamless:
        return level[face, np.clip(j, 0, size - 1), np.clip(i, 0, size - 1)], off
    r = face_texel_direction(face, (i + 0.5) / size, (j + 0.5) / size)
    f2, s2, t2 = face_st(r)
    ii = np.clip(np.floor(s2 * size).astype(int), 0, size - 1)
    jj = np.clip(np.floor(t2 * size).astype(int), 0, size - 1)
    return level[f2, jj, ii], off


def _ellipse(size: int, s: float, t: float, a: np.ndarray, b: np.ndarray):
    ak, bk = a * size, b * size
    cov = np.outer(ak, ak) + np.outer(bk, bk) + np.eye(2)
    half = np.sqrt(np.diag(cov))  # the bounding box of x^T cov^-1 x <= 1
    centre = np.array([s * size - 0.5, t * size - 0.5])
    lo, hi = np.ceil(centre - half).astype(int), np.floor(centre + half).astype(int)
    return centre, np.linalg.inv(cov), lo, hi, (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1)


def ewa_level(level, face, s, t, a, b, seamless, max_texels):
    """(colour, texels read, any off-face texel read) at one level (6, S, S, C)."""
    centre, M, lo, hi, count = _ellipse(level.shape[1], s, t, a, b)
    if count > max_texels:  # the documented clip (last level only): a square around the nearest texel
        side = int(np.floor(np.sqrt(max_texels)))
        start = np.floor(centre + 0.5).astype(int) - (side - 1) // 2
        lo, hi = np.maximum(lo, start), np.minimum(hi, start + side - 1)
    ii, jj = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1))
    ii, jj = ii.ravel(), jj.ravel()
    x = np.stack([ii - centre[0], jj - centre[1]], -1)
    q = np.einsum("ni,ij,nj->n", x, M, x)
    inside = q < 1
    w = np.exp(-ALPHA * q[inside]) - np.exp(-ALPHA)
    texels, off = grid_texels(level, face, ii[inside], jj[inside], seamless)
    return (w[:, None] * texels).sum(0) / w.sum(), int(inside.sum()), bool(off.any())


def cube_ewa_model(levels, dirs, ddx, ddy, *, max_aniso, bias=0.0, seamless=True, max_texels=4096,
                   min_lod=-1000.0, max_lod=1000.0):  # fmt: skip
    """Colours (N, C) and stats dict (lod, texels, levels, coarser, probes, offface) for cube EWA lookups."""
    size = levels[0].shape[1]
    q = len(levels) - 1
    face, s, t = face_st(dirs)
    gx, gy = st_derivative(dirs, ddx) * size, st_derivative(dirs, ddy) * size
    n = len(dirs)
    out = np.zeros((n, levels[0].shape[-1]))
    st = {k: np.zeros(n, float if k == "lod" else int) for k in ("lod", "texels", "levels", "coarser", "probes")}
    st["offface"] = np.zeros(n, bool)
    for k in range(n):
        if face[k] < 0:
            continue
        U, sv, _ = np.linalg.svd(np.array([[gx[k, 0], gy[k, 0]], [gx[k, 1], gy[k, 1]]]))
        major, minor = sv[0], max(sv[1], sv[0] / max_aniso)
        a = major * U[:, 0] / size
        b = minor * np.array([-U[1, 0], U[0, 0]]) / size
        lam = max(final_lambda(np.log2(minor) if minor > 0 else -np.inf, bias, min_lod, max_lod), 0.0)
        d, f = (q, 0.0) if lam >= q else (int(np.floor(lam)), lam - np.floor(lam))
        first = d
        while d < q and _ellipse(levels[d].shape[1], s[k], t[k], a, b)[4] > max_texels:
            d += 1
        f = 0.0 if d >= q else f
        f_k = int(face[k])
        c, nt, off = ewa_level(levels[d], f_k, s[k], t[k], a, b, seamless, max_texels)
        nl = 1
        if f > 0:
            c2, n2, off2 = ewa_level(levels[d + 1], f_k, s[k], t[k], a, b, seamless, max_texels)
            c, nt, nl, off = (1 - f) * c + f * c2, nt + n2, 2, off or off2
        out[k] = c
        st["lod"][k], st["texels"][k], st["levels"][k] = d + f, nt, nl
        st["coarser"][k], st["probes"][k], st["offface"][k] = d - first, 1, off
    return out, st
