"""Independent float64 NumPy reference for cube maps, written from GL 4.6 Table 8.19 (not the kernels)."""

from __future__ import annotations

import numpy as np

# Table 8.19 rows: (axis, sign) -> (sc = sign_s * r[axis_s], tc = sign_t * r[axis_t]).
TABLE_8_19 = {
    0: (0, +1, (2, -1), (1, -1)),  # +X: sc = -rz, tc = -ry
    1: (0, -1, (2, +1), (1, -1)),  # -X: sc = +rz, tc = -ry
    2: (1, +1, (0, +1), (2, +1)),  # +Y: sc = +rx, tc = +rz
    3: (1, -1, (0, +1), (2, -1)),  # -Y: sc = +rx, tc = -rz
    4: (2, +1, (0, +1), (1, -1)),  # +Z: sc = +rx, tc = -ry
    5: (2, -1, (0, -1), (1, -1)),  # -Z: sc = -rx, tc = -ry
}


def select_face(r: np.ndarray) -> np.ndarray:
    """Face per direction; ties z over y over x; -1 for the zero vector."""
    r = np.asarray(r, dtype=np.float64)
    mag = np.abs(r)
    # Order the candidates z, y, x: argmax returns the first maximum, i.e. the preferred axis.
    order = np.array([2, 1, 0])
    axis = order[np.argmax(mag[..., order], axis=-1)]
    comp = np.take_along_axis(r, axis[..., None], -1)[..., 0]
    face = 2 * axis + (comp < 0)
    return np.where(np.all(r == 0, axis=-1), -1, face)


