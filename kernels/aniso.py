"""Anisotropic filtering: N probes of the sampler's GL filter along the footprint's long axis.

Schemes (``Anisotropy``), with Px = |dx|, Py = |dy| in level-0 texels, Pmax/Pmin their max/min:

- GL (ARB_texture_filter_anisotropic): N = min(ceil(Pmax / Pmin), floor(maxAniso)), λ' = log2(Pmax / N),
  probes along the longer derivative d.
- VULKAN: η = min(Pmax / Pmin, maxAniso) (real), λ' = log2(Pmax / η), N = ceil(η), along d.
- ELLIPSE: as GL with the exact ellipse axes (major, minor) for (Pmax, Pmin) and d = major * direction,
  decomposed in float64 in both precisions (ratios within 1e-12 above an integer round down, so circles
  give N = 1, and float32 and float64 lookups take the same N).

Pmin = 0 gives N = maxAniso (η = maxAniso), as Vulkan specifies. maxAniso is first clamped to
``MAX_ANISOTROPY_PROBES`` (GL lets an implementation clamp it to its own maximum), so N stays a
bounded int32 whatever the sampler asks; the probes are summed in float64, so a constant texture
stays constant to one rounding whatever N is. Probe i = 1..N is at
uv + d (i / (N + 1) − 1/2), each GL's filter (kernels/sample2d.py) at λ' (bias and clamps applied to λ' as
to λ, so each probe magnifies or minifies as GL 4.6 decides on λ'); the colour is their mean. When
the isotropic λ = log2(Pmax) + bias (clamped) magnifies, one probe at λ: no mip work; N = 1 is the
plain GL lookup at λ, bit for bit.
"""


import functools

import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.footprint import footprint_funcs
from sampling.kernels.gl_filter import make_gl_filter, make_output_func
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.texel import make_reduce_func, vector_types
from sampling.kernels.types import (
    FOOTPRINT_STATS,
    MAX_ANISOTROPY_PROBES,
    SAMPLES_PER_THREAD,
    SPEC_KNOBS,
    Anisotropy,
    Filter,
    FilterKnobs,
    Precision,
    Wrap,
    kernel_factory,
)
from sampling.kernels.weighted_probes import make_probe_weight, make_weighted_plan

RATIO_SLACK = 1e-12  # the ellipse scheme's float64 ratios within this above an integer round down


@functools.cache
def make_period_func(F: type, wrap: Wrap):
    """``period(s) -> s'``: s reduced to one period for REPEAT / MIRRORED_REPEAT, else s itself.

    The reduction (kernels/texel.py's, exact) moves s by whole periods, so every probe at s' + t·d
    addresses the texels it would at s + t·d; clamping modes keep s, whose offsets may still reach
    into the texture from outside.
    """
    if wrap in (Wrap.REPEAT, Wrap.MIRRORED_REPEAT):
        return make_reduce_func(F, wrap)

    @wp.func
    def same(s: F) -> F:
        return s

    return same


@functools.cache
def make_probe_plan(scheme: Anisotropy, precision: str):
    """``probe_plan(dx, dy, size, max_aniso) -> (N, ρ', d)`` of one scheme (shared with the cube kernel).

    dx, dy are derivatives in normalised units, ``size`` scales them to level-0 texels; d is the
    probe axis in the units of dx, dy and log2 ρ' is λ' before bias and clamps.
    """
    F = Precision(precision).warp
    V2, _ = vector_types(F)
    # N is decided in float64 in both precisions, from the exact products of the (float32)
    # derivatives and sizes (and the ellipse decomposed in float64): both precisions then see the
    # same axis ratio and take the same N. A float32 ratio (and the ellipse's float32
    # eigen-decomposition with its 1e-5 slack) disagreed with float64 just above integer ratios, by
    # up to 7.8e-3 in colour.
    ellipse_axes64 = footprint_funcs(wp.float64).ellipse_axes
    probe_cap = wp.float64(MAX_ANISOTROPY_PROBES)

    @wp.func
    def probe_plan(dx: V2, dy: V2, size: V2, max_aniso_asked: F):
        """(N, ρ' whose log2 is λ', probe axis d in uv units)."""
        max_aniso = wp.min(wp.float64(max_aniso_asked), probe_cap)
        # Products and squares in float64, exactly as lod.rho forms them: float32 squares overflow
        # past ~1.8e19 texels (N = maxAniso and λ' = max_lod instead of log2(Pmax / N)) and underflow
        # below ~1e-19.
        ax0 = wp.float64(dx[0]) * wp.float64(size[0])
        ax1 = wp.float64(dx[1]) * wp.float64(size[1])
        ay0 = wp.float64(dy[0]) * wp.float64(size[0])
        ay1 = wp.float64(dy[1]) * wp.float64(size[1])
        lx = ax0 * ax0 + ax1 * ax1
        ly = ay0 * ay0 + ay1 * ay1
        pmax = wp.sqrt(wp.max(lx, ly))
        pmin = wp.sqrt(wp.min(lx, ly))
        d = dx
        if ly > lx:
            d = dy
        slack = wp.float64(0.0)
        if wp.static(scheme == Anisotropy.ELLIPSE):
            major, minor, cu, cv = ellipse_axes64(ax0, ax1, ay0, ay1)
            pmax = major
            pmin = minor
            d = V2(F(cu * major / wp.float64(size[0])), F(cv * major / wp.float64(size[1])))
            slack = wp.float64(RATIO_SLACK)  # the eigen-decomposition rounds: a circle must not give N = 2
        one = wp.float64(1.0)
        if wp.static(scheme == Anisotropy.VULKAN):
            eta = max_aniso
            if pmin > wp.float64(0.0):
                eta = wp.min(pmax / pmin, max_aniso)
            eta = wp.max(eta, one)
            return int(wp.ceil(eta)), F(pmax / eta), d
        cap = wp.floor(max_aniso)
        n = cap
        if pmin > wp.float64(0.0):
            n = wp.min(wp.ceil(pmax / pmin - slack), cap)
        n = wp.max(n, one)
        return int(n), F(pmax / n), d

    return probe_plan


