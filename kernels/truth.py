"""The scene's ground truth in fused kernels: every sub-sample traced, shaded and accumulated on the device.

Each sub-sample is the exact camera ray through a jittered image position, the closest hit, level 0
of the hit material's texture reconstructed bilinearly (GL LINEAR with the material's wrap modes),
mirrors by the environment cube map's level 0 at the reflected direction, diffuse surfaces by the
irradiance map at the normal, misses by the background; float64 throughout, accumulated in float64.
Nothing of a filter under test is used: no mip level, no LOD, no anisotropy, no ray differential.

One sample set serves both pixel filters. ``truth_box_kernel`` gives each pixel's square its own
n x n jittered strata (one thread per pixel) and integrates the box filter, refining the pixel until
its standard error reaches the target or n the cap. Every sample also lies in the Gaussian support
(radius 1 around the centre, w(r) = exp(-2 r^2) - exp(-2)) of up to four pixels: the kernel adds it,
weighted, to nine partial sums per pixel (one per neighbour whose centre may be within 1), and
``truth_gauss_kernel`` combines each pixel's nine neighbours' partial sums, each sample weighted by
its stratum's area 1/n_Q^2, into the ratio estimate sum(w f A) / sum(w A). The image is padded by a
ring of one pixel, sampled but not reported, so border pixels see their whole Gaussian support.
Each sample is traced once and used by one box and up to four Gaussians.

Standard error: the collapsed-strata estimator (Cochran, Sampling Techniques, 3rd ed. §5A.12):
horizontally adjacent strata (2k, 2k+1) are treated as one stratum holding two samples, so
Var(mean) ~ sum over pairs of (f_a - f_b)^2 / N^2. It overestimates the variance of a smooth
integrand (it counts the change of the mean between paired strata as noise) and is close for edges,
so refinement never stops early on its account. For the Gaussian ratio estimator the paired terms
are z = w A (f - I), expanded as A2 - 2 I AB + I^2 B2 so that the partial sums suffice. Errors are
measured on display-range values (each sample clamped to [0, 1], as the report's metrics are), so
an HDR sun does not keep a pixel refining forever; the images are the unclamped means.
"""

import functools
import math
from typing import Any

import warp as wp

from sampling.kernels.cube import cube_funcs
from sampling.kernels.cube_fetch import make_cube_level_filter
from sampling.kernels.raycast import scene_funcs
from sampling.kernels.texel import make_texel_funcs
from sampling.kernels.types import Wrap, kernel_factory

F = wp.float64
vec2 = wp.vec2d
vec3 = wp.vec3d
vec4 = wp.vec4d

GAUSSIAN_ALPHA = 2.0
"""The Gaussian pixel filter's w(r) = exp(-alpha r^2) - exp(-alpha), r < 1 (the EWA weight)."""
EDGE = math.exp(-GAUSSIAN_ALPHA)

MAX_ROUNDS = 12
"""Refinement rounds a pixel can take (n at least doubles each round: more than any strata cap needs)."""

# Material kinds of the fused shader (the caller maps scene materials onto these).
TEXTURE = "texture"
CUBE = "cube"  # the environment at the reflected direction (a mirror)
IRRADIANCE = "irradiance"  # the irradiance map at the normal (a diffuse surface)
CONSTANT = "constant"  # a flat colour (fallback shaders, colour backgrounds)


@wp.struct
class TruthCamera:
    """The pinhole camera as the ray caster builds its rays (see ``scene_funcs.ray_dir``)."""

    eye: wp.vec3d
    forward: wp.vec3d
    rs: wp.vec3d
    ds: wp.vec3d
    half_w: wp.float64
    half_h: wp.float64
    width: int


@functools.cache
def _to_rgb(channels: int):
    """vec4 -> vec3 as the renderer's ``to_rgb``: grey replicated, two channels get blue 0."""
    if channels == 1:

        @wp.func
        def to_rgb(c: vec4) -> vec3:
            return vec3(c[0], c[0], c[0])

    elif channels == 2:

        @wp.func
        def to_rgb(c: vec4) -> vec3:
            return vec3(c[0], c[1], F(0.0))

    else:

        @wp.func
        def to_rgb(c: vec4) -> vec3:
            return vec3(c[0], c[1], c[2])

    return to_rgb


