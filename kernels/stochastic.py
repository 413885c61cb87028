"""Stochastic texture filtering: each estimate reads one texel per level, drawn with its filter weight.

A deterministic filter is Σ_i w_i τ_i with w_i >= 0 and Σ w_i = 1; drawing one texel i with
probability w_i makes τ_i an unbiased one-texel estimate of it (Pharr et al., "Filtering After
Shading With Stochastic Texture Filtering", I3D 2024). The draws per level:

- bilinear: per axis the upper texel of GL's 2x2 with probability α = frac(u' − ½);
- B-spline: per axis one of the four texels by the cubic B-spline weights, inverting their CDF;
- Gaussian: the texel nearest (u' − ½, v' − ½) + σ·(Box–Muller pair), so its weight is the Gaussian's
  mass over the texel's cell (a Gaussian convolved with a box);
- EWA: a texel of EWA's ellipse at EWA's level (kernels/ewa.py) with probability w/Σw, by rejection:
  proposals uniform over the ellipse's bounding rectangle in its own frame, widened by half a texel
  diagonal so that every texel with a weight has its whole cell inside (each is proposed with the same
  probability), accepted with probability w / (1 − e^−α).

Levels: λ picks them as the sampler's min_filter does (EWA: as EWA does); two blended levels are each
read once with weights 1 − f and f, or, with ``stochastic_lod``, one of them with probability f.

Random numbers (kernels/noise.py): hashed from (seed, sample index or pixel, estimate k, dimension),
white or blue; either way each is uniform over seeds, so the estimator is unbiased.
"""

import functools
from types import SimpleNamespace

import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.cube import cube_funcs
from sampling.kernels.cube_ewa import make_cube_ewa_source
from sampling.kernels.ewa import make_ewa_box, make_ewa_filter, make_texture_source
from sampling.kernels.gl_filter import make_minify_levels
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.noise import estimate_key, make_sample_pixel, stochastic_params
from sampling.kernels.stochastic_draws import make_draws, make_pick
from sampling.kernels.texel import vector_types
from sampling.kernels.types import EWA_STATS, Filter, Precision, Stochastic, Wrap, kernel_factory


@functools.cache
def make_estimator(F: type, draws, fetch, Src: type):
    """``estimate(texels, levels, d, f, s, t, axes, src, sp, tid, max_texels) -> (colour, texels, levels)``.

    The mean of sp.spp one-texel estimates of level d blended with d + 1 by f (:func:`make_draws`).
    """
    V4 = vector_types(F)[1]
    SP = stochastic_params(F)
    sample_pixel = make_sample_pixel(F)

    @wp.func
    def estimate(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), d: int, f: F, s: F, t: F,
                 axes: V4, src: Src, sp: SP, tid: int, max_texels: int):  # fmt: skip
        px, py, index = sample_pixel(sp, tid)
        # float64 sums: up to 4096 float32 additions would drift by ~spp ulps.
        total = wp.vec4d()
        read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        upper = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        lower = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        for k in range(sp.spp):
            key = estimate_key(sp.seed, index, k)
            lv, lvl, i, j, lv2, lvl2, i2, j2 = draws(levels, d, f, s, t, axes, src, sp, key, px, py, k, max_texels)
            c = fetch(texels, levels, lv, lvl, i, j, src)
            read += 1
            if lv == d:
                lower = 1
            else:
                upper = 1
            if lv2 >= 0:
                c2 = fetch(texels, levels, lv2, lvl2, i2, j2, src)
                c = (F(1.0) - f) * c + f * c2
                upper = 1
                read += 1
            total += wp.vec4d(c)
        return V4(total / wp.float64(sp.spp)), read, lower + upper

    return estimate


@functools.cache
def make_level_pair(F: type, min_filter: Filter):
    """``level_pair(lam, q) -> (d, f)``: the levels ``min_filter`` reads at λ (GL's, level 0 when magnifying)."""
    minify_levels = make_minify_levels(F, min_filter)

    @wp.func
    def level_pair(lam: F, q: int):
        if lam <= F(0.0):
            return 0, F(0.0)
        d, d2, f = minify_levels(lam, q, 0)
        return d, f

    return level_pair


