"""Plans of 2D lookups: the one place that decides which kernel a ``sample()`` call runs.

In order: a profile's anisotropic lookups (the drivers' EWA), the footprint filters (anisotropic
probes, EWA, SAT), a profile's GL filters (its LOD pre-pass, then the lookup kernel with its knobs),
textureGrad (λ computed in the lookup kernel itself), and textureLod / plain lookups.
"""

from __future__ import annotations

import numpy as np

from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import parallel_launch
from sampling.kernels.types import (
    EWA_STATS,
    FOOTPRINT_STATS,
    GL_STATS,
    SPEC_KNOBS,
    AnisoMode,
    Anisotropy,
    Filter,
    FilterKnobs,
    Log2,
    MipRounding,
    Rho,
)
from sampling.lookup.inputs import LookupInputs
from sampling.lookup.levels import clamped_bias, levels_for
from sampling.lookup.plan import Plan, per_quad_lod, sampler_params
from sampling.profiles import effective_bias, kernel_mip_rounding
from sampling.sampler import Sampler
from sampling.texture import Texture

GL_LOD = (Rho.EXACT, Log2.EXACT, False, False)  # the LOD pre-pass knobs that are GL's λ


def uses_footprint_filter(sampler: Sampler, has_derivatives: bool) -> bool:
    """True when a lookup takes one of the footprint filters instead of GL's six."""
    if sampler.min_filter in (Filter.EWA, Filter.SAT):
        return True
    return sampler.max_anisotropy > 1.0 and has_derivatives


def _arrays(inp: LookupInputs, *arrays: np.ndarray) -> list:
    """(N, 2) arrays as Warp vec2 arrays of the lookup's precision; its own uv and derivatives as it keeps them."""
    import warp as wp

    own = {"coords": inp.coords, "dx": inp.dx, "dy": inp.dy}
    out = []
    for a in arrays:
        name = next((k for k, v in own.items() if v is a), None)
        out.append(inp.device_array(name) if name else to_warp(a, wp.types.vector(2, inp.precision.warp), inp.device))
    return out


def lod_base(texture: Texture, inp: LookupInputs, knobs=None) -> tuple[np.ndarray, np.ndarray | None]:
    """λbase per sample from the derivatives (the LOD pre-pass), and the exponent levels (or None).

    ``knobs``: (rho, log2, per_quad, exponent_levels) of a profile; None for GL's λ.
    """
    import warp as wp

    from sampling.kernels.lod import lod_kernel, log2_table

    F = inp.precision.warp
    n, device = inp.n, inp.device
    out = output_array((n,), inp.precision.numpy)
    w_out = to_warp(out, F, device)
    size = wp.types.vector(2, F)(float(texture.width), float(texture.height))
    if knobs is None or tuple(knobs) == GL_LOD:
        parallel_launch(lod_kernel(inp.precision), n, [*_arrays(inp, inp.dx, inp.dy), size, w_out], device)
        return from_warp(w_out, out), None
    rho, log2, per_quad, exponent = knobs
    level_in = output_array((n if exponent else 1,), np.int32)
    w_level = to_warp(level_in, wp.int32, device)
    image = wp.vec2i(inp.shape[-1], inp.shape[-2]) if len(inp.shape) >= 2 else wp.vec2i(1, 1)
    table = to_warp(log2_table().astype(inp.precision.numpy), F, device)
    parallel_launch(lod_kernel(inp.precision, rho, log2, per_quad, exponent), n,
                    [*_arrays(inp, inp.dx, inp.dy), size, table, image, w_out, w_level], device)  # fmt: skip
    return from_warp(w_out, out), from_warp(w_level, level_in) if exponent else None


def plan_2d(texture: Texture, sampler: Sampler, inp: LookupInputs, stochastic=None) -> Plan:
    """The plan of one ``sample()`` call (``stochastic``: the checked StochasticOptions of a stochastic sampler)."""
    if stochastic is not None:
        from sampling.lookup.stochastic import plan_stochastic_2d

        return plan_stochastic_2d(texture, sampler, inp, stochastic, lod_base)
    prof = sampler.profile
    if uses_footprint_filter(sampler, inp.grads):
        probes = sampler.min_filter not in (Filter.EWA, Filter.SAT) and prof.aniso == AnisoMode.NONE
        return _footprint(texture, sampler, inp) if prof.is_spec or probes else _driver_ewa(texture, sampler, inp)
    if not prof.is_spec:
        return _profiled(texture, sampler, inp)
    if inp.grads and (sampler.needs_lod or inp.stats):
        return _grad(texture, sampler, inp)
    # With derivatives but one filter whatever λ is, λbase stays 0 (the derivatives were checked).
    return _gl(texture, sampler, inp, inp.lod, inp.lod_stride, clamped_bias(sampler), SPEC_KNOBS)


