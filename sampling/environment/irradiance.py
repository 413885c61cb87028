"""Diffuse irradiance environment maps: E(n) = ∫ max(0, d·n) L(d) dω, by brute force or by 9 SH coefficients.

``irradiance_map(cube, size, method="brute" | "sh")`` returns a CubeMap of E at the texel-centre
normals of a size x size cube; ``sh9(cube)`` returns the (9, C) coefficients L_lm (order
L00, L1−1, L10, L11, L2−2, L2−1, L20, L21, L22), projected with exact texel solid angles. Formulas
in ``sampling.kernels.irradiance`` and docs/cubemaps.md. Both read level 0 of the environment.
"""

from __future__ import annotations

import numpy as np

from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import parallel_launch
from sampling._validate import positive_int
from sampling._warp import init_warp
from sampling.environment.cube_faces import check_directions, cube_texel_directions
from sampling.environment.cubemap import CubeMap, check_faces
from sampling.environment.latlong import texel_solid_angles
from sampling.kernels.types import Precision

METHODS = ("brute", "sh")


def environment_faces(cube: object) -> np.ndarray:
    """Level-0 faces (6, S, S, C) float32 of a CubeMap (or of such an array, validated)."""
    faces = getattr(cube, "faces", None)
    return check_faces(cube, "cube") if faces is None else faces


def _env_arrays(faces: np.ndarray, prec: Precision, device):
    """Environment texels as (radiance vec4, dir+Ω vec4) Warp arrays."""
    import warp as wp

    s, c = faces.shape[1], faces.shape[3]
    F, dt = prec.warp, prec.numpy
    rad = np.zeros((6 * s * s, 4), dt)
    rad[:, :c] = faces.reshape(-1, c)
    dir_omega = np.concatenate(
        [cube_texel_directions(s).reshape(-1, 3), texel_solid_angles(s).reshape(-1, 1)], axis=1
    ).astype(dt)
    V4 = wp.types.vector(4, F)
    return wp.array(rad, dtype=V4, device=device), wp.array(dir_omega, dtype=V4, device=device)


def _unit_normals(normals: object) -> tuple[np.ndarray, np.ndarray]:
    n = check_directions(normals, "normals")
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    if n.size and (length == 0).any():
        raise ValueError(f"normals: {int((length == 0).sum())} zero-length normal(s)")
    return n.reshape(-1, 3) / length.reshape(-1, 1), n.shape[:-1]


def _launch_vec4(kernel, n: int, inputs: list, rows: int, prec: Precision, device) -> np.ndarray:
    """Launch ``kernel`` over ``n`` items writing a vec4 output of ``rows`` rows (its last argument): float64."""
    import warp as wp

    out = output_array((rows, 4), prec.numpy)
    w_out = to_warp(out, wp.types.vector(4, prec.warp), device)
    # One item is a whole sum over the environment (or a face row): worth a thread however few there are.
    parallel_launch(kernel, n, [*inputs, w_out], device, min_items_per_tile=1)
    return from_warp(w_out, out).astype(np.float64)


def _launch_per_normal(kernel, normals: np.ndarray, inputs: list, prec: Precision, device) -> np.ndarray:
    import warp as wp

    nrm = wp.array(normals.astype(prec.numpy), dtype=wp.types.vector(3, prec.warp), device=device)
    return _launch_vec4(kernel, len(normals), [*inputs, nrm], len(normals), prec, device)


def irradiance_brute(cube: object, normals: object, *, precision: str = "float32", device: str = "cpu") -> np.ndarray:
    """E(n) (..., C) float64 for normals (..., 3) by the brute-force sum over every texel of level 0."""
    from sampling.kernels.irradiance import brute_kernel

    init_warp()
    prec = Precision.parse(precision, "precision")
    faces = environment_faces(cube)
    n, shape = _unit_normals(normals)
    rad, dir_omega = _env_arrays(faces, prec, device)
    e = _launch_per_normal(brute_kernel(prec.warp), n, [rad, dir_omega, rad.shape[0]], prec, device)
    return e[:, : faces.shape[3]].reshape(shape + (faces.shape[3],))


def sh9(cube: object, *, precision: str = "float64", device: str = "cpu") -> np.ndarray:
    """The 9 SH coefficients (9, C) float64 of the environment's level 0, with exact texel solid angles."""
    from sampling.kernels.irradiance import sh_project_kernel

    init_warp()
    prec = Precision.parse(precision, "precision")
    faces = environment_faces(cube)
    s, c = faces.shape[1], faces.shape[3]
    rad, dir_omega = _env_arrays(faces, prec, device)
    rows = 6 * s  # each face row's 9 partial sums
    partials = _launch_vec4(sh_project_kernel(prec.warp), rows, [rad, dir_omega, s], 9 * rows, prec, device)
    return partials.reshape(rows, 9, 4).sum(axis=0)[:, :c]


def sh_irradiance(
    coeffs: np.ndarray, normals: object, *, precision: str = "float64", device: str = "cpu"
) -> np.ndarray:
    """E(n) (..., C) float64 from SH coefficients (9, C) by the Ramamoorthi–Hanrahan closed form."""
    import warp as wp

    from sampling.kernels.irradiance import sh_eval_kernel

    init_warp()
    prec = Precision.parse(precision, "precision")
    L = np.asarray(coeffs, np.float64)
    if L.ndim != 2 or L.shape[0] != 9 or not 1 <= L.shape[1] <= 4:
        raise ValueError(f"coeffs: expected shape (9, C) with C in 1..4, got {L.shape}")
    if not np.isfinite(L).all():
        raise ValueError("coeffs: contains non-finite values")
    c = L.shape[1]
    n, shape = _unit_normals(normals)
    padded = np.zeros((9, 4))
    padded[:, :c] = L
    coeff_arr = wp.array(padded.astype(prec.numpy), dtype=wp.types.vector(4, prec.warp), device=device)
    e = _launch_per_normal(sh_eval_kernel(prec.warp), n, [coeff_arr], prec, device)
    return e[:, :c].reshape(shape + (c,))


def irradiance_map(
    cube: object, size: int = 16, method: str = "sh", *, precision: str | None = None, device: str = "cpu"
):
    """A CubeMap of irradiance E(n) at the texel-centre normals of a size x size cube.

    Args:
        cube: the environment (CubeMap or (6, S, S, C) radiance array), level 0 used.
        size: face size of the irradiance map (E is smooth: 16 or 32 is plenty).
        method: ``"brute"`` (the definition; cost ∝ 6S² × 6·size²) or ``"sh"`` (9 coefficients,
            cost ∝ 6S² + 6·size²; within a few % of brute force, see docs/cubemaps.md).
        precision: kernel arithmetic (default float32 for brute force, float64 for SH).
        device: Warp device.
    """
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    normals = cube_texel_directions(positive_int(size, "size"))
    if method == "brute":
        e = irradiance_brute(cube, normals, precision=precision or "float32", device=device)
    else:
        e = sh_irradiance(sh9(cube, device=device), normals, precision=precision or "float64", device=device)
    return CubeMap(e.astype(np.float32), name=f"irradiance[{method}]")