@functools.cache
def make_lookup(F: type, kind: Stochastic, min_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, level_entry, fetch,
                Src: type, stochastic_lod: bool, blue: bool):  # fmt: skip
    """The pieces both kernels compose, over a texel source (kernels/ewa.py's plug-in).

    ``choose(levels, q, s, t, ax, ay, lam_base, params, max_texels, src) -> (axes, d, f, lam, pushed)``:
    the levels (EWA's from the texel-space derivative vectors ax, ay; the others' from λbase),
    ``draws`` (:func:`make_draws`, what the texel traces record) and ``estimate`` (:func:`make_estimator`).
    """
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    is_ewa = kind == Stochastic.EWA
    ewa = make_ewa_filter(F, make_ewa_box(F, wrap_u, wrap_v), level_entry, fetch, Src)
    pick = make_pick(F, kind, wrap_u, wrap_v, level_entry, fetch, Src, blue)
    level_pair = make_level_pair(F, min_filter)

    @wp.func
    def choose(levels: wp.array(dtype=wp.vec3i), q: int, s: F, t: F, ax: V2, ay: V2, lam_base: F, params: V4,
               size: V2, max_texels: int, src: Src):  # fmt: skip
        if wp.static(is_ewa):
            a, b, d, f, first = ewa.ewa_levels(levels, q, s, t, ax, ay, size, params, max_texels, src)
            return V4(a[0], a[1], b[0], b[1]), d, f, F(d) + f, d - first
        lam = lod.clamp_lod(lam_base, params[0], params[1], params[2])
        d, f = level_pair(lam, q)
        return V4(), d, f, lam, 0

    draws = make_draws(F, pick, Src, stochastic_lod, blue)
    return SimpleNamespace(choose=choose, draws=draws, estimate=make_estimator(F, draws, fetch, Src))