def _size(texture: Texture) -> tuple[float, float]:
    return float(texture.width), float(texture.height)


def _gl(texture, sampler, inp, lam_base, stride, bias, knobs, levels=None, level_in=None) -> Plan:
    """TextureLod (or a pre-pass's λbase): GL's filters with ``knobs`` on the levels λbase reaches.

    ``level_in``: the pre-pass's exponent levels (``mip_rounding="exponent"`` only).
    """
    import warp as wp

    from sampling.kernels.sample2d import sample_kernel

    s = sampler
    if levels is None:
        levels = levels_for(s, lam_base, bias, texture.mipmaps().num_levels - 1)
    uv = _arrays(inp, inp.coords)[0]
    lam = inp.device_array("lod") if lam_base is inp.lod else to_warp(lam_base, inp.precision.warp, inp.device)
    level_in = to_warp(np.zeros(1, np.int32) if level_in is None else level_in, wp.int32, inp.device)
    params = sampler_params(inp, s, _size(texture), bias)
    kernel = sample_kernel(s.min_filter, s.mag_filter, s.wrap_u, s.wrap_v, inp.precision, inp.stats, knobs)
    return Plan(kernel, GL_STATS, levels, lambda tex: [tex, params, uv, lam, stride, level_in], probes=1)


def _grad(texture, sampler, inp) -> Plan:
    """TextureGrad in one pass, starting from the levels built so far."""
    import warp as wp

    from sampling.kernels.sample2d import sample_grad_kernel

    chain = texture.mipmaps()
    s = sampler
    kernel = sample_grad_kernel(s.min_filter, s.mag_filter, s.wrap_u, s.wrap_v, inp.precision, inp.stats)
    uv, dx, dy = _arrays(inp, inp.coords, inp.dx, inp.dy)
    params = sampler_params(inp, s, _size(texture), clamped_bias(s), last_level=chain.num_levels - 1)
    need = to_warp(np.zeros(1, np.int32), wp.int32, inp.device)
    return Plan(kernel, GL_STATS, chain.built if s.uses_mipmaps else 1,
                lambda tex: [tex, params, uv, dx, dy, need], need=need, probes=1)  # fmt: skip


def _knobs(prof, rounding: MipRounding) -> FilterKnobs:
    """The GL kernels' knobs of a profile (``rounding``: its mip rounding resolved for this sampler)."""
    return FilterKnobs(rounding, prof.weight_bits, prof.mip_fraction_bits, prof.brilinear, prof.output_bits,
                       prof.coords, lerp_blend=True)  # fmt: skip


def _quad_derivatives(inp: LookupInputs, grads: np.ndarray) -> np.ndarray:
    """Every sample of an aligned 2x2 quad of the (..., H, W) grid takes its first sample's derivatives."""
    h, w = inp.shape[-2:]
    grid = grads.reshape(*inp.shape, 2)[..., ::2, ::2, :]
    return np.repeat(np.repeat(grid, 2, axis=-3), 2, axis=-2)[..., :h, :w, :].reshape(-1, 2)


def _profiled(texture, sampler, inp) -> Plan:
    """A profile's GL filters: its LOD pre-pass, then the lookup kernel with its knobs."""
    prof = sampler.profile
    bias = effective_bias(prof, sampler.lod_bias, inp.grads)
    rounding = kernel_mip_rounding(prof, bias, sampler.min_lod, sampler.max_lod)
    exponent = rounding == MipRounding.EXPONENT and inp.grads
    if rounding == MipRounding.EXPONENT and not inp.grads:
        rounding = MipRounding.EVEN  # explicit lod: llvmpipe's iround of λ
    level_in = None
    if inp.grads:
        lam_base, level_in = lod_base(texture, inp, (prof.rho, prof.log2, per_quad_lod(prof, inp), exponent))
        stride = 1
    else:
        lam_base, stride = inp.lod, inp.lod_stride
    knobs = _knobs(prof, rounding)
    levels = levels_for(sampler, lam_base, bias, texture.mipmaps().num_levels - 1, exact=False)
    return _gl(texture, sampler, inp, lam_base, stride, bias, knobs, levels, level_in)