@functools.cache
def _cube_level0(seamless: bool, channels: int):
    """``lookup(texels, levels, d) -> rgb``: GL LINEAR on level 0 of a cube map along direction d."""
    fn = cube_funcs(F)
    level_filter = make_cube_level_filter(F, True, seamless)
    to_rgb = _to_rgb(channels)

    @wp.func
    def lookup(texels: wp.array(dtype=vec4), levels: wp.array(dtype=wp.vec3i), d: vec3) -> vec3:
        face = fn.cube_face(d)
        if face < 0:
            return vec3(F(0.0), F(0.0), F(0.0))
        s, t, ama = fn.face_st(face, d)
        c, n = level_filter(texels, levels, 0, s, t, face)
        return to_rgb(c)

    return lookup


def _material_shader(spec: tuple, seamless: bool, triangles: bool):
    """``shade(maps..., m, kinds, params, prim, x, dv, n) -> rgb`` of one material spec at hit x of ray dv.

    Each shader derives only what it reads (uv for a texture, the reflected direction for a mirror):
    a sphere's uv costs two atan2 that a mirror sphere never needs.
    """
    sf = scene_funcs("float64", triangles)
    kind = spec[0]
    if kind not in (TEXTURE, CUBE, IRRADIANCE, CONSTANT):
        raise ValueError(f"material spec: unknown kind {kind!r}")
    texture = kind == TEXTURE
    reflect = kind == CUBE
    irradiance = kind == IRRADIANCE
    # Pieces of the other kinds are never generated (their branches are static) but must name
    # valid functions: any texel and cube pieces do.
    wraps = spec[1:3] if texture else (Wrap.REPEAT, Wrap.REPEAT)
    bilinear = make_texel_funcs(F, *wraps).bilinear
    to_rgb = _to_rgb(spec[3] if texture else 4)
    lookup = _cube_level0(seamless, spec[1] if reflect or irradiance else 4)

    @wp.func
    def shade(
        tex: wp.array(dtype=vec4), tex_levels: wp.array(dtype=wp.vec3i), env: wp.array(dtype=vec4),
        env_levels: wp.array(dtype=wp.vec3i), irr: wp.array(dtype=vec4), irr_levels: wp.array(dtype=wp.vec3i),
        borders: wp.array(dtype=vec4), scales: wp.array(dtype=vec3), m: int, kinds: wp.array(dtype=wp.int32),
        params: wp.array2d(dtype=F), prim: int, x: vec3, dv: vec3, n: vec3,
    ) -> vec3:
        if wp.static(texture):
            uv = sf.texcoord(kinds, params, prim, x)
            return wp.cw_mul(to_rgb(bilinear(tex, tex_levels[m], uv[0], uv[1], borders[m])), scales[m])
        if wp.static(reflect):
            return wp.cw_mul(lookup(env, env_levels, sf.reflect(dv, n)), scales[m])
        if wp.static(irradiance):
            return wp.cw_mul(lookup(irr, irr_levels, n), scales[m])
        return scales[m]

    return shade


