"""The primitive kinds of the ray caster: each a set of small ``@wp.func`` pieces on one parameter row.

Every primitive is one row of a ``(n, PARAM_WIDTH)`` parameter array plus a kind id (its index in
``primitive_kinds``). A kind provides intersection, normal, texture coordinates and their
differentials along a surface displacement, and its curvature (for ray cones);
``sampling.kernels.raycast`` dispatches over the registered kinds in a statically unrolled loop, so
adding a kind adds one entry here and touches no other kind's code. Parameter layouts are
documented on each factory; the last six entries of every row are the 2x3 UV matrix M
(uv = M [a, b, 1] of the kind's local coordinates).
"""

# No `from __future__ import annotations`: Warp evaluates the closure-typed annotations (F, vec3).

import functools
import math
from dataclasses import dataclass
from typing import Any

import warp as wp

from sampling.kernels.types import Precision

PARAM_WIDTH = 16
"""Parameters per primitive row; the kinds' layouts are documented on their factories."""

PLANE = 0
QUAD = 1
SPHERE = 2
TRIANGLE = 3
"""Mesh triangles: registered only in kernels built for scenes with meshes (``primitive_kinds(..., True)``)."""
TRIANGLE_WIDTH = 25
"""Parameters per row of a scene with triangles (the triangle kind's layout; the other kinds use the first 16)."""



@dataclass(frozen=True)
class PrimitiveKind:
    """The ``@wp.func`` pieces of one primitive kind (all take ``(params, i, ...)``).

    Attributes:
        intersect: (params, i, O, D, clip) -> t, the nearest t > 0, or -1 for a miss; ``clip=False``
            ignores finite bounds (for helper rays in the quad derivative modes).
        normal: (params, i, P) -> the geometric unit normal (not flipped toward the ray).
        normal_diff: (params, i, P, dP) -> dN along the surface displacement dP.
        texcoord: (params, i, P) -> uv after the primitive's 2x3 UV matrix.
        texcoord_diff: (params, i, P, dP) -> duv along dP.
        curvature: (params, i, P) -> the normal curvature toward the geometric normal, the same in
            every direction on the kinds registered here (planar 0, sphere 1/r); positive where the
            surface bends away from its normal, so a mirror seen from the normal's side spreads a
            reflected ray cone.
        geo_normal: (params, i, P) -> the unit normal of the surface the hit point moves on (the
            triangle's plane; ``normal`` itself on the analytic kinds, whose shading normal is geometric).
    """

    intersect: Any
    normal: Any
    normal_diff: Any
    texcoord: Any
    texcoord_diff: Any
    curvature: Any
    geo_normal: Any = None


def _uv_matrix_funcs(F):
    vec2 = wp.types.vector(2, F)

    @wp.func
    def apply_uv(p: wp.array2d(dtype=F), i: int, a: F, b: F) -> vec2:
        return vec2(p[i, 10] * a + p[i, 11] * b + p[i, 12], p[i, 13] * a + p[i, 14] * b + p[i, 15])

    @wp.func
    def apply_uv_linear(p: wp.array2d(dtype=F), i: int, da: F, db: F) -> vec2:
        return vec2(p[i, 10] * da + p[i, 11] * db, p[i, 13] * da + p[i, 14] * db)

    return apply_uv, apply_uv_linear


