"""Cube-map LOD of implementation profiles (the pre-pass; the lookup is the cube kernel's own).

- ``cube_rho="face"``: GL's ρ from the derivatives of (s, t) on the selected face (kernels/cube.py,
  ``face_st_derivative``), then the profile's ``rho`` and ``log2`` knobs as in 2D. llvmpipe does
  this, per pixel, with its ρ² and piecewise log2 (measured, docs/profiles.md).
- ``cube_rho="max_component"``: softpipe's compute_lambda_cube_explicit_gradients: ρ = the largest
  |component| of ∂direction/∂x and ∂direction/∂y, times S/2, with no division by |ma| and no
  projection on the face; then the profile's log2.
"""

import functools

import warp as wp

from sampling.kernels.cube import cube_funcs
from sampling.kernels.profile_lod import make_profile_lod_funcs

CUBE_RHO_MODES = ("face", "max_component")


@functools.cache
def profile_cube_lod_kernel(precision: str, rho: str, log2: str, cube_rho: str, face_ties: str = "zyx"):
    """λbase per direction. Arguments: dirs, ddx, ddy (N vec3), size (S), table (257), out (N), start."""
    if cube_rho not in CUBE_RHO_MODES:
        raise ValueError(f"cube_rho: expected one of {CUBE_RHO_MODES}, got {cube_rho!r}")
    F = wp.float32 if precision == "float32" else wp.float64
    fn = cube_funcs(F)
    lod = make_profile_lod_funcs(F, rho, log2)
    V2 = fn.vec2
    max_component = cube_rho == "max_component"
    cube_face = fn.cube_face_xyz if face_ties == "xyz" else fn.cube_face

    @wp.kernel(enable_backward=False, module="unique")
    def profile_cube_lod(
        dirs: wp.array(dtype=fn.vec3),
        ddx: wp.array(dtype=fn.vec3),
        ddy: wp.array(dtype=fn.vec3),
        size: int,
        table: wp.array(dtype=F),
        out: wp.array(dtype=F),
        start: int,
    ):
        tid = wp.tid() + start
        d = dirs[tid]
        face = cube_face(d)
        if face < 0:
            out[tid] = F(-wp.inf)
            return
        gx = ddx[tid]
        gy = ddy[tid]
        if wp.static(max_component):
            m = wp.max(wp.max(wp.abs(gx[0]), wp.abs(gy[0])), wp.max(wp.abs(gx[1]), wp.abs(gy[1])))
            m = wp.max(m, wp.max(wp.abs(gx[2]), wp.abs(gy[2])))
            out[tid] = lod.lod_from_rho(m * F(size) / F(2.0), table)
        else:
            sz = V2(F(size), F(size))
            out[tid] = lod.lod_base(fn.face_st_derivative(face, d, gx), fn.face_st_derivative(face, d, gy), sz, table)

    return profile_cube_lod