def _radiance_func(materials: tuple, background: tuple, seamless: bool, triangles: bool):
    """``radiance(cam, scene..., px, py) -> rgb``: one sub-sample through image position (px, py)."""
    sf = scene_funcs("float64", triangles)
    shaders = [_material_shader(spec, seamless, triangles) for spec in materials]
    n_mat = len(shaders)
    bg_cube = background[0] == CUBE
    bg_lookup = _cube_level0(seamless, background[1] if bg_cube else 4)

    @wp.func
    def radiance(
        cam: TruthCamera, kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F),
        prim_material: wp.array(dtype=wp.int32), n_prims: int, mesh: wp.uint64,
        tex: wp.array(dtype=vec4), tex_levels: wp.array(dtype=wp.vec3i), env: wp.array(dtype=vec4),
        env_levels: wp.array(dtype=wp.vec3i), irr: wp.array(dtype=vec4), irr_levels: wp.array(dtype=wp.vec3i),
        borders: wp.array(dtype=vec4), scales: wp.array(dtype=vec3), bg_scale: vec3, px: F, py: F,
    ) -> vec3:
        dv = wp.normalize(sf.ray_dir(cam.forward, cam.rs, cam.ds, cam.half_w, cam.half_h, px, py))
        prim, t = sf.closest_hit(kinds, params, n_prims, mesh, cam.eye, dv)
        if prim < 0:
            if wp.static(bg_cube):
                return wp.cw_mul(bg_lookup(env, env_levels, dv), bg_scale)
            return bg_scale
        x = cam.eye + t * dv
        n = sf.normal(kinds, params, prim, x)
        if wp.dot(dv, n) > F(0.0):
            n = -n
        m = prim_material[prim]
        c = vec3(F(0.0), F(0.0), F(0.0))
        for k in range(wp.static(n_mat)):
            if m == k:
                c = wp.static(shaders[k])(
                    tex, tex_levels, env, env_levels, irr, irr_levels, borders, scales, k, kinds, params, prim, x, dv, n
                )
        return c

    return radiance


@wp.func
def clamp01(c: vec3) -> vec3:
    """Each channel clamped to the display range [0, 1]."""
    return vec3(wp.clamp(c[0], F(0.0), F(1.0)), wp.clamp(c[1], F(0.0), F(1.0)), wp.clamp(c[2], F(0.0), F(1.0)))


@wp.func
def max3(v: vec3) -> F:
    """The largest channel."""
    return wp.max(v[0], wp.max(v[1], v[2]))


@wp.func
def gaussian_weight(u: F, v: F) -> F:
    """w(r) = exp(-2 r^2) - exp(-2) for r < 1, else 0 (exp in float32: the weight needs no more)."""
    r2 = u * u + v * v
    if r2 >= F(1.0):
        return F(0.0)
    return F(wp.exp(wp.float32(-GAUSSIAN_ALPHA) * wp.float32(r2))) - F(EDGE)