def _planar_kind(F, bounded: bool) -> PrimitiveKind:
    """Plane (unbounded) or parallelogram quad: params [p0(3), e1(3), e2(3), -, M(6)].

    Local coordinates (a, b) solve P - p0 = a e1 + b e2 (a = ((P-p0) x e2).n / n.n,
    b = (e1 x (P-p0)).n / n.n, n = e1 x e2); uv = M [a, b, 1]. A quad keeps 0 <= a, b <= 1.
    """
    vec3 = wp.types.vector(3, F)
    apply_uv, apply_uv_linear = _uv_matrix_funcs(F)

    @wp.func
    def frame(p: wp.array2d(dtype=F), i: int):
        p0 = vec3(p[i, 0], p[i, 1], p[i, 2])
        e1 = vec3(p[i, 3], p[i, 4], p[i, 5])
        e2 = vec3(p[i, 6], p[i, 7], p[i, 8])
        return p0, e1, e2

    @wp.func
    def local(e1: vec3, e2: vec3, q: vec3):
        n = wp.cross(e1, e2)
        nn = wp.dot(n, n)
        return wp.dot(wp.cross(q, e2), n) / nn, wp.dot(wp.cross(e1, q), n) / nn

    @wp.func
    def intersect(p: wp.array2d(dtype=F), i: int, o: vec3, d: vec3, clip: bool) -> F:
        p0, e1, e2 = frame(p, i)
        n = wp.cross(e1, e2)
        denom = wp.dot(d, n)
        if denom == F(0.0):
            return F(-1.0)
        t = wp.dot(p0 - o, n) / denom
        if not (t > F(0.0)) or not wp.isfinite(t):
            return F(-1.0)
        if wp.static(bounded):
            if clip:
                a, b = local(e1, e2, o + t * d - p0)
                if a < F(0.0) or a > F(1.0) or b < F(0.0) or b > F(1.0):
                    return F(-1.0)
        return t

    @wp.func
    def normal(p: wp.array2d(dtype=F), i: int, x: vec3) -> vec3:
        p0, e1, e2 = frame(p, i)
        return wp.normalize(wp.cross(e1, e2))

    @wp.func
    def normal_diff(p: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3) -> vec3:
        return vec3(F(0.0), F(0.0), F(0.0))

    @wp.func
    def curvature(p: wp.array2d(dtype=F), i: int, x: vec3) -> F:
        return F(0.0)

    @wp.func
    def texcoord(p: wp.array2d(dtype=F), i: int, x: vec3):
        p0, e1, e2 = frame(p, i)
        a, b = local(e1, e2, x - p0)
        return apply_uv(p, i, a, b)

    @wp.func
    def texcoord_diff(p: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3):
        p0, e1, e2 = frame(p, i)
        da, db = local(e1, e2, dx)
        return apply_uv_linear(p, i, da, db)

    return PrimitiveKind(intersect, normal, normal_diff, texcoord, texcoord_diff, curvature, normal)


def _triangle_kind(F) -> PrimitiveKind:
    """Mesh triangle: params [p0(3), e1(3), e2(3), k, M(6), n0(3), n1 - n0(3), n2 - n0(3)].

    Corners p0, p1 = p0 + e1, p2 = p0 + e2; the barycentrics (a, b) of P are the planar kind's local
    coordinates, so uv = M [a, b, 1] with M = [uv1 - uv0, uv2 - uv0, uv0] interpolates the corner uvs
    (Igehy 1999: the uv gradient is the triangle's own). The shading normal is the normalised
    interpolation of the corner normals, m = n0 + a (n1 - n0) + b (n2 - n0), with dN = (dm - N (N.dm))/|m|.
    k is the triangle's curvature toward its shading normal, precomputed from the corner normals
    (``sampling.scene.mesh``). The bounded test is used by helper rays only with ``clip`` false (the
    BVH finds the hit triangle), so ``intersect`` is the plane of the triangle.
    """
    vec3 = wp.types.vector(3, F)
    plane = _planar_kind(F, bounded=False)

    @wp.func
    def corner_normals(p: wp.array2d(dtype=F), i: int):
        n0 = vec3(p[i, 16], p[i, 17], p[i, 18])
        d1 = vec3(p[i, 19], p[i, 20], p[i, 21])
        d2 = vec3(p[i, 22], p[i, 23], p[i, 24])
        return n0, d1, d2

    @wp.func
    def local_of(p: wp.array2d(dtype=F), i: int, q: vec3):
        e1 = vec3(p[i, 3], p[i, 4], p[i, 5])
        e2 = vec3(p[i, 6], p[i, 7], p[i, 8])
        n = wp.cross(e1, e2)
        nn = wp.dot(n, n)
        return wp.dot(wp.cross(q, e2), n) / nn, wp.dot(wp.cross(e1, q), n) / nn

    @wp.func
    def interpolated(p: wp.array2d(dtype=F), i: int, x: vec3) -> vec3:
        n0, d1, d2 = corner_normals(p, i)
        a, b = local_of(p, i, x - vec3(p[i, 0], p[i, 1], p[i, 2]))
        return n0 + a * d1 + b * d2

    @wp.func
    def normal(p: wp.array2d(dtype=F), i: int, x: vec3) -> vec3:
        m = interpolated(p, i, x)
        ml = wp.length(m)
        if ml > F(0.0):
            return m / ml
        return plane.normal(p, i, x)

    @wp.func
    def normal_diff(p: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3) -> vec3:
        m = interpolated(p, i, x)
        ml = wp.length(m)
        if not (ml > F(0.0)):
            return vec3(F(0.0), F(0.0), F(0.0))
        n0, d1, d2 = corner_normals(p, i)
        da, db = local_of(p, i, dx)
        dm = da * d1 + db * d2
        nrm = m / ml
        return (dm - nrm * wp.dot(nrm, dm)) / ml

    @wp.func
    def curvature(p: wp.array2d(dtype=F), i: int, x: vec3) -> F:
        return p[i, 9]

    return PrimitiveKind(plane.intersect, normal, normal_diff, plane.texcoord, plane.texcoord_diff, curvature,
                         plane.normal)  # fmt: skip


