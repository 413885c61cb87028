"""Plans of stochastic lookups (``Sampler(stochastic=...)``): one texel per level per estimate.

The kernels are kernels/stochastic.py's; this module checks ``seed``, ``spp`` and ``noise`` once,
builds the kernels' ``StochasticParams`` record, and decides the levels as the deterministic filter
would (``min_filter``'s rule from λbase; EWA: every level, as EWA's texel bound may push a lookup
anywhere).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from sampling._buffers import to_warp
from sampling.bluenoise import blue_noise_mask, check_mask
from sampling.kernels.types import EWA_STATS, Stochastic
from sampling.lookup.inputs import LookupInputs
from sampling.lookup.levels import clamped_bias, levels_for
from sampling.lookup.plan import Plan, per_quad_lod, sampler_params
from sampling.profiles import SPEC, Profile, effective_bias
from sampling.sampler import Sampler

# Profile knobs a stochastic 2D lookup leaves exact (its pick is one texel: no weights to round).
STOCHASTIC_EXACT = ("weight_bits", "mip_fraction_bits", "output_bits", "brilinear")
MAX_SPP = 4096  # estimates per sample
MAX_SEED = 2**31 - 1
MAX_PIXEL = 1 << 16  # a pixel's (x, y) keys its random numbers as y·2^16 + x


@dataclass(frozen=True)
class StochasticOptions:
    """The checked ``seed``, ``spp``, noise and pixels of a stochastic lookup.

    ``mask`` None: white noise; ``pixels`` None: keyed by the sample index (else (N, 2) int32 (x, y)).
    """

    seed: int
    spp: int
    mask: np.ndarray | None
    pixels: np.ndarray | None = None


def _integer(value: object, name: str, low: int, high: int) -> int:
    integer = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not integer or not low <= value <= high:
        raise ValueError(f"{name}: expected an integer in [{low}, {high}], got {value!r}")
    return int(value)


def _pixels(pixel: object, shape: tuple) -> np.ndarray:
    arr = np.asarray(pixel)
    if arr.dtype.kind not in "iu" or arr.shape != (*shape, 2):
        raise ValueError(f"pixel: expected integers of shape {(*shape, 2)} ((x, y) per sample), got "
                         f"{arr.dtype} {arr.shape}")  # fmt: skip
    if arr.size and (arr.min() < 0 or arr[..., 0].max() >= MAX_PIXEL or arr[..., 1].max() >= MAX_PIXEL):
        raise ValueError(f"pixel: (x, y) must lie in [0, {MAX_PIXEL})")
    return arr.reshape(-1, 2).astype(np.int32)


def stochastic_options(sampler: Sampler, seed: object, spp: object, noise: object, pixel: object = None,
                       shape: tuple = ()) -> StochasticOptions | None:  # fmt: skip
    """The checked options, or None for a deterministic sampler (which takes none of them).

    ``shape``: the samples' grid (the coordinates' shape without the last axis), for ``pixel``.

    Raises:
        ValueError: naming ``seed``, ``spp``, ``noise`` or ``pixel``.
    """
    if sampler.stochastic is None:
        for name, value, default in (("seed", seed, None), ("spp", spp, 1), ("noise", noise, "white"),
                                     ("pixel", pixel, None)):  # fmt: skip
            if not (value is default or (isinstance(value, str) and value == default)):
                raise ValueError(f"{name}: only stochastic samplers take it (Sampler(stochastic=...)), "
                                 f"got {value!r:.40}")  # fmt: skip
        return None
    seed = _integer(0 if seed is None else seed, "seed", 0, MAX_SEED)
    spp = _integer(spp, "spp", 1, MAX_SPP)

    if isinstance(noise, str) and noise in ("white", "blue"):
        mask = blue_noise_mask() if noise == "blue" else None
    else:
        mask = check_mask(noise, "noise")
    return StochasticOptions(seed, spp, mask, None if pixel is None else _pixels(pixel, shape))


def _params(inp: LookupInputs, sampler: Sampler, opts: StochasticOptions):
    """The kernels' ``StochasticParams`` record."""
    import warp as wp

    from sampling.kernels.noise import stochastic_params

    F = inp.precision.warp
    record = stochastic_params(F)()
    record.seed, record.spp, record.sigma = opts.seed, opts.spp, sampler.stochastic_sigma
    mask = np.zeros((1, 1)) if opts.mask is None else opts.mask
    record.mask = to_warp(mask.reshape(-1).astype(inp.precision.numpy), F, inp.device)
    record.mask_size = mask.shape[0]
    record.width = max(int(inp.shape[-1]) if inp.shape else 1, 1)
    pixels = np.zeros((1, 2), np.int32) if opts.pixels is None else opts.pixels
    record.pixels = to_warp(pixels, wp.vec2i, inp.device)
    record.by_pixel = int(opts.pixels is not None)
    return record