def _footprint(texture, sampler, inp) -> Plan:
    """Anisotropic probes, EWA and SAT (docs/filters.md)."""
    f = sampler.min_filter
    if not inp.grads:
        raise ValueError(f"duv_dx: min_filter={f.name.lower()!r} needs the derivatives")
    chain = texture.mipmaps()
    prof = sampler.profile
    bias = clamped_bias(sampler) if prof.is_spec else effective_bias(prof, sampler.lod_bias, True)
    dx, dy = inp.dx, inp.dy
    if per_quad_lod(prof, inp):
        dx, dy = _quad_derivatives(inp, dx), _quad_derivatives(inp, dy)
    samples = _arrays(inp, inp.coords, dx, dy)
    params = sampler_params(inp, sampler, _size(texture), bias)
    wu, wv, prec = sampler.wrap_u, sampler.wrap_v, inp.precision
    if f == Filter.SAT:
        from sampling.filtering import sat_table
        from sampling.kernels.sat import sat_kernel

        table = sat_table(texture, wu, wv, inp.device)
        return Plan(sat_kernel(wu, wv, prec, inp.stats), FOOTPRINT_STATS, 0,
                    lambda tex: [params, table, *samples])  # fmt: skip
    if f == Filter.EWA:
        from sampling.kernels.ewa import ewa_kernel

        return Plan(ewa_kernel(wu, wv, prec, inp.stats), EWA_STATS,
                    chain.num_levels,  # the texel bound may push any lookup to any coarser level
                    lambda tex: [tex, params, *samples])  # fmt: skip
    from sampling.kernels.aniso import aniso_kernel

    lam_base, _ = lod_base(texture, inp)  # λ' <= λ: the isotropic λ bounds the levels read
    if sampler.anisotropy.weighted:
        from sampling.kernels.weighted_probes import lod_bound

        lam_base = lod_bound(lam_base)  # their λ' may exceed λ
    knobs, exact = SPEC_KNOBS, True
    if not prof.is_spec:
        # The probes' λ is the scheme's own (no pre-pass): llvmpipe's exponent shortcut has no
        # exponent to read, so it rounds as llvmpipe does without it.
        rounding = kernel_mip_rounding(prof, bias, sampler.min_lod, sampler.max_lod)
        knobs = _knobs(prof, MipRounding.EVEN if rounding == MipRounding.EXPONENT else rounding)
        exact = knobs.mip_rounding == MipRounding.SPEC
    kernel = aniso_kernel(sampler.anisotropy, f, sampler.mag_filter, wu, wv, prec, inp.stats, knobs)
    levels = levels_for(sampler, lam_base, bias, chain.num_levels - 1, exact=exact)
    return Plan(kernel, FOOTPRINT_STATS, levels, lambda tex: [tex, params, *samples])


def _driver_ewa(texture, sampler, inp) -> Plan:
    """Anisotropic lookups under ``aniso="softpipe"`` or ``"llvmpipe"`` (float32, as the drivers)."""
    import warp as wp

    from sampling.kernels.lod import log2_table
    from sampling.kernels.profile_ewa import softpipe_ewa_kernel, weight_lut

    prof = sampler.profile
    gl_mipmap = sampler.min_filter.uses_mipmaps and sampler.min_filter not in (Filter.EWA, Filter.SAT)
    blends = sampler.min_filter.blends_levels
    drivers = prof.aniso == AnisoMode.LLVMPIPE or (prof.aniso == AnisoMode.SOFTPIPE and blends)
    if not (inp.grads and gl_mipmap and drivers):
        raise ValueError(f"profile: {prof.name!r} has no model of this lookup: texsim's EWA and SAT filters "
                         "(min_filter='ewa', 'sat') need profile='spec', and a driver's anisotropic filter "
                         "(aniso='softpipe') needs a *_mipmap_linear min_filter (docs/profiles.md)")  # fmt: skip
    if sampler.anisotropy != Anisotropy.GL:
        raise ValueError(f"anisotropy: profile {prof.name!r} filters anisotropic lookups with its driver's EWA "
                         f"(aniso={prof.aniso.value!r}); profile({prof.name!r}, aniso='none') runs "
                         f"{sampler.anisotropy.name.lower()!r} probes under its other knobs")  # fmt: skip
    if inp.precision != "float32":
        raise ValueError("precision: the drivers' EWA profiles reproduce their float32 arithmetic only")
    chain = texture.mipmaps()
    bias = effective_bias(prof, sampler.lod_bias, True)
    # Measured: llvmpipe 22.3 filters as if TEXTURE_MAX_ANISOTROPY were 16 (its maximum) whatever
    # the sampler says (2, 4 and 8 all match 16, none matches itself); docs/profiles.md.
    max_aniso = 16.0 if prof.aniso == AnisoMode.LLVMPIPE else sampler.max_anisotropy
    params = sampler_params(inp, sampler, _size(texture), bias, min_lod=max(sampler.min_lod, 0.0),
                            max_anisotropy=max_aniso)  # fmt: skip
    device = inp.device
    rest = [*_arrays(inp, inp.coords, inp.dx, inp.dy), to_warp(log2_table(), wp.float32, device),
            to_warp(weight_lut(), wp.float32, device)]  # fmt: skip
    kernel = softpipe_ewa_kernel(sampler.wrap_u, sampler.wrap_v, inp.stats, prof.aniso)
    return Plan(kernel, GL_STATS, chain.num_levels, lambda tex: [tex, params, *rest], probes=1)
