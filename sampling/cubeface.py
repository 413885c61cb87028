"""Cube-map face selection and face coordinates (GL 4.6 Table 8.19) as a NumPy-facing function.

Faces are numbered in GL order 0..5 = +X, −X, +Y, −Y, +Z, −Z; ties in the major axis go to z over y
over x (the Vulkan recommendation). See docs/cubemaps.md.
"""

from __future__ import annotations

import numpy as np

FACE_NAMES = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")


def check_directions(value: object, name: str, dtype: type = np.float64) -> np.ndarray:
    """Directions of shape (..., 3), finite (ValueError naming ``name`` otherwise)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name}: expected an array of shape (..., 3), got {type(value).__name__}")
    arr = np.asarray(value)
    if arr.dtype == object or arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.number):
        raise TypeError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    if np.iscomplexobj(arr):
        raise TypeError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name}: expected shape (..., 3), got {arr.shape}")
    if arr.size and not np.isfinite(arr).all():
        bad = int(arr.size - np.count_nonzero(np.isfinite(arr)))
        raise ValueError(f"{name}: contains {bad} non-finite value(s) (NaN or inf)")
    return np.ascontiguousarray(arr, dtype=dtype)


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

    from sampling._warp import init_warp
    from sampling.kernels.cube import face_coords_kernel

    init_warp()
    dtype = np.float64 if precision == "float64" else np.float32
    d = check_directions(direction, "direction", dtype)
    dd = np.zeros_like(d) if ddir is None else check_directions(ddir, "ddir", dtype)
    if dd.shape != d.shape:
        raise ValueError(f"ddir: shape {dd.shape} does not match direction's shape {d.shape}")
    F = wp.float64 if precision == "float64" else wp.float32
    n = d.reshape(-1, 3).shape[0]
    v3, v2 = wp.types.vector(3, F), wp.types.vector(2, F)
    faces = wp.full(n, -2, dtype=int, device="cpu")
    st = wp.array(np.full((n, 2), np.nan, dtype), dtype=v2, device="cpu")
    dst = wp.array(np.full((n, 2), np.nan, dtype), dtype=v2, device="cpu")
    if n:
        wp.launch(
            face_coords_kernel(F),
            n,
            [wp.array(d.reshape(-1, 3), dtype=v3, device="cpu"), wp.array(dd.reshape(-1, 3), dtype=v3, device="cpu"),
             faces, st, dst],
            device="cpu",
        )
    shape = d.shape[:-1]
    return faces.numpy().reshape(shape), st.numpy().reshape(shape + (2,)), dst.numpy().reshape(shape + (2,))