def _lod_knobs(prof: Profile, inp: LookupInputs) -> tuple | None:
    """A profile's LOD pre-pass knobs for a stochastic 2D lookup (None: GL's λ), warning of those that stay exact."""
    if prof.is_spec:
        return None
    exact = [k for k in STOCHASTIC_EXACT if getattr(prof, k)]
    exact += [k for k in ("mip_rounding", "coords") if getattr(prof, k) != getattr(SPEC, k)]
    if exact:
        warnings.warn(f"profile {prof.name!r}: stochastic lookups model the LOD knobs only; {', '.join(exact)} stay "
                      "exact", RuntimeWarning, stacklevel=5)  # fmt: skip
    return prof.rho, prof.log2, per_quad_lod(prof, inp, stacklevel=6), False


def _plan(kernel, inp: LookupInputs, params, sp, levels: int, lam_base: np.ndarray, stride: int, ewa: bool) -> Plan:
    """The plan of ``kernel(tex, params, sp, coords, lod_base, lod_stride, dx, dy, out, start)``.

    ``ewa``: the derivatives are the kernel's (else it reads none: one-element placeholders).
    """
    import warp as wp

    V = wp.types.vector(inp.coords.shape[-1], inp.precision.warp)
    coords = inp.device_array("coords")
    lam = inp.device_array("lod") if lam_base is inp.lod else to_warp(lam_base, inp.precision.warp, inp.device)
    if ewa:
        dx, dy = inp.device_array("dx"), inp.device_array("dy")
    else:
        dx = dy = to_warp(np.zeros((1, inp.coords.shape[-1]), inp.precision.numpy), V, inp.device)
    return Plan(kernel, EWA_STATS, levels, lambda tex: [tex, params, sp, coords, lam, stride, dx, dy])


def plan_stochastic_2d(texture, sampler: Sampler, inp: LookupInputs, opts: StochasticOptions, lam_base_of) -> Plan:
    """The plan of a stochastic ``sample()``; ``lam_base_of(texture, inp)`` is the LOD pre-pass."""
    from sampling.kernels.stochastic import stochastic_kernel

    s = sampler
    chain = texture.mipmaps()
    prof = s.profile
    bias = clamped_bias(s) if prof.is_spec else effective_bias(prof, s.lod_bias, inp.grads)
    params = sampler_params(inp, s, (float(texture.width), float(texture.height)), bias)
    sp = _params(inp, s, opts)
    kernel = stochastic_kernel(s.stochastic, s.min_filter, s.wrap_u, s.wrap_v, inp.precision, inp.stats,
                               s.stochastic_lod, opts.mask is not None)  # fmt: skip
    if s.stochastic == Stochastic.EWA:
        if not inp.grads:
            raise ValueError("duv_dx: stochastic='ewa' needs the derivatives")
        return _plan(kernel, inp, params, sp, chain.num_levels, np.zeros(1, inp.precision.numpy), 0, True)
    if inp.grads:
        lam_base, stride = lam_base_of(texture, inp, _lod_knobs(prof, inp))[0], 1
    else:
        lam_base, stride = inp.lod, inp.lod_stride
    levels = levels_for(s, lam_base, bias, chain.num_levels - 1)
    return _plan(kernel, inp, params, sp, levels, lam_base, stride, False)


def plan_stochastic_cube(cube, sampler: Sampler, inp: LookupInputs, seamless: bool, opts: StochasticOptions,
                         lod_of) -> Plan:  # fmt: skip
    """The plan of a stochastic ``sample_cube()``; ``lod_of(cube, sampler, inp)`` is the cube LOD pre-pass."""
    from sampling.kernels.stochastic import stochastic_cube_kernel

    s = sampler
    size = (float(cube.size), float(cube.size))
    sp = _params(inp, s, opts)
    kernel = stochastic_cube_kernel(s.stochastic, s.min_filter, seamless, inp.precision, inp.stats, s.stochastic_lod,
                                    opts.mask is not None)  # fmt: skip
    if s.stochastic == Stochastic.EWA:
        if not inp.grads:
            raise ValueError("ddir_dx: stochastic='ewa' needs the derivatives ddir_dx, ddir_dy")
        params = sampler_params(inp, s, size, clamped_bias(s))
        return _plan(kernel, inp, params, sp, cube.num_levels, np.zeros(1, inp.precision.numpy), 0, True)
    lam_base, stride, bias = lod_of(cube, s, inp)
    levels = levels_for(s, lam_base, bias, cube.num_levels - 1, finite_only=True) if inp.n else 1
    return _plan(kernel, inp, sampler_params(inp, s, size, bias), sp, levels, lam_base, stride, False)

