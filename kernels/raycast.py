"""Primary-ray casting with ray differentials: one kernel per (derivative mode, precision).

Every primitive is one row of a ``(n, PARAM_WIDTH)`` parameter array plus a kind id; each kind is a
set of small ``@wp.func`` pieces (intersection, normal, texture coordinates and their differentials)
registered in ``primitive_kinds(F)``. The kernel dispatches over the registered kinds in a statically
unrolled loop, so adding a kind adds one entry and touches no other kind's code.

Derivative modes:
  * ``exact``: Igehy 1999 ray differentials. A pinhole ray D(x, y) = d/|d| with
    d = f + (x - W/2) rs + (y - H/2) ds has dD = (d.d dd - (d.dd) d) / |d|^3; at the hit P = O + t D
    (O fixed) the transfer onto the tangent plane gives dt = -t (dD.N)/(D.N) and dP = t dD + dt D.
    Texture coordinates and normals are differentiated along dP; the mirror direction
    R = D - 2 (D.N) N has dR = dD - 2 [(D.N) dN + (dD.N + D.dN) N].
  * ``coarse`` / ``fine``: GLSL dFdx/dFdy over 2x2 pixel quads. Each pixel re-casts the rays of the
    quad pixels it needs against its own primitive (bounds ignored, as a rasteriser's helper
    invocations extrapolate a triangle's attributes); a sphere ray that misses falls back to the
    tangent plane at the pixel's own hit. Coarse uses the quad's top-left row and column for all
    four pixels; fine uses the pixel's own row and column.
"""

# No `from __future__ import annotations`: Warp evaluates the closure-typed annotations (F, vec3).

import functools
import math
from dataclasses import dataclass
from typing import Any

import warp as wp

PARAM_WIDTH = 16
"""Parameters per primitive row; the kinds' layouts are documented on their factories."""

PLANE = 0
QUAD = 1
SPHERE = 2

DERIVATIVE_MODES = ("exact", "coarse", "fine")