def face_st(r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(face, s, t) per direction, straight from the table."""
    r = np.asarray(r, dtype=np.float64)
    face = select_face(r)
    s = np.zeros(face.shape)
    t = np.zeros(face.shape)
    for f, (ax, _sign, (ia, sa), (ib, sb)) in TABLE_8_19.items():
        m = face == f
        ma = np.abs(r[m][:, ax])
        s[m] = (sa * r[m][:, ia] / ma + 1) / 2
        t[m] = (sb * r[m][:, ib] / ma + 1) / 2
    return face, s, t


def face_texel_direction(face: int, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Direction (unnormalised, |ma| = 1) of face coordinates (s, t): the table inverted."""
    ax, sign, (ia, sa), (ib, sb) = TABLE_8_19[face]
    s, t = np.broadcast_arrays(np.asarray(s, np.float64), np.asarray(t, np.float64))
    r = np.zeros(s.shape + (3,))
    r[..., ax] = sign
    r[..., ia] = sa * (2 * s - 1)
    r[..., ib] = sb * (2 * t - 1)
    return r


def st_derivative_fd(r: np.ndarray, dr: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """(ds, dt) by central differences of face_st on the face of r (the derivative's definition)."""
    face = select_face(r)
    out = np.zeros(r.shape[:-1] + (2,))
    for f, (ax, _sign, (ia, sa), (ib, sb)) in TABLE_8_19.items():
        m = face == f

        def st_on(v, ax=ax, ia=ia, sa=sa, ib=ib, sb=sb):
            ma = np.abs(v[:, ax])
            return np.stack([(sa * v[:, ia] / ma + 1) / 2, (sb * v[:, ib] / ma + 1) / 2], -1)

        out[m] = (st_on(r[m] + eps * dr[m]) - st_on(r[m] - eps * dr[m])) / (2 * eps)
    return out


def edge_and_corner_directions() -> np.ndarray:
    """The 8 corners and points on all 12 edges of the cube (exact ties), plus face centres."""
    dirs = []
    for x in (-1, 1):
        for y in (-1, 1):
            for z in (-1, 1):
                dirs.append((x, y, z))
    for a in (-1, 1):
        for b in (-1, 1):
            for c in (-0.7, 0.0, 0.3):
                dirs += [(a, b, c), (a, c, b), (c, a, b)]
    for ax in range(3):
        for sgn in (-1, 1):
            v = [0.0, 0.0, 0.0]
            v[ax] = sgn
            dirs.append(tuple(v))
    return np.array(dirs, dtype=np.float64)


# --- sampling -------------------------------------------------------------------------------------------


def neighbour_texel(face: int, i: int, j: int, size: int) -> tuple[int, int, int]:
    """The texel across the edge for a tap one texel off ``face``, found geometrically.

    The off-face texel's centre is extended onto the face's plane, re-projected onto the cube and
    the texel containing that point is taken (in float64 the point lands < 1/2 texel from the
    neighbour's centre, so the floor is exact).
    """
    r = face_texel_direction(face, (i + 0.5) / size, (j + 0.5) / size)
    f2, s2, t2 = face_st(r[None])
    ii = min(int(np.floor(s2[0] * size)), size - 1)
    jj = min(int(np.floor(t2[0] * size)), size - 1)
    return int(f2[0]), ii, jj


def cube_tap(level: np.ndarray, face: int, i: int, j: int, seamless: bool) -> np.ndarray:
    """Texel (i, j) of ``face`` in level (6, S, S, C), i, j in [−1, S]: seamless or clamped."""
    size = level.shape[1]

    def across(f, i, j):
        f2, i2, j2 = neighbour_texel(f, i, j, size)
        return level[f2, j2, i2].astype(np.float64)

    ci, cj = min(max(i, 0), size - 1), min(max(j, 0), size - 1)
    if not seamless or (ci == i and cj == j):
        return level[face, cj, ci].astype(np.float64)
    if ci != i and cj != j:  # a corner: the mean of the three texels that exist
        a = level[face, cj, ci].astype(np.float64)
        return (a + across(face, i, cj) + across(face, ci, j)) / 3.0
    return across(face, i, j)


def cube_filter_level(level, face, s, t, linear, seamless):
    size = level.shape[1]
    u, v = s * size, t * size
    if not linear:
        return cube_tap(level, face, min(int(np.floor(u)), size - 1), min(int(np.floor(v)), size - 1), seamless)
    i0, j0 = int(np.floor(u - 0.5)), int(np.floor(v - 0.5))
    a, b = u - 0.5 - i0, v - 0.5 - j0
    tap = lambda di, dj: cube_tap(level, face, i0 + di, j0 + dj, seamless)  # noqa: E731
    return (1 - a) * (1 - b) * tap(0, 0) + a * (1 - b) * tap(1, 0) + (1 - a) * b * tap(0, 1) + a * b * tap(1, 1)


def cube_levels(faces: np.ndarray) -> list[np.ndarray]:
    """Level list [(6, S_k, S_k, C)] built per face with glref's area box filter."""
    from glref import box_downsample

    levels = [faces.astype(np.float64)]
    while levels[-1].shape[1] > 1:
        levels.append(np.stack([box_downsample(f) for f in levels[-1]]))
    return levels


def cube_lambda_base(directions, ddx, ddy, size):
    """log2 ρ with ρ from the finite-difference ∂(s, t) (the derivative's definition) times S."""
    gx = st_derivative_fd(directions, ddx) * size
    gy = st_derivative_fd(directions, ddy) * size
    with np.errstate(divide="ignore"):
        return np.log2(np.maximum(np.hypot(gx[:, 0], gx[:, 1]), np.hypot(gy[:, 0], gy[:, 1])))


def cube_sample(levels, directions, lam, min_filter, mag_filter, seamless):
    """GL §8.14 on a cube: (N, C) for directions (N, 3) at final λ (N,)."""
    q = len(levels) - 1
    face, s, t = face_st(directions)
    out = np.zeros((len(directions), levels[0].shape[-1]))
    lin = lambda name: name.startswith("linear")  # noqa: E731
    for n in range(len(directions)):
        if face[n] < 0:
            continue
        f, lm = int(face[n]), float(lam[n])
        if lm <= 0:
            out[n] = cube_filter_level(levels[0], f, s[n], t[n], mag_filter == "linear", seamless)
        elif "mipmap" not in min_filter:
            out[n] = cube_filter_level(levels[0], f, s[n], t[n], lin(min_filter), seamless)
        elif min_filter.endswith("mipmap_nearest"):
            d = 0 if lm <= 0.5 else (int(np.ceil(lm + 0.5)) - 1 if lm <= q + 0.5 else q)
            out[n] = cube_filter_level(levels[d], f, s[n], t[n], lin(min_filter), seamless)
        elif lm >= q:
            out[n] = cube_filter_level(levels[q], f, s[n], t[n], lin(min_filter), seamless)
        else:
            d1 = int(np.floor(lm))
            fr = lm - d1
            out[n] = (1 - fr) * cube_filter_level(levels[d1], f, s[n], t[n], lin(min_filter), seamless) + (
                fr * cube_filter_level(levels[d1 + 1], f, s[n], t[n], lin(min_filter), seamless)
            )
    return out


def cube_aniso_sample(levels, directions, ddx, ddy, scheme, max_aniso, bias, min_filter, mag_filter, seamless):
    """ARB/Vulkan/ellipse anisotropy on the face's (s, t) (sizes S), probes re-projected off the face.

    Returns (colours (N, C), probe counts (N,), λ (N,)). Derivatives of (s, t) by finite differences.
    """
    from glref import aniso_probe_plan

    size = levels[0].shape[1]
    face, s, t = face_st(directions)
    gx_all = st_derivative_fd(directions, ddx)
    gy_all = st_derivative_fd(directions, ddy)
    out = np.zeros((len(directions), levels[0].shape[-1]))
    probes = np.zeros(len(directions), int)
    lams = np.zeros(len(directions))
    for k in range(len(directions)):
        if face[k] < 0:
            continue
        n, lam, axis = aniso_probe_plan(gx_all[k], gy_all[k], size, scheme, max_aniso, bias)
        offsets = np.arange(1, n + 1) / (n + 1) - 0.5
        pts = np.array([s[k], t[k]]) + offsets[:, None] * axis
        dirs = face_texel_direction(int(face[k]), pts[:, 0], pts[:, 1])
        c = cube_sample(levels, dirs, np.full(n, lam), min_filter, mag_filter, seamless)
        out[k], probes[k], lams[k] = c.mean(axis=0), n, lam
    return out, probes, lams
