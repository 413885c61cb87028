"""Cube-map kernels: GL 4.6 Table 8.19 face selection, face coordinates and seamless texel addressing.

Conventions (docs/cubemaps.md): faces are numbered in GL order 0..5 = +X, -X, +Y, -Y, +Z, -Z. The
major axis is the component of largest magnitude; ties go to z over y over x (the Vulkan spec's
recommendation). A component's sign is read with ``>= 0`` so -0.0 selects the positive face.

Table 8.19 (ma is the signed major-axis component):

    face  sc   tc   ma
    +X   -rz  -ry   rx
    -X   +rz  -ry   rx
    +Y   +rx  +rz   ry
    -Y   +rx  -rz   ry
    +Z   +rx  -ry   rz
    -Z   -rx  -ry   rz

s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2. Every function below is linear in the vector it is
given (except the face choice), so the same ``face_axes`` also maps direction derivatives.
"""


import functools
from types import SimpleNamespace
from typing import Any

import warp as wp

from sampling.kernels.types import kernel_factory

# The largest |∂s| or |∂t| (face widths per pixel) a lookup uses, 2^64: squares stay finite in
# float32 texel space for any face size, and λ >= 64 − MAX_TEXTURE_LOD_BIAS is past every level.
FACE_DERIVATIVE_MAX = 2.0**64


def _cube_face_func(F: Any, first: int, second: int, third: int) -> Any:
    """``cube_face(d) -> int``: the face of d's largest |component|, ties to axis ``first``, then ``second``."""
    vec3 = wp.types.vector(3, F)

    @wp.func
    def cube_face(d: vec3) -> int:
        """Face index of direction d (ties broken in the factory's axis order); -1 for the zero vector."""
        a = wp.abs(d[first])
        b = wp.abs(d[second])
        c = wp.abs(d[third])
        if a >= b and a >= c:
            if a == F(0.0):
                return -1
            if d[first] >= F(0.0):
                return 2 * first
            return 2 * first + 1
        if b >= c:
            if d[second] >= F(0.0):
                return 2 * second
            return 2 * second + 1
        if d[third] >= F(0.0):
            return 2 * third
        return 2 * third + 1

    return cube_face


def _face_table_funcs(V: Any, S: Any) -> Any:
    """Table 8.19 both ways for vectors ``V`` of scalars ``S`` (the float directions and the integer texel centres)."""

    @wp.func
    def face_axes(face: int, v: V) -> V:
        """(sc, tc, ma) of vector v on ``face`` per Table 8.19 (linear in v; ma keeps its sign)."""
        # Selects rather than a branch per face: the six returns went through memory and cost a
        # cube lookup's λ about a third of its time (bench/simd/cube_variants.py); the values
        # selected are the table's, negations exact, so the result is the same bit for bit.
        x = v[0]
        y = v[1]
        z = v[2]
        low = face < 2
        sc = wp.where(low, wp.where(face == 0, -z, z), wp.where(face == 5, -x, x))
        tc = wp.where(face == 2, z, wp.where(face == 3, -z, -y))
        ma = wp.where(low, x, wp.where(face < 4, y, z))
        return V(sc, tc, ma)

    @wp.func
    def face_direction(face: int, sc: S, tc: S, ma: S) -> V:
        """Inverse of face_axes: the vector whose (sc, tc, ma) on ``face`` are the given ones."""
        if face == 0:
            return V(ma, -tc, -sc)
        if face == 1:
            return V(ma, -tc, sc)
        if face == 2:
            return V(sc, ma, tc)
        if face == 3:
            return V(sc, ma, -tc)
        if face == 4:
            return V(sc, -tc, ma)
        return V(-sc, -tc, ma)

    return face_axes, face_direction


