"""Anisotropic filtering: N probes of the sampler's GL filter along the footprint's long axis.

Schemes (``Anisotropy``), with Px = |dx|, Py = |dy| in level-0 texels, Pmax/Pmin their max/min:

- GL (ARB_texture_filter_anisotropic): N = min(ceil(Pmax / Pmin), floor(maxAniso)), λ' = log2(Pmax / N),
  probes along the longer derivative d.
- VULKAN: η = min(Pmax / Pmin, maxAniso) (real), λ' = log2(Pmax / η), N = ceil(η), along d.
- ELLIPSE: as GL with the exact ellipse axes (major, minor) for (Pmax, Pmin) and d = major * direction
  (ratios within 1e-5 in float32, 1e-12 in float64, above an integer round down, so circles give N = 1).

Pmin = 0 gives N = maxAniso (η = maxAniso), as Vulkan specifies. maxAniso is first clamped to
``MAX_ANISOTROPY_PROBES`` (GL lets an implementation clamp it to its own maximum), so N stays a
bounded int32 whatever the sampler asks; the probes are summed in float64, so a constant texture
stays constant to one rounding whatever N is. Probe i = 1..N is at
uv + d (i / (N + 1) − 1/2), each the foundation's GL filter at λ' (bias and clamps applied to λ' as
to λ, so each probe magnifies or minifies as GL 4.6 decides on λ'); the colour is their mean. When
the isotropic λ = log2(Pmax) + bias (clamped) magnifies, one probe at λ: no mip work; N = 1 is the
plain GL lookup at λ, bit for bit.
"""


import functools

import warp as wp

from sampling.kernels.footprint import footprint_funcs
from sampling.kernels.lod import make_lod_funcs
from sampling.kernels.sample2d import make_gl_filter, scalar_type
from sampling.kernels.texel import vector_types
from sampling.sampler import MAX_ANISOTROPY_PROBES, Anisotropy, Filter, Wrap


@functools.cache
def make_probe_plan(scheme: Anisotropy, precision: str):
    """``probe_plan(dx, dy, size, max_aniso) -> (N, ρ', d)`` of one scheme (shared with the cube kernel).

    dx, dy are derivatives in normalised units, ``size`` scales them to level-0 texels; d is the
    probe axis in the units of dx, dy and log2 ρ' is λ' before bias and clamps.
    """
    F = scalar_type(precision)
    RATIO_SLACK = 1e-5 if precision == "float32" else 1e-12
    V2, _ = vector_types(F)
    (ellipse_axes,) = footprint_funcs(F)
    probe_cap = F(MAX_ANISOTROPY_PROBES)

    @wp.func
    def probe_plan(dx: V2, dy: V2, size: V2, max_aniso_asked: F):
        """(N, ρ' whose log2 is λ', probe axis d in uv units)."""
        max_aniso = wp.min(max_aniso_asked, probe_cap)
        ax = wp.cw_mul(dx, size)
        ay = wp.cw_mul(dy, size)
        # Products and squares in float64, exactly as lod.rho forms them: float32 squares overflow
        # past ~1.8e19 texels (N = maxAniso and λ' = max_lod instead of log2(Pmax / N)) and underflow
        # below ~1e-19.
        ax0 = wp.float64(dx[0]) * wp.float64(size[0])
        ax1 = wp.float64(dx[1]) * wp.float64(size[1])
        ay0 = wp.float64(dy[0]) * wp.float64(size[0])
        ay1 = wp.float64(dy[1]) * wp.float64(size[1])
        lx = ax0 * ax0 + ax1 * ax1
        ly = ay0 * ay0 + ay1 * ay1
        pmax = F(wp.sqrt(wp.max(lx, ly)))
        pmin = F(wp.sqrt(wp.min(lx, ly)))
        d = dx
        if ly > lx:
            d = dy
        slack = F(0.0)
        if wp.static(scheme == Anisotropy.ELLIPSE):
            major, minor, cu, cv = ellipse_axes(ax[0], ax[1], ay[0], ay[1])
            pmax = major
            pmin = minor
            d = V2(cu * major / size[0], cv * major / size[1])
            slack = F(RATIO_SLACK)  # the eigen-decomposition rounds: a circle must not give N = 2
        if wp.static(scheme == Anisotropy.VULKAN):
            eta = max_aniso
            if pmin > F(0.0):
                eta = wp.min(pmax / pmin, max_aniso)
            eta = wp.max(eta, F(1.0))
            return int(wp.ceil(eta)), pmax / eta, d
        cap = wp.floor(max_aniso)
        n = cap
        if pmin > F(0.0):
            n = wp.min(wp.ceil(pmax / pmin - slack), cap)
        n = wp.max(n, F(1.0))
        return int(n), pmax / n, d

    return probe_plan


@functools.cache
def aniso_kernel(
    scheme: Anisotropy,
    min_filter: Filter,
    mag_filter: Filter,
    wrap_u: Wrap,
    wrap_v: Wrap,
    precision: str,
    with_stats: bool,
):
    """The anisotropic lookup kernel of one configuration.

    Arguments, in order: texels, levels, q (as for ``sample_kernel``), uv, dx, dy (N vec2, normalised
    units), size (vec2: W, H of level 0), params (vec4: clamped bias, min_lod, max_lod,
    max_anisotropy), border, out (N vec4), stats lam (N), probes, texels_read, levels_read (N int32;
    length 1 and unwritten without stats), start index.
    """
    F = scalar_type(precision)
    V2, V4 = vector_types(F)
    lod = make_lod_funcs(F)
    probe_plan = make_probe_plan(scheme, precision)
    gl_filter = make_gl_filter(F, min_filter, mag_filter, wrap_u, wrap_v)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_aniso(
        texels: wp.array(dtype=V4),
        levels: wp.array(dtype=wp.vec3i),
        q: int,
        uv: wp.array(dtype=V2),
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        size: V2,
        params: V4,
        border: V4,
        out: wp.array(dtype=V4),
        st_lod: wp.array(dtype=F),
        st_probes: wp.array(dtype=wp.int32),
        st_texels: wp.array(dtype=wp.int32),
        st_levels: wp.array(dtype=wp.int32),
        start: int,
    ):
        tid = wp.tid() + start
        p = uv[tid]
        dx = duv_dx[tid]
        dy = duv_dy[tid]
        lam = lod.clamp_lod(lod.lod_base(lod.rho(dx, dy, size)), params[0], params[1], params[2])
        n = int(1)  # noqa: UP018 - Warp: a mutable local, not a constant
        d = V2(F(0.0), F(0.0))
        if lam > F(0.0):
            n, rho_n, d = probe_plan(dx, dy, size, params[3])
            if n > 1:
                lam = lod.clamp_lod(lod.lod_base(rho_n), params[0], params[1], params[2])
        total = wp.vec4d()
        texels_read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        levels_read = int(0)  # noqa: UP018 - Warp: a mutable local, not a constant
        inv = F(1.0) / F(n + 1)
        for i in range(1, n + 1):
            offset = F(i) * inv - F(0.5)
            ci, ni, li = gl_filter(texels, levels, q, p[0] + offset * d[0], p[1] + offset * d[1], lam, border)
            total += wp.vec4d(ci)
            texels_read += ni
            levels_read = wp.max(levels_read, li)
        out[tid] = V4(total / wp.float64(n))
        if wp.static(with_stats):
            st_lod[tid] = lam
            st_probes[tid] = n
            st_texels[tid] = texels_read
            st_levels[tid] = levels_read

    return sample_aniso