@functools.cache
def make_probe_lod(scheme: Anisotropy, precision: str):
    """``probe_lod(params, dx, dy) -> (λ, N, d, g)``: the probe count, axis and λ of the module docstring.

    dx, dy are derivatives in normalised units (the cube lookups pass the face's ∂(s, t)); the
    weighted schemes (Feline, EWA probes) place and weigh probe i with ``make_probe_weight(i − 1,
    N, g)`` (kernels/weighted_probes.py), g 0 for the others.
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    lod = make_lod_funcs(F)
    weighted = Anisotropy(scheme).weighted
    probe_plan = make_weighted_plan(scheme, precision) if weighted else make_probe_plan(scheme, precision)

    @wp.func
    def probe_lod(params: args.SamplerParams, dx: V2, dy: V2):
        lp = params.lod
        lam = lod.clamp_lod(lod.lod_base(lod.rho(dx, dy, params.size)), lp[0], lp[1], lp[2])
        n = int(1)  # noqa: UP018 - Warp: a mutable local, not a constant
        d = V2(F(0.0), F(0.0))
        g = wp.float64(0.0)
        if lam > F(0.0):
            if wp.static(weighted):
                n, rho_w, d, g = probe_plan(dx, dy, params.size, lp[3])
                lam = lod.clamp_lod(lod.lod_base(rho_w), lp[0], lp[1], lp[2])
            else:
                n, rho_n, d = probe_plan(dx, dy, params.size, lp[3])
                if n > 1:
                    lam = lod.clamp_lod(lod.lod_base(rho_n), lp[0], lp[1], lp[2])
        return lam, n, d, g

    return probe_lod


@functools.cache
def make_aniso_probes(scheme: Anisotropy, wrap_u: Wrap, wrap_v: Wrap, precision: str):
    """``aniso_probes(params, uv, dx, dy) -> (p, λ, N, d, g)``: where the N probes go and their λ.

    p is uv reduced to one period, λ, N, d, g are :func:`make_probe_lod`'s. The lookup kernel and
    its texel trace (kernels/trace.py) both place their probes from here.
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    probe_lod = make_probe_lod(scheme, precision)
    period_u = make_period_func(F, wrap_u)
    period_v = make_period_func(F, wrap_v)

    @wp.func
    def aniso_probes(params: args.SamplerParams, uv: V2, dx: V2, dy: V2):
        # One period first (exact): probes at uv + t·d were rounded at the magnitude of uv (1.9e-3
        # at |uv| = 1e3), while the lookup itself only needs uv's texel-space position.
        p = V2(period_u(uv[0]), period_v(uv[1]))
        lam, n, d, g = probe_lod(params, dx, dy)
        return p, lam, n, d, g

    return aniso_probes


