"""Primary-ray casting with ray differentials or ray cones: one kernel per (derivative mode, precision).

Primitives are rows of a parameter array plus kind ids; each kind's ``@wp.func`` pieces live in
``sampling.kernels.surfaces`` and the kernel dispatches over them in a statically unrolled loop.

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
  * ``cone`` / ``cone_aniso``: ray cones (``sampling.kernels.cones``): the isotropic cone λ as an
    isotropic uv pair, or the anisotropic cone's ellipse axes as textureGrad gradients; the
    environment lookups' direction derivatives from the primary or the reflected cone's spread.

Every mode writes the cone state (width at the hit, spread of the cone leaving it along R), so the
LOD sources can be compared pixel by pixel.
"""


# No `from __future__ import annotations`: Warp evaluates the closure-typed annotations (F, vec3).

import functools
from types import SimpleNamespace

import warp as wp

from sampling.kernels.cones import cone_funcs
from sampling.kernels.surfaces import PARAM_WIDTH, PLANE, QUAD, SPHERE, primitive_kinds
from sampling.kernels.types import Precision, kernel_factory

__all__ = ["DERIVATIVE_MODES", "PARAM_WIDTH", "PLANE", "QUAD", "SPHERE", "raycast_kernel", "scene_funcs"]

DERIVATIVE_MODES = ("exact", "coarse", "fine", "cone", "cone_aniso")


@functools.cache
def scene_funcs(precision: str, triangles: bool = False) -> SimpleNamespace:
    """The per-ray ``@wp.func`` pieces of one precision, shared by every kernel that traces the scene.

    Members: ``vec2``, ``vec3``; ``ray_dir(forward, rs, ds, half_w, half_h, px, py)`` (unnormalised
    pinhole direction through image position (px, py)), ``unit_dir_diff(d, dd)`` (differential of
    d/|d|), ``intersect(kinds, params, i, o, d, clip)``, ``normal``, ``normal_diff``, ``texcoord``,
    ``texcoord_diff``, ``curvature`` (dispatch over the primitive kinds), ``reflect(d, n)``, and
    ``closest_hit(kinds, params, n_prims, mesh, o, d) -> (prim, t)`` (prim -1 on a miss).

    With ``triangles`` the scene's rows ``n_prims ..`` are mesh triangles (kind TRIANGLE), row
    ``n_prims + f`` for face f of the Warp mesh ``mesh`` (a ``wp.Mesh`` id of the same triangles in
    float32): ``closest_hit`` asks its BVH (``wp.mesh_query_ray``) for the nearest face no farther
    than the nearest analytic hit, then intersects that face's plane again in the kernel's precision,
    so a float64 kernel gets a float64 hit point on the triangle the BVH chose. Without ``triangles``
    ``mesh`` is ignored and ``geo_normal`` is ``normal``.
    """
    F = Precision.parse(precision, "precision").warp
    vec2 = wp.types.vector(2, F)
    vec3 = wp.types.vector(3, F)
    kinds_funcs = primitive_kinds(precision, triangles)
    n_kinds = len(kinds_funcs)

    @wp.func
    def ray_dir(forward: vec3, rs: vec3, ds: vec3, half_w: F, half_h: F, px: F, py: F) -> vec3:
        return forward + (px - half_w) * rs + (py - half_h) * ds

    @wp.func
    def unit_dir_diff(d: vec3, dd: vec3) -> vec3:
        dd2 = wp.dot(d, d)
        return (dd2 * dd - wp.dot(d, dd) * d) / (dd2 * wp.sqrt(dd2))

    def at_point(member: str, R: type):
        # Dispatch over the kinds of one member taking a point x: R's zero where no kind matches.
        funcs = [getattr(kind_funcs, member) for kind_funcs in kinds_funcs]

        @wp.func
        def dispatch(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, x: vec3):
            r = R(F(0.0))
            kind = kinds[i]
            for k in range(wp.static(n_kinds)):
                if kind == k:
                    r = wp.static(funcs[k])(params, i, x)
            return r

        return dispatch

    def along(member: str, R: type):
        # The same for a member differentiated along dx at x.
        funcs = [getattr(kind_funcs, member) for kind_funcs in kinds_funcs]

        @wp.func
        def dispatch(kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, x: vec3, dx: vec3):
            r = R(F(0.0))
            kind = kinds[i]
            for k in range(wp.static(n_kinds)):
                if kind == k:
                    r = wp.static(funcs[k])(params, i, x, dx)
            return r

        return dispatch

    @wp.func
    def intersect(
        kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), i: int, o: vec3, d: vec3, clip: bool
    ) -> F:
        t = F(-1.0)
        kind = kinds[i]
        for k in range(wp.static(n_kinds)):
            if kind == k:
                t = wp.static(kinds_funcs[k].intersect)(params, i, o, d, clip)
        return t

    normal, texcoord, curvature = at_point("normal", vec3), at_point("texcoord", vec2), at_point("curvature", F)
    geo_normal = at_point("geo_normal", vec3) if triangles else normal
    normal_diff, texcoord_diff = along("normal_diff", vec3), along("texcoord_diff", vec2)

    @wp.func
    def reflect(d: vec3, n: vec3) -> vec3:
        return d - F(2.0) * wp.dot(d, n) * n

    @wp.func
    def closest_hit(
        kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F), n_prims: int, mesh: wp.uint64, o: vec3, d: vec3
    ):
        best = wp.int32(-1)  # a dynamic variable: Warp refuses to mutate a literal in a loop
        t_best = F(0.0)
        for i in range(n_prims):
            t = intersect(kinds, params, i, o, d, True)
            if t > F(0.0) and (best < 0 or t < t_best):
                best = i
                t_best = t
        if wp.static(triangles):
            max_t = wp.float32(3.0e38)
            if best >= 0:
                max_t = wp.float32(t_best)
            q = wp.mesh_query_ray(mesh, wp.vec3f(o), wp.vec3f(d), max_t)
            if q.result:
                row = n_prims + q.face
                t = intersect(kinds, params, row, o, d, False)
                if not (t > F(0.0)):  # parallel to the plane in F although float32 hit it
                    t = F(q.t)
                if best < 0 or t < t_best:
                    best = row
                    t_best = t
        return best, t_best

    return SimpleNamespace(
        vec2=vec2, vec3=vec3, ray_dir=ray_dir, unit_dir_diff=unit_dir_diff, intersect=intersect, normal=normal,
        normal_diff=normal_diff, texcoord=texcoord, texcoord_diff=texcoord_diff, curvature=curvature,
        reflect=reflect, closest_hit=closest_hit, geo_normal=geo_normal,
    )


