"""Cube-map lookups: the cube LOD pre-pass and the GL and anisotropic lookup kernels.

Shared with the 2D lookup: ``texel_coord`` (GL texel coordinate and bilinear fraction, with its
float32 care), ``rho`` / ``lod_base`` / ``clamp_lod`` / ``nearest_level`` (λ and §8.14.3 level
selection). Cube-specific: face selection, ∂(s, t) from direction derivatives (kernels/cube.py), and
the texels' sites, fetch and probe (kernels/cube_fetch.py, seamless or clamped). The anisotropic
kernel (``cube_aniso_kernel``) places the 2D path's probe plan on the face.
"""

import functools
from types import SimpleNamespace
from typing import Any

import warp as wp

from sampling.kernels.aniso import make_probe_lod
from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.cube import cube_funcs
from sampling.kernels.cube_fetch import make_cube_probe
from sampling.kernels.lod import make_lod_funcs, make_profile_lod_funcs
from sampling.kernels.sample2d import make_needed_level
from sampling.kernels.texel import vector_types
from sampling.kernels.types import (
    FOOTPRINT_STATS,
    GL_STATS,
    Anisotropy,
    CubeFaceTies,
    CubeRho,
    Filter,
    Log2,
    Precision,
    Rho,
    kernel_factory,
)
from sampling.kernels.weighted_probes import make_probe_weight