@kernel_factory
def aniso_kernel(
    scheme: Anisotropy,
    min_filter: Filter,
    mag_filter: Filter,
    wrap_u: Wrap,
    wrap_v: Wrap,
    precision: str,
    with_stats: bool,
    knobs: FilterKnobs = SPEC_KNOBS,
):
    """The anisotropic lookup kernel of one configuration.

    ``sample_aniso(tex, params, uv, duv_dx, duv_dy, out, start)`` (records: kernels/args.py): uv
    and its derivatives (N vec2, normalised units). Writes out.color, and out.lod, out.probes,
    out.texels, out.levels with stats. Each thread filters ``SAMPLES_PER_THREAD`` consecutive
    samples (the kernel's ``samples_per_thread``; ``start`` counts such groups).

    ``knobs``: a profile's knobs of each probe's GL lookup (weights, mip rounding and blend) and
    of the result (``output_bits``); the probes' placement and λ are the scheme's, exact.
    """
    F = Precision(precision).warp
    V2, V4 = vector_types(F)
    args = lookup_args(F)
    aniso_probes = make_aniso_probes(scheme, wrap_u, wrap_v, precision)
    weighted = Anisotropy(scheme).weighted  # Feline, EWA probes: Gaussian weights (kernels/weighted_probes.py)
    probe_weight = make_probe_weight(F)
    gl_filter = make_gl_filter(F, min_filter, mag_filter, wrap_u, wrap_v, knobs)
    finish = make_output_func(F, knobs.output_bits)
    write_stats = make_stats_writer(F, with_stats, FOOTPRINT_STATS)

    K = SAMPLES_PER_THREAD
    LF = wp.types.vector(K, F)
    LV = wp.types.matrix(shape=(K, 2), dtype=F)  # row m: sample m's vec2
    LI = wp.types.vector(K, wp.int32)
    LD = wp.types.vector(K, wp.float64)

    @wp.func
    def filter_sample(tex: args.MipStorage, params: args.SamplerParams, out: args.LookupOutputs, tid: int, p: V2,
                      lam: F, n: int, d: V2, g: wp.float64):  # fmt: skip
        if wp.static(not weighted):
            if n == 1:
                # One probe (an isotropic footprint): the float64 mean of one colour is that colour,
                # so the sum is skipped; the probe sits at p + 0·d as in the loop (NaN for an infinite d).
                c1, n1, l1 = gl_filter(tex.texels, tex.levels, tex.q, p[0] + F(0.0) * d[0], p[1] + F(0.0) * d[1],
                                       lam, params.border, 0)  # fmt: skip
                out.color[tid] = finish(c1)
                write_stats(out, tid, lam, 1, n1, l1, 0)
                return
        total = wp.vec4d()
        weight_sum = wp.float64(0.0)
        texels_read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        levels_read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        inv = F(1.0) / F(n + 1)
        for i in range(1, n + 1):
            offset = F(i) * inv - F(0.5)
            w = wp.float64(1.0)  # equal weights: the sums below are exactly GL's mean
            if wp.static(weighted):
                offset, w = probe_weight(i - 1, n, g)
            ci, ni, li = gl_filter(tex.texels, tex.levels, tex.q, p[0] + offset * d[0], p[1] + offset * d[1], lam,
                                   params.border, 0)  # fmt: skip
            total += w * wp.vec4d(ci)
            weight_sum += w
            texels_read += ni
            levels_read = wp.max(levels_read, li)
        out.color[tid] = finish(V4(total / weight_sum))
        write_stats(out, tid, lam, n, texels_read, levels_read, 0)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_aniso(
        tex: args.MipStorage,
        params: args.SamplerParams,
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        out: args.LookupOutputs,
        start: int,
    ):
        # K samples per thread, their probe plans first: each plan is a long serial chain (float64
        # squares, square roots, a division, log2), and K of them side by side overlap in the core.
        base = (wp.tid() + start) * K
        count = uv.shape[0]
        if base + K <= count:
            ps = LV()
            lams = LF()
            ns = LI()
            ds = LV()
            gs = LD()
            for m in range(wp.static(K)):
                p, lam, n, d, g = aniso_probes(params, uv[base + m], duv_dx[base + m], duv_dy[base + m])
                ps[m] = p
                lams[m] = lam
                ns[m] = n
                ds[m] = d
                gs[m] = g
            for m in range(wp.static(K)):
                filter_sample(tex, params, out, base + m, ps[m], lams[m], ns[m], ds[m], gs[m])
        else:
            for tid in range(base, count):
                p, lam, n, d, g = aniso_probes(params, uv[tid], duv_dx[tid], duv_dy[tid])
                filter_sample(tex, params, out, tid, p, lam, n, d, g)

    sample_aniso.samples_per_thread = K
    sample_aniso.knobs = knobs  # what a texel trace of this lookup follows (kernels/trace.py)
    return sample_aniso