@kernel_factory
def truth_box_kernel(materials: tuple, background: tuple, seamless: bool, triangles: bool = False) -> Any:
    """The sampling kernel for one scene shape (cached, one module each): box truth and Gaussian partial sums.

    Args:
        materials: one spec per scene material, in material-id order: ``("texture", wrap_u, wrap_v,
            channels)``, ``("cube", channels)`` (environment at the reflected direction),
            ``("irradiance", channels)`` (irradiance map at the normal) or ``("constant",)``; material m
            reads ``tex_levels[m]``, ``borders[m]`` and multiplies by ``scales[m]`` (a constant's colour).
        background: ``("cube", channels)`` (the environment along the ray, scaled by ``bg_scale``) or
            ``("constant",)`` (``bg_scale`` is the colour).
        seamless: seamless cube-map filtering.
        triangles: the scene has mesh triangles (``scene_funcs``): rows ``n_prims..`` of ``params``
            and the ``wp.Mesh`` ``mesh``; the same estimator samples them.

    Kernel arguments: ``cam`` (TruthCamera), ``kinds``, ``params``, ``prim_material``, ``n_prims``,
    ``mesh`` (the ray caster's primitive arrays, float64, and the triangles' BVH), ``tex``/``tex_levels``
    (every textured material's
    level 0, tiled, one level-table row per material), ``env``/``env_levels`` and ``irr``/``irr_levels``
    (level 0 of the environment and irradiance cube maps, 6 rows each), ``borders``, ``scales``,
    ``bg_scale``; ``pixels`` (padded-image pixel indices, in the order threads take them), ``vw`` (the
    padded width, W + 2), ``n_start`` (strata per axis to start with, a multiple of 4, per padded pixel),
    ``n_cap``, ``target``, ``seed``; outputs per padded pixel: ``box`` (mean), ``box_se`` (its
    standard error, display range), ``strata`` (n of the kept round), ``traced`` (sub-samples traced,
    added to), ``converged`` (1 when the target was reached), and nine Gaussian partial sums per
    padded pixel (slot (oy + 1) * 3 + ox + 1 for the pixel at offset (ox, oy)): ``g_wf`` (sum w f),
    ``g_w``, ``g_wc`` (sum w c, clamped), ``g_a2``, ``g_ab``, ``g_b2`` (the paired variance terms); and
    the tile's start index.
    """
    radiance = _radiance_func(materials, background, seamless, triangles)

    @wp.kernel(enable_backward=False, module="unique")
    def truth_box(
        cam: TruthCamera, kinds: wp.array(dtype=wp.int32), params: wp.array2d(dtype=F),
        prim_material: wp.array(dtype=wp.int32), n_prims: int, mesh: wp.uint64,
        tex: wp.array(dtype=vec4), tex_levels: wp.array(dtype=wp.vec3i), env: wp.array(dtype=vec4),
        env_levels: wp.array(dtype=wp.vec3i), irr: wp.array(dtype=vec4), irr_levels: wp.array(dtype=wp.vec3i),
        borders: wp.array(dtype=vec4), scales: wp.array(dtype=vec3), bg_scale: vec3,
        pixels: wp.array(dtype=int), vw: int, n_start: wp.array(dtype=int), n_cap: int, target: F, seed: int,
        box: wp.array(dtype=vec3), box_se: wp.array(dtype=F), strata: wp.array(dtype=int),
        traced: wp.array(dtype=int), converged: wp.array(dtype=int),
        g_wf: wp.array(dtype=vec3), g_w: wp.array(dtype=F), g_wc: wp.array(dtype=vec3), g_a2: wp.array(dtype=vec3),
        g_ab: wp.array(dtype=vec3), g_b2: wp.array(dtype=F), start: int,
    ):
        v = pixels[wp.tid() + start]
        x0 = F(v % vw - 1)
        y0 = F(v / vw - 1)
        state = wp.rand_init(seed, v)
        zero3 = vec3(F(0.0), F(0.0), F(0.0))
        n = wp.min(n_start[v], n_cap)
        count = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        mean = zero3
        se = F(0.0)
        done = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        for _round in range(MAX_ROUNDS):
            for s in range(9):
                g_wf[9 * v + s] = zero3
                g_w[9 * v + s] = F(0.0)
                g_wc[9 * v + s] = zero3
                g_a2[9 * v + s] = zero3
                g_ab[9 * v + s] = zero3
                g_b2[9 * v + s] = F(0.0)
            step = F(1.0) / F(n)
            total = zero3
            var = zero3
            for j in range(n):
                oy_lo = wp.where(2 * j < n, 0, 1)
                for kx in range(n / 2):
                    ox_lo = wp.where(4 * kx < n, 0, 1)
                    xa = (F(2 * kx) + F(wp.randf(state))) * step
                    ya = (F(j) + F(wp.randf(state))) * step
                    xb = (F(2 * kx + 1) + F(wp.randf(state))) * step
                    yb = (F(j) + F(wp.randf(state))) * step
                    fa = radiance(cam, kinds, params, prim_material, n_prims, mesh, tex, tex_levels, env, env_levels,
                                  irr, irr_levels, borders, scales, bg_scale, x0 + xa, y0 + ya)  # fmt: skip
                    fb = radiance(cam, kinds, params, prim_material, n_prims, mesh, tex, tex_levels, env, env_levels,
                                  irr, irr_levels, borders, scales, bg_scale, x0 + xb, y0 + yb)  # fmt: skip
                    ca = clamp01(fa)
                    cb = clamp01(fb)
                    total += fa + fb
                    d = ca - cb
                    var += wp.cw_mul(d, d)
                    # n is a multiple of 4, so a pair of strata lies on one side of the square's middle
                    # in x and in y: only the 2 x 2 pixels on that side can have it in their support.
                    for oy in range(oy_lo, oy_lo + 2):
                        va = ya - F(oy) + F(0.5)  # offsets from the centre of the pixel at (ox - 1, oy - 1)
                        vb = yb - F(oy) + F(0.5)
                        for ox in range(ox_lo, ox_lo + 2):
                            wa = gaussian_weight(xa - F(ox) + F(0.5), va)
                            wb = gaussian_weight(xb - F(ox) + F(0.5), vb)
                            if wa > F(0.0) or wb > F(0.0):
                                slot = 9 * v + 3 * oy + ox
                                pa = wa * ca - wb * cb
                                pb = wa - wb
                                g_wf[slot] = g_wf[slot] + wa * fa + wb * fb
                                g_w[slot] = g_w[slot] + wa + wb
                                g_wc[slot] = g_wc[slot] + wa * ca + wb * cb
                                g_a2[slot] = g_a2[slot] + wp.cw_mul(pa, pa)
                                g_ab[slot] = g_ab[slot] + pb * pa
                                g_b2[slot] = g_b2[slot] + pb * pb
            count += n * n
            nn = F(n) * F(n)
            mean = total / nn
            se = wp.sqrt(max3(var)) / nn
            if se <= target:
                done = 1
                break
            if n >= n_cap:
                break
            # Jump to the n the error predicts (se ~ n^-3/2 for an edge under jittered strata, the
            # slowest case; smooth content converges faster), at least doubling: fewer rounds thrown away.
            grow = F(1.1) * wp.pow(se / target, F(2.0 / 3.0))
            n_next = 4 * int(wp.ceil(F(n) * wp.min(grow, F(64.0)) * F(0.25)))
            n = wp.min(wp.max(2 * n, n_next), n_cap)
        box[v] = mean
        box_se[v] = se
        strata[v] = n
        traced[v] = traced[v] + count
        converged[v] = done

    return truth_box