@kernel_factory
def cube_lod_kernel(precision: str, rho: Rho = Rho.EXACT, log2: Log2 = Log2.EXACT, cube_rho: CubeRho = CubeRho.FACE,
                    face_ties: CubeFaceTies = CubeFaceTies.ZYX) -> Any:  # fmt: skip
    """λbase per direction from its derivatives (the cube LOD pre-pass), under the LOD knobs.

    ``cube_rho="face"``: GL's ρ from S·∂(s, t) on the selected face (``face_st_derivative``), then
    the ``rho`` and ``log2`` knobs as in 2D (llvmpipe does this per pixel, docs/profiles.md).
    ``"max_component"``: softpipe's compute_lambda_cube_explicit_gradients, ρ = the largest
    |component| of ∂direction/∂x and ∂direction/∂y times S/2, with no division by |ma| and no
    projection on the face; then the ``log2`` knob.

    Arguments: dirs, ddx, ddy (N vec3), size (level-0 face size S), table (the 257 scalars of
    ``lod.log2_table``, read by ``log2="table"`` only), out (N scalar), start.
    """
    if cube_rho not in tuple(CubeRho):
        raise ValueError(f"cube_rho: expected one of {tuple(CubeRho)}, got {cube_rho!r}")
    F = Precision(precision).warp
    fn = cube_funcs(F)
    lod = make_profile_lod_funcs(F, rho, log2)
    V2 = fn.vec2
    max_component = cube_rho == CubeRho.MAX_COMPONENT
    cube_face = fn.cube_face_xyz if face_ties == CubeFaceTies.XYZ else fn.cube_face

    @wp.kernel(enable_backward=False, module="unique")
    def cube_lod(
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

    return cube_lod


@kernel_factory
def cube_sample_kernel(
    min_filter: Filter, mag_filter: Filter, seamless: bool, precision: str, with_stats: bool, corner: str = "mean",
    face_ties: str = "zyx",
) -> Any:
    """The cube lookup kernel of one configuration.

    ``sample_cube(tex, params, dirs, lod_base, lod_stride, out, start)`` (records: kernels/args.py):
    dirs (N vec3), λbase per direction (``lod_stride`` 1) or one for all (0). Writes out.color, and
    out.lod, out.texels, out.levels with stats. The zero direction (and, for direct callers, one
    whose (s, t) is NaN) returns (0, 0, 0, 0) and reads nothing.
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, GL_STATS)
    fn = cube_funcs(F)
    lod = make_lod_funcs(F)
    V4 = vector_types(F)[1]
    probe = make_cube_probe(F, min_filter, mag_filter, seamless, corner)
    # "xyz" breaks face ties as softpipe does; "zyx" is texsim's (Vulkan's) rule.
    cube_face = fn.cube_face_xyz if face_ties == CubeFaceTies.XYZ else fn.cube_face

    @wp.kernel(enable_backward=False, module="unique")
    def sample_cube(
        tex: args.MipStorage,
        params: args.SamplerParams,
        dirs: wp.array(dtype=fn.vec3),
        lod_base: wp.array(dtype=F),
        lod_stride: int,
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        lp = params.lod
        lam = lod.clamp_lod(lod_base[tid * lod_stride], lp[0], lp[1], lp[2])
        d = dirs[tid]
        face = cube_face(d)
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        n = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        nl = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if face >= 0:
            s, t, ama = fn.face_st(face, d)
            # Non-finite directions are rejected at the boundary; here they read nothing either.
            if wp.isfinite(s) and wp.isfinite(t):
                c, n, nl = probe(tex.texels, tex.levels, tex.q, s, t, lam, face, 0)
        out.color[tid] = c
        write_stats(out, tid, lam, 1, n, nl, 0)

    return sample_cube


@kernel_factory
def cube_grad_kernel(min_filter: Filter, mag_filter: Filter, seamless: bool, precision: str, with_stats: bool) -> Any:
    """TextureGrad on a cube map in one pass: λ from each direction's derivatives, then GL's probe on its face.

    ``sample_cube_grad(tex, params, dirs, ddx, ddy, need, out, start)`` (records: kernels/args.py):
    dirs and their derivatives (N vec3) and ``need`` (one int32). λ is the cube LOD pre-pass's
    (``cube_lod_kernel`` with GL's knobs) plus the bias and clamps, bit for bit, without its launch,
    its λ array and a second pass over the directions: the face's (sc, tc, ma) are formed once for
    (s, t) and both derivatives. A direction whose λ reaches a level beyond the built ones raises
    ``need`` as ``sample_grad_kernel`` does (sampling/lookup/plan.py builds them and launches again).
    Writes out.color, and out.lod, out.probes (1, 0 for the zero direction), out.texels,
    out.levels with stats.
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, FOOTPRINT_STATS)
    fn = cube_funcs(F)
    lod = make_lod_funcs(F)
    V4 = vector_types(F)[1]
    probe = make_cube_probe(F, min_filter, mag_filter, seamless)
    needed_level = make_needed_level(F, min_filter)
    # One non-mipmap filter for both magnification and minification: λ changes nothing but the stats.
    lod_free = not min_filter.uses_mipmaps and min_filter == mag_filter and not with_stats

    @wp.kernel(enable_backward=False, module="unique")
    def sample_cube_grad(
        tex: args.MipStorage,
        params: args.SamplerParams,
        dirs: wp.array(dtype=fn.vec3),
        ddx: wp.array(dtype=fn.vec3),
        ddy: wp.array(dtype=fn.vec3),
        need: wp.array(dtype=wp.int32),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        d = dirs[tid]
        face = fn.cube_face(d)
        a = fn.face_axes(face, d)
        lam_base = F(-wp.inf)  # the zero direction's, as the pre-pass gives it
        if wp.static(not lod_free):
            if face >= 0:
                gx = fn.axes_st_derivative(a, fn.face_axes(face, ddx[tid]))
                gy = fn.axes_st_derivative(a, fn.face_axes(face, ddy[tid]))
                lam_base = lod.lod_base(lod.rho(gx, gy, params.size))
        lp = params.lod
        lam = lod.clamp_lod(lam_base, lp[0], lp[1], lp[2])
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        probes = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        n = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        nl = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if face >= 0:  # the zero direction reads no level, so it asks for none
            probes = 1
            level = needed_level(lam, params.last_level)
            if level > tex.q:
                wp.atomic_max(need, 0, level)
            s, t, ama = fn.axes_st(a)
            # Non-finite directions are rejected at the boundary; here they read nothing either.
            if wp.isfinite(s) and wp.isfinite(t):
                c, n, nl = probe(tex.texels, tex.levels, tex.q, s, t, lam, face, 0)
        out.color[tid] = c
        write_stats(out, tid, lam, probes, n, nl, 0)

    return sample_cube_grad


@functools.cache
def make_cube_aniso_plan(scheme: Anisotropy, precision: str) -> Any:
    """The anisotropic cube lookup's plan and probe placement, shared by the lookup and its trace.

    Returns a namespace of:
        plan(params, face, d, ddx, ddy) -> (s, t, lam, n, axis, g): (s, t) of direction ``d`` on
            ``face`` and kernels/aniso.py's ``make_probe_lod`` on its ∂(s, t): λ, the probe count
            N, the probe axis (in (s, t)) and the weighted schemes' Gaussian parameter g.
        probe_site(face, s, t, offset, axis) -> (face', s', t'): where the probe at ``offset``
            along the axis lands; one that leaves the face is turned back into a direction on the
            face's plane and re-projected onto the face it falls on.
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    fn = cube_funcs(F)
    V2 = fn.vec2
    probe_lod = make_probe_lod(scheme, precision)

    @wp.func
    def plan(params: args.SamplerParams, face: int, d: fn.vec3, ddx: fn.vec3, ddy: fn.vec3):
        s, t, ama = fn.face_st(face, d)
        gx = fn.face_st_derivative(face, d, ddx)
        gy = fn.face_st_derivative(face, d, ddy)
        lam, n, axis, g = probe_lod(params, gx, gy)
        return s, t, lam, n, axis, g

    @wp.func
    def probe_site(face: int, s: F, t: F, offset: F, axis: V2):
        ps = s + offset * axis[0]
        pt = t + offset * axis[1]
        pf = face
        if ps < F(0.0) or ps > F(1.0) or pt < F(0.0) or pt > F(1.0):
            ma = F(1.0) - F(2.0) * F(face % 2)  # the face's sign of ma: +1 on +X/+Y/+Z (even faces)
            v = fn.face_direction(face, F(2.0) * ps - F(1.0), F(2.0) * pt - F(1.0), ma)
            pf = fn.cube_face(v)
            ps, pt, pa = fn.face_st(pf, v)
        return pf, ps, pt

    return SimpleNamespace(plan=plan, probe_site=probe_site)


@kernel_factory
def cube_aniso_kernel(
    scheme: Anisotropy, min_filter: Filter, mag_filter: Filter, seamless: bool, precision: str, with_stats: bool
) -> Any:
    """Anisotropic cube lookups: the 2D path's probe plan (kernels/aniso.py) on the face's (s, t).

    ρ, N and λ' come from S·∂(s, t)/∂x, ∂y on the direction's face exactly as for a 2D texture of
    size S; probe i = 1..N sits at (s, t) + d·(i/(N+1) − ½). A probe that leaves the face is turned
    back into a direction on the face's plane and re-projected, so it filters the face it lands on
    (with seamless or clamped taps as configured); :func:`make_cube_aniso_plan`. N = 1 is the
    plain cube lookup, bit for bit.

    ``sample_cube_aniso(tex, params, dirs, ddx, ddy, out, start)`` (records: kernels/args.py): dirs
    and their derivatives (N vec3). Writes out.color, and out.lod, out.probes, out.texels,
    out.levels with stats.
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, FOOTPRINT_STATS)
    fn = cube_funcs(F)
    V4 = vector_types(F)[1]
    probe = make_cube_probe(F, min_filter, mag_filter, seamless)
    weighted = Anisotropy(scheme).weighted
    aniso = make_cube_aniso_plan(scheme, precision)
    probe_weight = make_probe_weight(F)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_cube_aniso(
        tex: args.MipStorage,
        params: args.SamplerParams,
        dirs: wp.array(dtype=fn.vec3),
        ddx: wp.array(dtype=fn.vec3),
        ddy: wp.array(dtype=fn.vec3),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        d = dirs[tid]
        face = fn.cube_face(d)
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        n = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        texels_read = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        levels_read = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        lam = params.lod[1]
        if face >= 0:
            s, t, lam, n, axis, g = aniso.plan(params, face, d, ddx[tid], ddy[tid])
            if wp.isfinite(s) and wp.isfinite(t):
                if n == 1:
                    c, texels_read, levels_read = probe(tex.texels, tex.levels, tex.q, s, t, lam, face, 0)
                else:
                    inv = F(1.0) / F(n + 1)
                    total = wp.vec4d()  # float64 sums, as the 2D kernel: N may reach the probe cap
                    weight_sum = wp.float64(0.0)
                    for i in range(1, n + 1):
                        offset = F(i) * inv - F(0.5)
                        w = wp.float64(1.0)  # equal weights: the sums below are exactly GL's mean
                        if wp.static(weighted):
                            offset, w = probe_weight(i - 1, n, g)
                        pf, ps, pt = aniso.probe_site(face, s, t, offset, axis)
                        ci, ni, li = probe(tex.texels, tex.levels, tex.q, ps, pt, lam, pf, 0)
                        total += w * wp.vec4d(ci)
                        weight_sum += w
                        texels_read += ni
                        levels_read = wp.max(levels_read, li)
                    c = V4(total / weight_sum)
        out.color[tid] = c
        write_stats(out, tid, lam, n, texels_read, levels_read, 0)

    return sample_cube_aniso