@functools.cache
def cube_funcs(F: Any) -> Any:
    """The cube-map ``@wp.func`` pieces for scalar type ``F`` (wp.float32 or wp.float64).

    Returned as a namespace so kernels of either precision compose the same source.
    """
    vec3 = wp.types.vector(3, F)
    vec2 = wp.types.vector(2, F)
    face_axes, face_direction = _face_table_funcs(vec3, F)
    face_axes_int, face_direction_int = _face_table_funcs(wp.vec3i, int)

    @wp.func
    def axes_st(a: vec3):
        """(s, t, |ma|) from a direction's (sc, tc, ma) on its face (``face_axes``)."""
        ama = wp.abs(a[2])
        return (a[0] / ama + F(1.0)) * F(0.5), (a[1] / ama + F(1.0)) * F(0.5), ama

    @wp.func
    def face_st(face: int, d: vec3):
        """(s, t, |ma|) of direction d on its face (d must not be the zero vector)."""
        return axes_st(face_axes(face, d))

    @wp.func
    def axes_st_derivative(a: vec3, da: vec3) -> vec2:
        """(ds, dt) for a direction change at a direction, both given as (sc, tc, ma) on the face.

        GL 4.6 eq. 8.12 with |ma|: ds = (|ma| dsc - sc d|ma|) / (2 ma^2) with d|ma| = sign(ma) dma;
        with dma instead of d|ma| the derivative is wrong on the negative faces.
        """
        # In float64 whatever F is: ma² over/underflows float32 for |d| beyond ~1e19 or below ~1e-19
        # (λ came out as ±inf: max_lod or min_lod), although ds is scale-invariant. Products of
        # float32 values are exact there, so ds is rounded once, to F.
        ma = wp.float64(a[2])
        ama = wp.abs(ma)
        dama = wp.where(a[2] < F(0.0), -wp.float64(da[2]), wp.float64(da[2]))
        inv = wp.float64(0.5) / (ma * ma)
        ds = (ama * wp.float64(da[0]) - wp.float64(a[0]) * dama) * inv
        dt = (ama * wp.float64(da[1]) - wp.float64(a[1]) * dama) * inv
        # A tiny direction with ordinary derivatives gives ∂(s, t) far beyond float32 (1e-20 and
        # 1e20: 1e40 face widths per pixel), which the filters then turned into NaN. Scale the
        # vector (its direction kept) down to FACE_DERIVATIVE_MAX: λ >= 64 − 16 (bias) there,
        # beyond the last level of any cube map, so the lookup reads what the exact one does.
        m = wp.max(wp.abs(ds), wp.abs(dt))
        if m > wp.float64(FACE_DERIVATIVE_MAX):
            k = wp.float64(FACE_DERIVATIVE_MAX) / m
            ds = ds * k
            dt = dt * k
        return vec2(F(ds), F(dt))

    @wp.func
    def face_st_derivative(face: int, d: vec3, dd: vec3) -> vec2:
        """(ds, dt) for a direction change dd at d on ``face`` (``axes_st_derivative``)."""
        return axes_st_derivative(face_axes(face, d), face_axes(face, dd))

    @wp.func
    def face_texel_axes(face: int, d: vec3, ddx: vec3, ddy: vec3, size: vec2):
        """S·∂(s, t)/∂x and S·∂(s, t)/∂y: the texel-space derivative vectors of d's footprint on ``face``.

        ``size``: the face's level-0 size. The cube EWA lookup, its trace and its stochastic draw share it.
        """
        return wp.cw_mul(face_st_derivative(face, d, ddx), size), wp.cw_mul(face_st_derivative(face, d, ddy), size)

    @wp.func
    def off_face(face: int, i: int, j: int, size: int):
        """Texel (i, j) off ``face`` in one axis: (v, nf, over), its centre v in doubled integer coordinates.

        X = 2i + 1 − S is the texel centre's sc times S (so every mapping is exact), v the centre as a
        vector with ma = ±S; nf is the face of v's off-face component, which becomes the new major
        axis, and ``over`` = |that component| − S (2d − 1 for a texel d texels off the face).
        """
        ma = size
        if face % 2 == 1:
            ma = -size
        v = face_direction_int(face, 2 * i + 1 - size, 2 * j + 1 - size, ma)
        axis = int(2)  # noqa: UP018 (Warp: a mutable int variable)
        if wp.abs(v[0]) > size:
            axis = 0
        elif wp.abs(v[1]) > size:
            axis = 1
        nf = 2 * axis
        if v[axis] < 0:
            nf += 1
        return v, nf, wp.abs(v[axis]) - size

    @wp.func
    def texel_on(nf: int, v: wp.vec3i, size: int) -> wp.vec3i:
        """(nf, i', j'): the texel of face nf whose doubled centre coordinates are v's, clamped into the face."""
        a = face_axes_int(nf, v)
        lim = size - 1
        return wp.vec3i(nf, (wp.clamp(a[0], -lim, lim) + lim) // 2, (wp.clamp(a[1], -lim, lim) + lim) // 2)

    @wp.func
    def seamless_address(face: int, i: int, j: int, size: int) -> wp.vec3i:
        """Map texel (i, j), at most one texel off ``face`` in one axis, to (face', i', j') across the edge.

        The shared coordinate passes through unchanged and the old major axis (±S) lands on the new
        face's edge texel (``off_face``'s coordinates).
        """
        v, nf, over = off_face(face, i, j, size)
        return texel_on(nf, v, size)

    @wp.func
    def unfolded_address(face: int, i: int, j: int, size: int) -> wp.vec3i:
        """Map texel (i, j), d >= 1 texels off ``face`` in one axis, to (face', i', j') with the cube unfolded.

        The adjacent face is unfolded flat across the shared edge: the tap reads the texel d − 1
        in from that edge, the shared coordinate unchanged (a 4x4 footprint reaches d = 2; d = 1
        is ``seamless_address``'s texel). In ``off_face``'s coordinates the old major axis (±S)
        moves 2d − 1 inwards, to ±(S − 2d + 1), the new face's texel d − 1 from the edge (clamped
        into the face for d > S).
        """
        v, nf, over = off_face(face, i, j, size)
        inward = size - over
        if face % 2 == 1:
            inward = -inward
        w = wp.vec3i(v[0], v[1], v[2])
        w[face // 2] = inward  # the old major axis; only (sc, tc) on the new face are used
        return texel_on(nf, w, size)

    # cube_face breaks ties z over y over x (Vulkan's rule), cube_face_xyz x over y over z (Mesa
    # softpipe's convert_cube).
    return SimpleNamespace(
        vec3=vec3, vec2=vec2, cube_face=_cube_face_func(F, 2, 1, 0), cube_face_xyz=_cube_face_func(F, 0, 1, 2),
        face_axes=face_axes, face_direction=face_direction, face_st=face_st, face_st_derivative=face_st_derivative,
        axes_st=axes_st, axes_st_derivative=axes_st_derivative,
        face_texel_axes=face_texel_axes,
        seamless_address=seamless_address, unfolded_address=unfolded_address,
    )


@kernel_factory
def face_coords_kernel(F: Any) -> Any:
    """Kernel: per direction, face index (-1 for zero), s and t (0 for zero) and (ds, dt) per derivative."""
    fn = cube_funcs(F)
    vec3 = fn.vec3
    vec2 = wp.types.vector(2, F)

    @wp.kernel(enable_backward=False, module="unique")
    def face_coords(
        dirs: wp.array(dtype=vec3),
        ddx: wp.array(dtype=vec3),
        faces: wp.array(dtype=int),
        st: wp.array(dtype=vec2),
        dst_dx: wp.array(dtype=vec2),
    ):
        k = wp.tid()
        d = dirs[k]
        f = fn.cube_face(d)
        faces[k] = f
        if f < 0:
            st[k] = vec2(F(0.0), F(0.0))
            dst_dx[k] = vec2(F(0.0), F(0.0))
            return
        s, t, ama = fn.face_st(f, d)
        st[k] = vec2(s, t)
        dst_dx[k] = fn.face_st_derivative(f, d, ddx[k])

    return face_coords


@kernel_factory
def seamless_kernel() -> Any:
    """Kernel exposing seamless_address for tests: (face, i, j, size) -> (face', i', j')."""
    fn = cube_funcs(wp.float32)

    @wp.kernel(enable_backward=False, module="unique")
    def seamless(src: wp.array(dtype=wp.vec3i), size: int, dst: wp.array(dtype=wp.vec3i)):
        k = wp.tid()
        a = src[k]
        dst[k] = fn.seamless_address(a[0], a[1], a[2], size)

    return seamless