@kernel_factory
def raycast_kernel(mode: str, precision: str, triangles: bool = False):
    """The primary-ray kernel for one derivative mode and precision (cached, one module each).

    Arguments, in order: eye, forward, rs, ds (vec3: camera position, view direction, world step
    of one pixel right and one pixel down on the image plane at distance 1), half_w, half_h (W/2,
    H/2), width, n_pixels, kinds (int32 per primitive), params (F, (n, PARAM_WIDTH)), prim_material
    (int32), n_prims, mesh (uint64 ``wp.Mesh`` id of the triangle rows, read only when the kernel is
    built with ``triangles``; see ``scene_funcs``), points (vec2 image positions, read only when
    use_points != 0: then ray k goes
    through points[k] instead of pixel k's centre), use_points; outputs per ray: prim_id,
    material_id, t, position, normal, uv, duv_dx, duv_dy, direction, ddir_dx, ddir_dy, reflected,
    drefl_dx, drefl_dy, cone_width, cone_spread; and the tile start index.
    """
    if mode not in DERIVATIVE_MODES:
        raise ValueError(f"mode: {mode!r} is not one of {DERIVATIVE_MODES}")
    F = Precision.parse(precision, "precision").warp
    vec2 = wp.types.vector(2, F)
    vec3 = wp.types.vector(3, F)
    exact = mode == "exact"
    coarse = mode == "coarse"
    cone = mode in ("cone", "cone_aniso")
    cone_aniso = mode == "cone_aniso"

    fn = scene_funcs(precision, triangles)
    ray_dir, unit_dir_diff, intersect, normal = fn.ray_dir, fn.unit_dir_diff, fn.intersect, fn.normal
    normal_diff, texcoord, texcoord_diff, reflect = fn.normal_diff, fn.texcoord, fn.texcoord_diff, fn.reflect
    cn = cone_funcs(precision)

    @wp.func
    def helper_sample(
        kinds: wp.array(dtype=wp.int32),
        params: wp.array2d(dtype=F),
        i: int,
        eye: vec3,
        forward: vec3,
        rs: vec3,
        ds: vec3,
        half_w: F,
        half_h: F,
        px: F,
        py: F,
        hit_p: vec3,
        hit_n: vec3,
        t_hit: F,
    ):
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

    @wp.func
    def quad_rows(xi: int, yi: int, px: F, py: F):
        # The quad's top-left pixel centre (x0, y0) and the point (ax, ay) whose row and column the
        # differences take: the quad's own for coarse, the pixel's for fine.
        x0 = F(xi - xi % 2) + F(0.5)
        y0 = F(yi - yi % 2) + F(0.5)
        ax = px
        ay = py
        if wp.static(coarse):
            ax = x0
            ay = y0
        return x0, y0, ax, ay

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
        mesh: wp.uint64,
        points: wp.array(dtype=vec2),
        use_points: int,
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
        cone_width: wp.array(dtype=F),
        cone_spread: wp.array(dtype=F),
        start: int,
    ):
        pix = wp.tid() + start
        if pix >= n_pixels:
            return
        xi = pix % width
        yi = pix / width
        px = F(xi) + F(0.5)
        py = F(yi) + F(0.5)
        if use_points != 0:
            # Rays through given sub-pixel positions (supersampled ground truth); exact mode only.
            px = points[pix][0]
            py = points[pix][1]
        d = ray_dir(forward, rs, ds, half_w, half_h, px, py)
        dv = wp.normalize(d)
        ddx = unit_dir_diff(d, rs)
        ddy = unit_dir_diff(d, ds)

        best, t_best = fn.closest_hit(kinds, params, n_prims, mesh, eye, dv)
        # The pixel spread angle: |ds| = 2 tan(fov_y/2)/H is one pixel at distance 1 on the axis.
        alpha = wp.atan(wp.length(ds))

        zero3 = vec3(F(0.0), F(0.0), F(0.0))
        zero2 = vec2(F(0.0), F(0.0))
        direction[pix] = dv
        prim_id[pix] = best
        if best < 0:
            if wp.static(cone):
                ddx, ddy = cn.cube_gradients(dv, alpha)
            elif wp.static(not exact):
                # Helper pixels of a miss see the same miss: differences of the ray direction only.
                x0, y0, ax, ay = quad_rows(xi, yi, px, py)
                ddx = wp.normalize(ray_dir(forward, rs, ds, half_w, half_h, x0 + F(1.0), ay)) - wp.normalize(
                    ray_dir(forward, rs, ds, half_w, half_h, x0, ay)
                )
                ddy = wp.normalize(ray_dir(forward, rs, ds, half_w, half_h, ax, y0 + F(1.0))) - wp.normalize(
                    ray_dir(forward, rs, ds, half_w, half_h, ax, y0)
                )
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
            cone_width[pix] = F(0.0)
            cone_spread[pix] = alpha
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
        # The cone reaches the hit with width w = α t; the facing side's curvature spreads the
        # reflected cone (a convex mirror, seen from outside) or focuses it (from inside: sign -1).
        w = alpha * t_best
        cos_nd = cn.floored_cos(n, dv)
        spread = alpha + F(2.0) * cn.surface_spread(sign * fn.curvature(kinds, params, best, x), w)
        cone_width[pix] = w
        cone_spread[pix] = spread

        if wp.static(cone):
            if wp.static(cone_aniso):
                ax1, ax2 = cn.ellipse_axes(n, dv, w)
                duv_dx[pix] = texcoord_diff(kinds, params, best, x, ax1)
                duv_dy[pix] = texcoord_diff(kinds, params, best, x, ax2)
            else:
                t1, t2 = cn.tangent_frame(n)
                ell = cn.iso_length(
                    texcoord_diff(kinds, params, best, x, t1), texcoord_diff(kinds, params, best, x, t2), w, cos_nd
                )
                duv_dx[pix] = vec2(ell, F(0.0))
                duv_dy[pix] = vec2(F(0.0), ell)
            ddx, ddy = cn.cube_gradients(dv, alpha)
            ddir_dx[pix] = ddx
            ddir_dy[pix] = ddy
            drx, dry = cn.cube_gradients(r, spread)
            drefl_dx[pix] = drx
            drefl_dy[pix] = dry
        elif wp.static(exact):
            dn_dot = wp.dot(dv, n)
            # The hit moves on the surface's own tangent plane: a triangle's, not its shading normal's.
            ng = n
            if wp.static(triangles):
                ng = fn.geo_normal(kinds, params, best, x)
            dg_dot = wp.dot(dv, ng)
            dtx = -t_best * wp.dot(ddx, ng) / dg_dot
            dty = -t_best * wp.dot(ddy, ng) / dg_dot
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
            x0, y0, ax, ay = quad_rows(xi, yi, px, py)
            uv_a, d_a, r_a = helper_sample(
                kinds, params, best, eye, forward, rs, ds, half_w, half_h, x0, ay, x, n, t_best
            )
            uv_b, d_b, r_b = helper_sample(
                kinds, params, best, eye, forward, rs, ds, half_w, half_h, x0 + F(1.0), ay, x, n, t_best
            )
            uv_c, d_c, r_c = helper_sample(
                kinds, params, best, eye, forward, rs, ds, half_w, half_h, ax, y0, x, n, t_best
            )
            uv_d, d_d, r_d = helper_sample(
                kinds, params, best, eye, forward, rs, ds, half_w, half_h, ax, y0 + F(1.0), x, n, t_best
            )
            duv_dx[pix] = uv_b - uv_a
            duv_dy[pix] = uv_d - uv_c
            ddir_dx[pix] = d_b - d_a
            ddir_dy[pix] = d_d - d_c
            drefl_dx[pix] = r_b - r_a
            drefl_dy[pix] = r_d - r_c

    return raycast