@functools.cache
def make_stochastic_2d(kind: Stochastic, min_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str,
                       stochastic_lod: bool, blue: bool):  # fmt: skip
    """The 2D lookup's pieces over a texture's texel source, shared by the lookup and its texel trace.

    A namespace of ``look`` (:func:`make_lookup`), ``source`` (kernels/ewa.py's texture source) and
    ``locate(tex, params, uv, lod_base, lod_stride, duv_dx, duv_dy, tid) -> (s, t, axes, d, f, lam,
    pushed)``: sample tid's coordinates and levels (``look.choose`` on its λbase or, for EWA, its
    texel-space derivative vectors).
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    source = make_texture_source(F, wrap_u, wrap_v)
    is_ewa = kind == Stochastic.EWA
    look = make_lookup(F, kind, min_filter, wrap_u, wrap_v, source.level_entry, source.fetch, V4, stochastic_lod,
                       blue)  # fmt: skip

    @wp.func
    def locate(tex: args.MipStorage, params: args.SamplerParams, uv: wp.array(dtype=V2), lod_base: wp.array(dtype=F),
               lod_stride: int, duv_dx: wp.array(dtype=V2), duv_dy: wp.array(dtype=V2), tid: int):  # fmt: skip
        p = uv[tid]
        ax = V2()
        ay = V2()
        lam_base = F(0.0)
        if wp.static(is_ewa):
            ax = wp.cw_mul(duv_dx[tid], params.size)
            ay = wp.cw_mul(duv_dy[tid], params.size)
        else:
            lam_base = lod_base[tid * lod_stride]
        axes, d, f, lam, pushed = look.choose(tex.levels, tex.q, p[0], p[1], ax, ay, lam_base, params.lod, params.size,
                                              params.max_texels, params.border)  # fmt: skip
        return p[0], p[1], axes, d, f, lam, pushed

    return SimpleNamespace(look=look, source=source, locate=locate)


@kernel_factory
def stochastic_kernel(kind: Stochastic, min_filter: Filter, wrap_u: Wrap, wrap_v: Wrap, precision: str,
                      with_stats: bool, stochastic_lod: bool, blue: bool):  # fmt: skip
    """The 2D stochastic lookup kernel.

    ``sample_stochastic(tex, params, sp, uv, lod_base, lod_stride, duv_dx, duv_dy, out, start)``:
    λbase per sample (stride 1) or one for all (stride 0), as kernels/sample2d.py, for the kinds on
    ``min_filter``'s levels; ``"ewa"`` reads the derivatives instead (N vec2; else length 1) and takes
    EWA's axes, λ, pushes and levels (kernels/ewa.py). Writes out.color, and out.lod, out.probes (spp),
    out.texels (texels read), out.levels (levels read), out.coarser (EWA's pushes; else 0) with stats.
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    SP = stochastic_params(F)
    pieces = make_stochastic_2d(kind, min_filter, wrap_u, wrap_v, precision, stochastic_lod, blue)
    look = pieces.look
    write_stats = make_stats_writer(F, with_stats, EWA_STATS)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_stochastic(
        tex: args.MipStorage,
        params: args.SamplerParams,
        sp: SP,
        uv: wp.array(dtype=V2),
        lod_base: wp.array(dtype=F),
        lod_stride: int,
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        s, t, axes, d, f, lam, pushed = pieces.locate(tex, params, uv, lod_base, lod_stride, duv_dx, duv_dy, tid)
        c, n, nl = look.estimate(tex.texels, tex.levels, d, f, s, t, axes, params.border, sp, tid, params.max_texels)
        out.color[tid] = c
        write_stats(out, tid, lam, sp.spp, n, nl, pushed)

    return sample_stochastic


@functools.cache
def make_stochastic_cube(kind: Stochastic, min_filter: Filter, seamless: bool, precision: str, stochastic_lod: bool,
                         blue: bool):  # fmt: skip
    """The cube lookup's pieces over a face's texel source, shared by the lookup and its texel trace.

    A namespace of ``look``, ``source`` (kernels/cube_ewa.py's face source) and ``locate(tex, params,
    dirs, lod_base, lod_stride, ddx, ddy, tid) -> (face, s, t, axes, d, f, lam, pushed)``: the
    direction's face (−1: the zero or a non-finite direction, which reads nothing), (s, t) and levels.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    fn = cube_funcs(F)
    source = make_cube_ewa_source(F, seamless)
    clamp = Wrap.CLAMP_TO_EDGE  # only picks the coordinate reduction: a no-op on face coordinates in [0, 1]
    is_ewa = kind == Stochastic.EWA
    look = make_lookup(F, kind, min_filter, clamp, clamp, source.level_entry, source.fetch, int, stochastic_lod, blue)

    @wp.func
    def locate(tex: args.MipStorage, params: args.SamplerParams, dirs: wp.array(dtype=fn.vec3),
               lod_base: wp.array(dtype=F), lod_stride: int, ddx: wp.array(dtype=fn.vec3),
               ddy: wp.array(dtype=fn.vec3), tid: int):  # fmt: skip
        dv = dirs[tid]
        face = fn.cube_face(dv)
        s = F(0.0)
        t = F(0.0)
        axes = V4()
        d = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        f = F(0.0)
        lam = F(0.0)
        pushed = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if face >= 0:
            s0, t0, ama = fn.face_st(face, dv)
            if wp.isfinite(s0) and wp.isfinite(t0):
                s = s0
                t = t0
                ax = V2()
                ay = V2()
                lam_base = F(0.0)
                if wp.static(is_ewa):
                    ax, ay = fn.face_texel_axes(face, dv, ddx[tid], ddy[tid], params.size)
                else:
                    lam_base = lod_base[tid * lod_stride]
                axes, d, f, lam, pushed = look.choose(tex.levels, tex.q, s, t, ax, ay, lam_base, params.lod,
                                                      params.size, params.max_texels, face)  # fmt: skip
            else:
                face = -1
        return face, s, t, axes, d, f, lam, pushed

    return SimpleNamespace(look=look, source=source, locate=locate)


@kernel_factory
def stochastic_cube_kernel(kind: Stochastic, min_filter: Filter, seamless: bool, precision: str, with_stats: bool,
                           stochastic_lod: bool, blue: bool):  # fmt: skip
    """The cube-map stochastic kernel: the 2D draws on the direction's face, texels off it re-projected.

    ``sample_cube_stochastic(tex, params, sp, dirs, lod_base, lod_stride, ddx, ddy, out, start)``:
    λbase from the cube LOD pre-pass (non-EWA kinds); ddx, ddy (N vec3; EWA only, else length 1).
    A drawn texel off the face reads the texel its centre falls in on the neighbouring face
    (kernels/cube_ewa.py's source; seamless=False clamps to the face). The zero direction returns
    zeros and reads nothing.
    """
    F = Precision(precision).warp
    V4 = vector_types(F)[1]
    args = lookup_args(F)
    SP = stochastic_params(F)
    fn = cube_funcs(F)
    pieces = make_stochastic_cube(kind, min_filter, seamless, precision, stochastic_lod, blue)
    write_stats = make_stats_writer(F, with_stats, EWA_STATS)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_cube_stochastic(
        tex: args.MipStorage,
        params: args.SamplerParams,
        sp: SP,
        dirs: wp.array(dtype=fn.vec3),
        lod_base: wp.array(dtype=F),
        lod_stride: int,
        ddx: wp.array(dtype=fn.vec3),
        ddy: wp.array(dtype=fn.vec3),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        face, s, t, axes, d, f, lam, pushed = pieces.locate(tex, params, dirs, lod_base, lod_stride, ddx, ddy, tid)
        c = V4()
        probes = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        n = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        nl = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if face >= 0:
            c, n, nl = pieces.look.estimate(tex.texels, tex.levels, d, f, s, t, axes, face, sp, tid,
                                            params.max_texels)  # fmt: skip
            probes = sp.spp
        out.color[tid] = c
        write_stats(out, tid, lam, probes, n, nl, pushed)

    return sample_cube_stochastic