def _sphere_kind(F) -> PrimitiveKind:
    """Sphere: params [c(3), r, pole e_y(3), meridian e_x(3), M(6)], e_x and e_y orthonormal.

    Latitude-longitude mapping of n = (P - c)/r with e_z = e_x x e_y: phi = atan2(-n.e_z, n.e_x),
    theta = atan2(sqrt((n.e_x)^2 + (n.e_z)^2), n.e_y), (u, v) = (1/2 + phi/(2 pi), theta/pi), then M.
    At the poles (where the mapping is singular) du = 0 and dv = |dn_perp|/pi.
    """
    vec3 = wp.types.vector(3, F)
    apply_uv, apply_uv_linear = _uv_matrix_funcs(F)
    inv_two_pi = F(0.5 / math.pi)
    inv_pi = F(1.0 / math.pi)

    @wp.func
    def center(p: wp.array2d(dtype=F), i: int) -> vec3:
        return vec3(p[i, 0], p[i, 1], p[i, 2])

    @wp.func
    def axes(p: wp.array2d(dtype=F), i: int):
        ey = vec3(p[i, 4], p[i, 5], p[i, 6])
        ex = vec3(p[i, 7], p[i, 8], p[i, 9])
        return ex, ey, wp.cross(ex, ey)

    @wp.func
    def intersect(p: wp.array2d(dtype=F), i: int, o: vec3, d: vec3, clip: bool) -> F:
        r = p[i, 3]
        oc = o - center(p, i)
        a = wp.dot(d, d)
        b = wp.dot(oc, d)
        # Distance from the centre to the line, not |oc|^2 - b^2/a: no cancellation far away.
        perp = oc - (b / a) * d
        disc = r * r - wp.dot(perp, perp)
        if disc < F(0.0):
            return F(-1.0)
        h = wp.sqrt(a * disc)
        t = (-b - h) / a
        if t > F(0.0):
            return t
        t = (-b + h) / a
        if t > F(0.0):
            return t
        return F(-1.0)

    @wp.func
    def normal(p: wp.array2d(dtype=F), i: int, x: vec3) -> vec3:
        return (x - center(p, i)) / p[i, 3]

    @wp.func
    def normal_diff(p: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3) -> vec3:
        return dx / p[i, 3]

    @wp.func
    def curvature(p: wp.array2d(dtype=F), i: int, x: vec3) -> F:
        return F(1.0) / p[i, 3]

    @wp.func
    def texcoord(p: wp.array2d(dtype=F), i: int, x: vec3):
        ex, ey, ez = axes(p, i)
        n = (x - center(p, i)) / p[i, 3]
        nx = wp.dot(n, ex)
        ny = wp.dot(n, ey)
        nz = wp.dot(n, ez)
        phi = wp.atan2(-nz, nx)
        theta = wp.atan2(wp.sqrt(nx * nx + nz * nz), ny)
        return apply_uv(p, i, F(0.5) + phi * inv_two_pi, theta * inv_pi)

    @wp.func
    def texcoord_diff(p: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3):
        ex, ey, ez = axes(p, i)
        r = p[i, 3]
        n = (x - center(p, i)) / r
        dn = dx / r
        nx = wp.dot(n, ex)
        ny = wp.dot(n, ey)
        nz = wp.dot(n, ez)
        dnx = wp.dot(dn, ex)
        dny = wp.dot(dn, ey)
        dnz = wp.dot(dn, ez)
        rho2 = nx * nx + nz * nz
        du = F(0.0)
        dv = wp.sqrt(dnx * dnx + dnz * dnz) * inv_pi
        if rho2 > F(1.0e-24):
            rho = wp.sqrt(rho2)
            du = (nz * dnx - nx * dnz) / rho2 * inv_two_pi
            drho = (nx * dnx + nz * dnz) / rho
            dv = (ny * drho - rho * dny) / (rho2 + ny * ny) * inv_pi
        return apply_uv_linear(p, i, du, dv)

    return PrimitiveKind(intersect, normal, normal_diff, texcoord, texcoord_diff, curvature, normal)


@functools.cache
def primitive_kinds(precision: str, triangles: bool = False) -> tuple[PrimitiveKind, ...]:
    """The registered primitive kinds for one precision, indexed by kind id (PLANE, QUAD, SPHERE[, TRIANGLE]).

    ``triangles`` adds the mesh triangle kind; kernels of scenes without meshes are built without it,
    so they dispatch over the analytic kinds only.
    """
    F = Precision.parse(precision, "precision").warp
    kinds = (_planar_kind(F, bounded=False), _planar_kind(F, bounded=True), _sphere_kind(F))
    return (*kinds, _triangle_kind(F)) if triangles else kinds