_SCALARS = {"float32": wp.float32, "float64": wp.float64}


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
    """

    intersect: Any
    normal: Any
    normal_diff: Any
    texcoord: Any
    texcoord_diff: Any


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
    def texcoord(p: wp.array2d(dtype=F), i: int, x: vec3):
        p0, e1, e2 = frame(p, i)
        a, b = local(e1, e2, x - p0)
        return apply_uv(p, i, a, b)

    @wp.func
    def texcoord_diff(p: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3):
        p0, e1, e2 = frame(p, i)
        da, db = local(e1, e2, dx)
        return apply_uv_linear(p, i, da, db)

    return PrimitiveKind(intersect, normal, normal_diff, texcoord, texcoord_diff)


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

    return PrimitiveKind(intersect, normal, normal_diff, texcoord, texcoord_diff)


@functools.cache
def primitive_kinds(precision: str) -> tuple[PrimitiveKind, ...]:
    """The registered primitive kinds for one precision, indexed by kind id (PLANE, QUAD, SPHERE)."""
    F = _SCALARS[precision]
    return (_planar_kind(F, bounded=False), _planar_kind(F, bounded=True), _sphere_kind(F))


@functools.cache
def raycast_kernel(mode: str, precision: str):
    """The primary-ray kernel for one derivative mode and precision (cached, one module each).

    Arguments, in order: eye, forward, rs, ds (vec3: camera position, view direction, world step
    of one pixel right and one pixel down on the image plane at distance 1), half_w, half_h (W/2,
    H/2), width, n_pixels, kinds (int32 per primitive), params (F, (n, PARAM_WIDTH)), prim_material
    (int32), n_prims; outputs per pixel: prim_id, material_id, t, position, normal, uv, duv_dx,
    duv_dy, direction, ddir_dx, ddir_dy, reflected, drefl_dx, drefl_dy; and the tile start index.
    """
    if mode not in DERIVATIVE_MODES:
        raise ValueError(f"mode: {mode!r} is not one of {DERIVATIVE_MODES}")
    if precision not in _SCALARS:
        raise ValueError(f"precision: {precision!r} is not one of {tuple(_SCALARS)}")
    F = _SCALARS[precision]
    vec2 = wp.types.vector(2, F)
    vec3 = wp.types.vector(3, F)
    kinds_funcs = primitive_kinds(precision)
    n_kinds = len(kinds_funcs)
    exact = mode == "exact"
    coarse = mode == "coarse"

    @wp.func
    def ray_dir(forward: vec3, rs: vec3, ds: vec3, half_w: F, half_h: F, px: F, py: F) -> vec3:
        return forward + (px - half_w) * rs + (py - half_h) * ds

    @wp.func
    def unit_dir_diff(d: vec3, dd: vec3) -> vec3:
        dd2 = wp.dot(d, d)
        return (dd2 * dd - wp.dot(d, dd) * d) / (dd2 * wp.sqrt(dd2))

    @wp.func
    def intersect(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, o: vec3,
                  d: vec3, clip: bool) -> F:
        t = F(-1.0)
        kind = kinds[i]
        for k in range(wp.static(n_kinds)):
            if kind == k:
                t = wp.static(kinds_funcs[k].intersect)(params, i, o, d, clip)
        return t

    @wp.func
    def normal(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, x: vec3) -> vec3:
        n = vec3(F(0.0), F(0.0), F(0.0))
        kind = kinds[i]
        for k in range(wp.static(n_kinds)):
            if kind == k:
                n = wp.static(kinds_funcs[k].normal)(params, i, x)
        return n

    @wp.func
    def normal_diff(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, x: vec3,
                    dx: vec3) -> vec3:
        dn = vec3(F(0.0), F(0.0), F(0.0))
        kind = kinds[i]
        for k in range(wp.static(n_kinds)):
            if kind == k:
                dn = wp.static(kinds_funcs[k].normal_diff)(params, i, x, dx)
        return dn

    @wp.func
    def texcoord(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, x: vec3) -> vec2:
        uv = vec2(F(0.0), F(0.0))
        kind = kinds[i]
        for k in range(wp.static(n_kinds)):
            if kind == k:
                uv = wp.static(kinds_funcs[k].texcoord)(params, i, x)
        return uv

    @wp.func
    def texcoord_diff(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, x: vec3,
                      dx: vec3) -> vec2:
        duv = vec2(F(0.0), F(0.0))
        kind = kinds[i]
        for k in range(wp.static(n_kinds)):
            if kind == k:
                duv = wp.static(kinds_funcs[k].texcoord_diff)(params, i, x, dx)
        return duv

    @wp.func
    def reflect(d: vec3, n: vec3) -> vec3:
        return d - F(2.0) * wp.dot(d, n) * n

    @wp.func
    def helper_sample(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, eye: vec3,
                      forward: vec3, rs: vec3, ds: vec3, half_w: F, half_h: F, px: F, py: F,
                      hit_p: vec3, hit_n: vec3, t_hit: F):
        # A helper invocation's (uv, D, R) at pixel centre (px, py), extrapolated on primitive i.
        dv = wp.normalize(ray_dir(forward, rs, ds, half_w, half_h, px, py))
        t = intersect(kinds, params, i, eye, dv, False)
        if not (t > F(0.0)):
            t = wp.dot(hit_p - eye, hit_n) / wp.dot(dv, hit_n)
            if not (t > F(0.0)) or not wp.isfinite(t):
                t = t_hit
        x = eye + t * dv
        n = wp.normalize(normal(kinds, params, i, x))
        if wp.dot(dv, n) > F(0.0):
            n = -n
        return texcoord(kinds, params, i, x), dv, reflect(dv, n)

    @wp.kernel(enable_backward=False, module="unique")
    def raycast(
        eye: vec3,
        forward: vec3,
        rs: vec3,
        ds: vec3,
        half_w: F,
        half_h: F,
        width: int,
        n_pixels: int,
        kinds: wp.array(dtype=wp.int32),
        params: wp.array2d(dtype=F),
        prim_material: wp.array(dtype=wp.int32),
        n_prims: int,
        prim_id: wp.array(dtype=wp.int32),
        material_id: wp.array(dtype=wp.int32),
        t_out: wp.array(dtype=F),
        position: wp.array(dtype=vec3),
        normal_out: wp.array(dtype=vec3),
        uv: wp.array(dtype=vec2),
        duv_dx: wp.array(dtype=vec2),
        duv_dy: wp.array(dtype=vec2),
        direction: wp.array(dtype=vec3),
        ddir_dx: wp.array(dtype=vec3),
        ddir_dy: wp.array(dtype=vec3),
        reflected: wp.array(dtype=vec3),
        drefl_dx: wp.array(dtype=vec3),
        drefl_dy: wp.array(dtype=vec3),
        start: int,
    ):
        pix = wp.tid() + start
        if pix >= n_pixels:
            return
        xi = pix % width
        yi = pix / width
        px = F(xi) + F(0.5)
        py = F(yi) + F(0.5)
        d = ray_dir(forward, rs, ds, half_w, half_h, px, py)
        dv = wp.normalize(d)
        ddx = unit_dir_diff(d, rs)
        ddy = unit_dir_diff(d, ds)

        best = wp.int32(-1)  # a dynamic variable: Warp refuses to mutate a literal in a loop
        t_best = F(0.0)
        for i in range(n_prims):
            t = intersect(kinds, params, i, eye, dv, True)
            if t > F(0.0) and (best < 0 or t < t_best):
                best = i
                t_best = t

        zero3 = vec3(F(0.0), F(0.0), F(0.0))
        zero2 = vec2(F(0.0), F(0.0))
        direction[pix] = dv
        prim_id[pix] = best
        if best < 0:
            if wp.static(not exact):
                # Helper pixels of a miss see the same miss: differences of the ray direction only.
                x0 = F(xi - xi % 2) + F(0.5)
                y0 = F(yi - yi % 2) + F(0.5)
                ax = px
                ay = py
                if wp.static(coarse):
                    ax = x0
                    ay = y0
                ddx = wp.normalize(ray_dir(forward, rs, ds, half_w, half_h, x0 + F(1.0), ay)) - wp.normalize(
                    ray_dir(forward, rs, ds, half_w, half_h, x0, ay))
                ddy = wp.normalize(ray_dir(forward, rs, ds, half_w, half_h, ax, y0 + F(1.0))) - wp.normalize(
                    ray_dir(forward, rs, ds, half_w, half_h, ax, y0))
            ddir_dx[pix] = ddx
            ddir_dy[pix] = ddy
            material_id[pix] = -1
            t_out[pix] = F(wp.inf)
            position[pix] = zero3
            normal_out[pix] = zero3
            uv[pix] = zero2
            duv_dx[pix] = zero2
            duv_dy[pix] = zero2
            reflected[pix] = zero3
            drefl_dx[pix] = zero3
            drefl_dy[pix] = zero3
            return

        x = eye + t_best * dv
        n = normal(kinds, params, best, x)
        sign = F(1.0)
        if wp.dot(dv, n) > F(0.0):
            sign = F(-1.0)
        n = sign * n
        r = reflect(dv, n)
        material_id[pix] = prim_material[best]
        t_out[pix] = t_best
        position[pix] = x
        normal_out[pix] = n
        uv[pix] = texcoord(kinds, params, best, x)
        reflected[pix] = r

        if wp.static(exact):
            dn_dot = wp.dot(dv, n)
            dtx = -t_best * wp.dot(ddx, n) / dn_dot
            dty = -t_best * wp.dot(ddy, n) / dn_dot
            dpx = t_best * ddx + dtx * dv
            dpy = t_best * ddy + dty * dv
            duv_dx[pix] = texcoord_diff(kinds, params, best, x, dpx)
            duv_dy[pix] = texcoord_diff(kinds, params, best, x, dpy)
            dnx = sign * normal_diff(kinds, params, best, x, dpx)
            dny = sign * normal_diff(kinds, params, best, x, dpy)
            ddir_dx[pix] = ddx
            ddir_dy[pix] = ddy
            drefl_dx[pix] = ddx - F(2.0) * (dn_dot * dnx + (wp.dot(ddx, n) + wp.dot(dv, dnx)) * n)
            drefl_dy[pix] = ddy - F(2.0) * (dn_dot * dny + (wp.dot(ddy, n) + wp.dot(dv, dny)) * n)
        else:
            x0 = F(xi - xi % 2) + F(0.5)
            y0 = F(yi - yi % 2) + F(0.5)
            ax = px
            ay = py
            if wp.static(coarse):
                ax = x0
                ay = y0
            uv_a, d_a, r_a = helper_sample(kinds, params, best, eye, forward, rs, ds, half_w, half_h, x0, ay,
                                           x, n, t_best)
            uv_b, d_b, r_b = helper_sample(kinds, params, best, eye, forward, rs, ds, half_w, half_h,
                                           x0 + F(1.0), ay, x, n, t_best)
            uv_c, d_c, r_c = helper_sample(kinds, params, best, eye, forward, rs, ds, half_w, half_h, ax, y0,
                                           x, n, t_best)
            uv_d, d_d, r_d = helper_sample(kinds, params, best, eye, forward, rs, ds, half_w, half_h, ax,
                                           y0 + F(1.0), x, n, t_best)
            duv_dx[pix] = uv_b - uv_a
            duv_dy[pix] = uv_d - uv_c
            ddir_dx[pix] = d_b - d_a
            ddir_dy[pix] = d_d - d_c
            drefl_dx[pix] = r_b - r_a
            drefl_dy[pix] = r_d - r_c

    return raycast