@kernel_factory
def truth_gauss_kernel() -> Any:
    """The Gaussian truth of each image pixel from its neighbours' partial sums (see the module doc).

    Kernel arguments: ``vw`` (padded width), ``width``, ``n_pixels`` (W * H), ``strata`` (per padded
    pixel), the six partial-sum arrays of ``truth_box_kernel``; outputs per image pixel ``gauss``
    (mean) and ``gauss_se`` (standard error, display range); and the tile's start index.
    """

    @wp.kernel(enable_backward=False, module="unique")
    def truth_gauss(
        vw: int, width: int, n_pixels: int, strata: wp.array(dtype=int),
        g_wf: wp.array(dtype=vec3), g_w: wp.array(dtype=F), g_wc: wp.array(dtype=vec3), g_a2: wp.array(dtype=vec3),
        g_ab: wp.array(dtype=vec3), g_b2: wp.array(dtype=F),
        gauss: wp.array(dtype=vec3), gauss_se: wp.array(dtype=F), start: int,
    ):
        p = wp.tid() + start
        if p >= n_pixels:
            return
        vx = p % width + 1
        vy = p / width + 1
        zero3 = vec3(F(0.0), F(0.0), F(0.0))
        wf = zero3
        w = F(0.0)
        wc = zero3
        a2 = zero3
        ab = zero3
        b2 = F(0.0)
        for oy in range(3):
            for ox in range(3):
                # the sampling pixel q sees this pixel at offset (ox - 1, oy - 1)
                q = (vy - (oy - 1)) * vw + (vx - (ox - 1))
                slot = 9 * q + 3 * oy + ox
                n = F(strata[q])
                area = F(1.0) / (n * n)
                wf += area * g_wf[slot]
                w += area * g_w[slot]
                wc += area * g_wc[slot]
                a2 += (area * area) * g_a2[slot]
                ab += (area * area) * g_ab[slot]
                b2 += (area * area) * g_b2[slot]
        gauss[p] = wf / w
        ic = wc / w
        var = a2 - F(2.0) * wp.cw_mul(ic, ab) + b2 * wp.cw_mul(ic, ic)
        gauss_se[p] = wp.sqrt(wp.max(max3(var), F(0.0))) / w

    return truth_gauss
