"""Cube-map face selection and face coordinates (GL 4.6 Table 8.19) as a NumPy-facing function.

Faces are numbered in GL order 0..5 = +X, −X, +Y, −Y, +Z, −Z; ties in the major axis go to z over y
over x (the Vulkan recommendation). See docs/cubemaps.md.
"""

from __future__ import annotations

import numpy as np

from sampling import _validate
from sampling._launch import ensure_loaded
from sampling._validate import coordinate_array
from sampling._warp import init_warp
from sampling.kernels.types import Precision

FACE_NAMES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")


# Table 8.19 inverted: face -> (major axis, its sign, (axis of sc, sign), (axis of tc, sign)).
_FACE_AXES = (
    (0, 1.0, (2, -1.0), (1, -1.0)),
    (0, -1.0, (2, 1.0), (1, -1.0)),
    (1, 1.0, (0, 1.0), (2, 1.0)),
    (1, -1.0, (0, 1.0), (2, -1.0)),
    (2, 1.0, (0, 1.0), (1, -1.0)),
    (2, -1.0, (0, -1.0), (1, -1.0)),
)


def face_st_to_direction(face: int, s: np.ndarray, t: np.ndarray, normalize: bool = True) -> np.ndarray:
    """Direction of face coordinates (s, t) on ``face`` (float64, s.shape + (3,)); |ma| = 1 unnormalised."""
    ax, sign, (ia, sa), (ib, sb) = _FACE_AXES[face]
    s, t = np.broadcast_arrays(np.asarray(s, np.float64), np.asarray(t, np.float64))
    r = np.empty(s.shape + (3,))
    r[..., ax] = sign
    r[..., ia] = sa * (2.0 * s - 1.0)
    r[..., ib] = sb * (2.0 * t - 1.0)
    return r / np.linalg.norm(r, axis=-1, keepdims=True) if normalize else r


def face_st_axes(face: int) -> tuple[np.ndarray, np.ndarray]:
    """∂r/∂s and ∂r/∂t of the unnormalised face_st_to_direction on ``face`` (constant vectors)."""
    _, _, (ia, sa), (ib, sb) = _FACE_AXES[face]
    ds, dt = np.zeros(3), np.zeros(3)
    ds[ia], dt[ib] = 2.0 * sa, 2.0 * sb
    return ds, dt


def cube_texel_directions(size: int) -> np.ndarray:
    """Unit directions of every texel centre, (6, S, S, 3) float64: [f, j, i] at s=(i+½)/S, t=(j+½)/S."""
    c = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(c, c)
    return np.stack([face_st_to_direction(f, s, t) for f in range(6)])


def check_directions(value: object, name: str, dtype: type = np.float64) -> np.ndarray:
    """Directions of shape (..., 3), finite (``_validate``'s check, messages naming ``name``)."""
    return coordinate_array(value, name, last_dim=3, dtype=dtype)


def cube_face_coords(
    direction: object, ddir: object | None = None, *, precision: str = "float64"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Face, (s, t) and (∂s, ∂t) per direction, computed by the kernels' Table 8.19 functions.

    Args:
        direction: (..., 3), any length > 0; the zero vector has no face.
        ddir: optional (..., 3) direction derivatives; (∂s, ∂t) = the face-coordinate change they
            cause (GL 4.6 eq. 8.12 with |ma|). Zeros when omitted.
        precision: "float32" or "float64" kernel arithmetic.

    Returns:
        (face int32 (...), st (..., 2), dst (..., 2)); the zero vector gives face −1 and zeros.
    """
    import warp as wp

    from sampling.kernels.cube import face_coords_kernel

    init_warp()
    prec = Precision.parse(precision, "precision")
    dtype = prec.numpy
    d = check_directions(direction, "direction", dtype)
    dd = np.zeros_like(d) if ddir is None else check_directions(ddir, "ddir", dtype)
    _validate.matching_shape(dd, "ddir", d.shape, "direction")
    F = prec.warp
    n = d.reshape(-1, 3).shape[0]
    v3, v2 = wp.types.vector(3, F), wp.types.vector(2, F)
    faces = wp.full(n, -2, dtype=int, device="cpu")
    st = wp.array(np.full((n, 2), np.nan, dtype), dtype=v2, device="cpu")
    dst = wp.array(np.full((n, 2), np.nan, dtype), dtype=v2, device="cpu")
    if n:
        kernel = face_coords_kernel(F)
        ensure_loaded(kernel, "cpu")
        wp.launch(
            kernel,
            n,
            [wp.array(d.reshape(-1, 3), dtype=v3, device="cpu"), wp.array(dd.reshape(-1, 3), dtype=v3, device="cpu"),
             faces, st, dst],
            device="cpu",
        )
    shape = d.shape[:-1]
    return faces.numpy().reshape(shape), st.numpy().reshape(shape + (2,)), dst.numpy().reshape(shape + (2,))


class CubeFaces:
    """The base of :class:`sampling.CubeMap`: what the cube lookup (``sample_cube``) checks a cube map against.

    The lookup sits below the cube map's equirect conversions, which call it; it needs the type only.
    """
