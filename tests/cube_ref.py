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
