"""Plans of cube-map lookups (``sample_cube()``): GL's filters, anisotropic probes or EWA on the face.

λbase comes from the cube LOD pre-pass (under a profile, with its LOD knobs); a profile's other knobs
have no cube variant and keep GL's exact behaviour, with a RuntimeWarning, so that scenes with
mirrors still render under any profile.
"""

from __future__ import annotations

import warnings

import numpy as np

from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import parallel_launch
from sampling.kernels.types import EWA_STATS, FOOTPRINT_STATS, GL_STATS, Filter
from sampling.lookup.inputs import LookupInputs
from sampling.lookup.levels import clamped_bias, levels_for
from sampling.lookup.plan import Plan, sampler_params
from sampling.profiles import SPEC, Profile, effective_bias
from sampling.sampler import Sampler

# Knobs the cube lookup kernel has no variant for (its filtering is GL's; only λ is profiled).
CUBE_UNSUPPORTED = ("weight_bits", "mip_fraction_bits", "output_bits", "brilinear", "per_quad_lod")


def cube_lod_base(cube, inp: LookupInputs, prof: Profile = SPEC) -> np.ndarray:
    """λbase per direction from the direction derivatives, under ``prof``'s LOD knobs."""
    from sampling.kernels.cube_sample import cube_lod_kernel
    from sampling.kernels.lod import log2_table

    F = inp.precision.warp
    out = output_array((inp.n,), inp.precision.numpy)
    w_out = to_warp(out, F, inp.device)
    kernel = cube_lod_kernel(inp.precision, prof.rho, prof.log2, prof.cube_rho, prof.cube_face_ties)
    arrays = [inp.device_array(name) for name in ("coords", "dx", "dy")]
    table = to_warp(log2_table().astype(inp.precision.numpy), F, inp.device)
    parallel_launch(kernel, inp.n, [*arrays, cube.size, table, w_out], inp.device)
    return from_warp(w_out, out)


def _lod(cube, sampler: Sampler, inp: LookupInputs) -> tuple[np.ndarray, int, float]:
    """(λbase, stride, bias) of a GL-filter cube lookup."""
    prof = sampler.profile
    if not prof.is_spec:
        on = [k for k in CUBE_UNSUPPORTED if getattr(prof, k)]
        if on:
            warnings.warn(f"profile {prof.name!r}: cube-map lookups model the LOD knobs only; {', '.join(on)} "
                          "stay exact", RuntimeWarning, stacklevel=4)  # fmt: skip
        if sampler.max_anisotropy > 1.0 and inp.grads:
            warnings.warn(f"profile {prof.name!r}: anisotropic cube-map lookups take the exact path",
                          RuntimeWarning, stacklevel=4)
            prof = SPEC
    bias = clamped_bias(sampler) if prof.is_spec else effective_bias(prof, sampler.lod_bias, inp.grads)
    if inp.grads:
        return cube_lod_base(cube, inp, prof), 1, bias
    return inp.lod, inp.lod_stride, bias


def plan_cube(cube, sampler: Sampler, inp: LookupInputs, seamless: bool, stochastic=None) -> Plan:
    """The plan of one ``sample_cube()`` call (``stochastic``: a stochastic sampler's checked StochasticOptions)."""
    if stochastic is not None:
        from sampling.lookup.stochastic import plan_stochastic_cube

        return plan_stochastic_cube(cube, sampler, inp, seamless, stochastic, _lod)

    F = inp.precision.warp
    s, prec = sampler, inp.precision
    ewa = s.min_filter == Filter.EWA
    aniso = s.max_anisotropy > 1.0 and inp.grads and not ewa
    dirs = inp.device_array("coords")
    size = (float(cube.size), float(cube.size))
    if ewa or aniso:
        if not inp.grads:
            raise ValueError("ddir_dx: min_filter='ewa' needs the derivatives ddir_dx, ddir_dy")
        derivs = [inp.device_array("dx"), inp.device_array("dy")]
        params = sampler_params(inp, s, size, clamped_bias(s))
    if ewa:
        from sampling.kernels.cube_ewa import cube_ewa_kernel

        return Plan(cube_ewa_kernel(seamless, prec, inp.stats), EWA_STATS,
                    cube.num_levels,  # the texel bound may push any lookup to any coarser level
                    lambda tex: [tex, params, dirs, *derivs])  # fmt: skip
    if inp.grads and not aniso and s.profile.is_spec:
        return _grad(cube, s, inp, seamless, dirs)
    lam_base, stride, bias = _lod(cube, s, inp)
    lam_levels = lam_base
    if aniso and s.anisotropy.weighted:
        from sampling.kernels.weighted_probes import lod_bound

        lam_levels = lod_bound(lam_base)  # their λ' may exceed λ
    levels = levels_for(s, lam_levels, bias, cube.num_levels - 1, finite_only=True) if inp.n else 1
    if aniso:
        from sampling.kernels.cube_sample import cube_aniso_kernel

        kernel = cube_aniso_kernel(s.anisotropy, s.min_filter, s.mag_filter, seamless, prec, inp.stats)
        return Plan(kernel, FOOTPRINT_STATS, levels, lambda tex: [tex, params, dirs, *derivs])
    from sampling.kernels.cube_sample import cube_sample_kernel

    kernel = cube_sample_kernel(s.min_filter, s.mag_filter, seamless, prec, inp.stats, s.profile.cube_corner,
                                s.profile.cube_face_ties)  # fmt: skip
    lam = inp.device_array("lod") if lam_base is inp.lod else to_warp(lam_base, F, inp.device)
    params = sampler_params(inp, s, size, bias)
    # One probe per lookup, none for the zero vector (counted only when the stats are asked for).
    probes = np.any(inp.coords != 0, axis=-1).astype(np.int32) if inp.stats else None
    return Plan(kernel, GL_STATS, levels, lambda tex: [tex, params, dirs, lam, stride],
                probes=probes)  # fmt: skip


def _grad(cube, sampler: Sampler, inp: LookupInputs, seamless: bool, dirs) -> Plan:
    """TextureGrad with GL's filters in one pass (λ in the lookup kernel), from the levels built so far."""
    import warp as wp

    from sampling.kernels.cube_sample import cube_grad_kernel

    kernel = cube_grad_kernel(sampler.min_filter, sampler.mag_filter, seamless, inp.precision, inp.stats)
    size = (float(cube.size), float(cube.size))
    params = sampler_params(inp, sampler, size, clamped_bias(sampler), last_level=cube.num_levels - 1)
    derivs = [inp.device_array("dx"), inp.device_array("dy")]
    need = to_warp(np.zeros(1, np.int32), wp.int32, inp.device)
    # One level to start with: the storage already built (cached) for more is what the kernel gets.
    return Plan(kernel, FOOTPRINT_STATS, 1, lambda tex: [tex, params, dirs, *derivs, need], need=need)
