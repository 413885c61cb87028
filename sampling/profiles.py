"""Implementation profiles: how real samplers approximate GL 4.6's texture lookups.

A :class:`Profile` is a set of knobs, each off (exact) in the ``spec`` profile; the named profiles
``llvmpipe`` and ``softpipe`` reproduce Mesa 22.3's two CPU drivers on float textures (checked
against them by tests/test_gl_crosscheck.py), ``hw8`` is a generic fixed-function texture unit.
docs/profiles.md says what each knob does and where in Mesa it comes from.

Use: ``Sampler(..., profile="llvmpipe")``, or ``Sampler(profile=profile("hw8", brilinear=2.0))`` to
change single knobs of a named profile, or ``Sampler(profile=Profile(rho="max_abs"))``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

RHO_MODES = ("exact", "max_abs", "sum")
LOG2_MODES = ("exact", "piecewise", "table")
# Kernel variants of the nearest-mip rule; a Profile also accepts "llvmpipe" (resolved per sampler).
MIP_ROUNDINGS = ("spec", "half_up", "even", "exponent")
ANISO_MODES = ("none", "softpipe", "llvmpipe")

# llvmpipe applies TEXTURE_MAX_LOD in the shader only below this (lp_sampler_static_sampler_state:
# max_lod < PIPE_MAX_TEXTURE_LEVELS - 1); its exponent shortcut for nearest mips needs no clamp at all.
_LLVMPIPE_MAX_LOD_APPLIED = 14.0


@dataclass(frozen=True)
class Profile:
    """The approximation knobs of one sampler implementation (defaults: GL 4.6 exact).

    Attributes:
        name: a label for reports (not part of equality).
        rho: ``"exact"``, ``"max_abs"`` (max(mu, mv), GL's lower bound; softpipe) or ``"sum"`` (mu + mv).
        log2: ``"exact"``, ``"piecewise"`` (llvmpipe's fast log2 of ρ², halved) or ``"table"``
            (softpipe: exponent + a 257-entry table of the mantissa's log2, 8 fractional bits).
        mip_rounding: NEAREST_MIPMAP level rule: ``"spec"`` ceil(λ + 1/2) − 1, ``"half_up"``
            floor(λ + 1/2) (softpipe), ``"even"`` round half to even, ``"llvmpipe"`` (ρ²'s exponent
            without bias and LOD clamps, else ``even``).
        weight_bits: bilinear weights rounded to this many fractional bits (0: exact).
        mip_fraction_bits: the mip blend fraction floored to this many fractional bits (0: exact).
        output_bits: result rounded to this many bits of unorm, as an RGBAn texture returns it (0: off).
        brilinear: 0 for trilinear; a factor > 1 blends two levels only where frac(λ) is within
            1/(2·factor) of 1/2 and reads one level elsewhere.
        per_quad_lod: λ of every aligned 2x2 quad of the sample grid from its first sample's
            derivatives (needs ``uv`` of shape (..., H, W, 2)).
        bias_under_grad: False drops TEXTURE_LOD_BIAS for derivative lookups (softpipe's textureGrad).
        lod_bias_bits: the bias rounded to this many fractional bits, half away from zero, after
            clamping to ±16 (Mesa's util_quantize_lod_bias: 8); 0 keeps it exact.
        aniso: the anisotropic filter of mipmapped samplers with ``max_anisotropy`` > 1: ``"none"``
            (the profile refuses anisotropic lookups), ``"softpipe"`` (softpipe's EWA for
            ``*_mipmap_linear``: one level at (int)λ of the clamped minor axis, a 1024-entry
            exp(−2r²) table, NEAREST texels) or ``"llvmpipe"`` (gallivm's port of it, any mip
            filter; kernels/profile_ewa.py).
    """

    name: str = dataclasses.field(default="custom", compare=False)
    rho: str = "exact"
    log2: str = "exact"
    mip_rounding: str = "spec"
    weight_bits: int = 0
    mip_fraction_bits: int = 0
    output_bits: int = 0
    brilinear: float = 0.0
    per_quad_lod: bool = False
    bias_under_grad: bool = True
    lod_bias_bits: int = 0
    aniso: str = "none"

    def __post_init__(self) -> None:
        for field, valid in (("rho", RHO_MODES), ("log2", LOG2_MODES),
                             ("mip_rounding", (*MIP_ROUNDINGS[:-1], "llvmpipe")), ("aniso", ANISO_MODES)):
            if getattr(self, field) not in valid:
                raise ValueError(f"{field}: unknown value {getattr(self, field)!r}; valid values are {valid}")
        for field in ("weight_bits", "mip_fraction_bits", "output_bits", "lod_bias_bits"):
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 16:
                raise ValueError(f"{field}: expected an integer in 0..16, got {value!r}")
        b = self.brilinear
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not (b == 0 or 1 <= b < float("inf")):
            raise ValueError(f"brilinear: expected 0 (off) or a finite factor >= 1, got {b!r}")
        object.__setattr__(self, "brilinear", float(b))

    @property
    def is_spec(self) -> bool:
        """True when every knob is off: lookups take the foundation's exact path."""
        return self == SPEC

    def replace(self, **knobs) -> Profile:
        """A copy with some knobs changed (named ``custom`` unless ``name`` is given)."""
        return dataclasses.replace(self, **{"name": "custom", **knobs})


SPEC = Profile(name="spec")
PROFILES: dict[str, Profile] = {
    "spec": SPEC,
    "llvmpipe": Profile(name="llvmpipe", log2="piecewise", mip_rounding="llvmpipe", lod_bias_bits=8,
                        aniso="llvmpipe"),
    "softpipe": Profile(name="softpipe", rho="max_abs", log2="table", mip_rounding="half_up",
                        bias_under_grad=False, lod_bias_bits=8, aniso="softpipe"),
    "hw8": Profile(name="hw8", weight_bits=8, mip_fraction_bits=8, output_bits=8, per_quad_lod=True),
}


def profile(name: str, **knobs) -> Profile:
    """The named profile, with ``knobs`` changed.

    Raises:
        ValueError: an unknown name (listing the valid ones) or knob value.
    """
    if name not in PROFILES:
        raise ValueError(f"profile: unknown profile {name!r}; valid profiles are {tuple(PROFILES)}")
    base = PROFILES[name]
    return base.replace(**knobs) if knobs else base


def resolve(value: object) -> Profile:
    """A :class:`Profile` from a profile name or a Profile (what ``Sampler(profile=...)`` accepts)."""
    if isinstance(value, Profile):
        return value
    if isinstance(value, str):
        return profile(value.strip().lower())
    raise ValueError(f"profile: expected a profile name or a sampling.Profile, got {value!r}")


def effective_bias(prof: Profile, lod_bias: float, derivatives: bool) -> float:
    """The bias a lookup adds to λbase under ``prof`` (clamped to ±16 as GL requires)."""
    if derivatives and not prof.bias_under_grad:
        return 0.0
    b = float(np.clip(lod_bias, -16.0, 16.0))
    if prof.lod_bias_bits:
        scale = float(2**prof.lod_bias_bits)
        b = float(np.sign(b) * np.floor(abs(b) * scale + 0.5) / scale)
    return b


def kernel_mip_rounding(prof: Profile, bias: float, min_lod: float, max_lod: float) -> str:
    """The kernel variant of ``prof.mip_rounding`` for one sampler state."""
    if prof.mip_rounding != "llvmpipe":
        return prof.mip_rounding
    if bias == 0.0 and min_lod <= 0.0 and max_lod >= _LLVMPIPE_MAX_LOD_APPLIED:
        return "exponent"
    return "even"


def _levels_needed(sampler, lam_max: float, q: int) -> int:
    """Levels (from 0) a profiled lookup may read: one more than floor(λmax) + 1 covers every rounding."""
    if not sampler.min_filter.uses_mipmaps or not lam_max > 0.0:
        return 1
    return min(int(np.floor(min(lam_max, q))) + 1, q) + 1


def sample_profiled(texture, sampler, uv: np.ndarray, duv_dx, duv_dy, lod, stats: bool, precision: str,
                    device) -> np.ndarray | tuple:
    """``sampling.sample`` for a sampler whose profile is not ``spec`` (the other arguments checked there).

    Raises:
        ValueError: for the footprint filters (anisotropic probes, EWA, SAT), which no profile
            models yet, and as ``sampling.sample`` for bad arrays.
    """
    import warp as wp

    from sampling import _validate
    from sampling._buffers import from_warp, output_array, to_warp
    from sampling._launch import parallel_launch
    from sampling.filtering import uses_footprint_filter
    from sampling.kernels.profile_lod import log2_table, profile_lod_kernel
    from sampling.kernels.profile_sample2d import profile_sample_kernel
    from sampling.kernels.sample2d import scalar_type
    from sampling.sample import SampleStats

    prof: Profile = sampler.profile
    if uses_footprint_filter(sampler, duv_dx is not None):
        from sampling.sampler import Filter

        gl_mipmap = sampler.min_filter.uses_mipmaps and sampler.min_filter not in (Filter.EWA, Filter.SAT)
        if duv_dx is not None and gl_mipmap and (
            prof.aniso == "llvmpipe" or (prof.aniso == "softpipe" and sampler.min_filter.blends_levels)
        ):
            return _driver_ewa(texture, sampler, uv, duv_dx, duv_dy, stats, precision, device)
        raise ValueError(
            f"profile: {prof.name!r} models the six GL filters only; anisotropic, EWA and SAT lookups "
            "need profile='spec' (docs/profiles.md)"
        )
    dtype = np.float32 if precision == "float32" else np.float64
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=dtype)
    F = scalar_type(precision)
    V2, V4 = wp.types.vector(2, F), wp.types.vector(4, F)
    shape = uv.shape[:-1]
    n = uv.size // 2
    grads = duv_dx is not None
    bias = effective_bias(prof, sampler.lod_bias, grads)
    rounding = kernel_mip_rounding(prof, bias, sampler.min_lod, sampler.max_lod)
    exponent = rounding == "exponent" and grads
    if rounding == "exponent" and not grads:
        rounding = "even"  # explicit lod: llvmpipe's iround of λ

    level_in = output_array((n if exponent else 1,), np.int32)
    if grads:
        dx = _validate.coordinate_array(duv_dx, "duv_dx", last_dim=2, dtype=dtype)
        dy = _validate.coordinate_array(duv_dy, "duv_dy", last_dim=2, dtype=dtype)
        _validate.matching_shape(dx, "duv_dx", shape + (2,), "uv")
        _validate.matching_shape(dy, "duv_dy", shape + (2,), "uv")
        if prof.per_quad_lod and len(shape) < 2:
            raise ValueError("uv: per_quad_lod needs a grid of samples, uv of shape (..., H, W, 2)")
        image = wp.vec2i(shape[-1], shape[-2]) if len(shape) >= 2 else wp.vec2i(1, 1)
        lam_base = output_array((n,), dtype)
        w_lam, w_level = to_warp(lam_base, F, device), to_warp(level_in, wp.int32, device)
        kernel = profile_lod_kernel(precision, prof.rho, prof.log2, prof.per_quad_lod, exponent)
        parallel_launch(kernel, n, [
            to_warp(dx.reshape(n, 2), V2, device), to_warp(dy.reshape(n, 2), V2, device),
            V2(float(texture.width), float(texture.height)), to_warp(log2_table().astype(dtype), F, device),
            image, w_lam, w_level,
        ], device)  # fmt: skip
        from_warp(w_lam, lam_base)
        from_warp(w_level, level_in)
        stride = 1
    elif lod is None:
        lam_base, stride = np.zeros(1, dtype=dtype), 0
    else:
        lam = _validate.coordinate_array(lod, "lod", last_dim=None, dtype=dtype)
        if lam.ndim:
            _validate.matching_shape(lam, "lod", shape, "uv without its last axis")
        lam_base, stride = lam.reshape(-1), int(lam.ndim > 0)

    chain = texture.mipmaps()
    num_levels = 1
    if n and sampler.uses_mipmaps:
        lam_max = float(np.clip(dtype(np.max(lam_base)) + dtype(bias), sampler.min_lod, sampler.max_lod))
        num_levels = _levels_needed(sampler, lam_max, chain.num_levels - 1)
    storage = chain.storage(num_levels, precision, device)

    out = output_array((n, 4), dtype)
    st = [output_array((n if stats else 1,), t) for t in (dtype, np.int32, np.int32)]
    if n:
        kernel = profile_sample_kernel(
            sampler.min_filter, sampler.mag_filter, sampler.wrap_u, sampler.wrap_v, precision, stats,
            rounding, prof.weight_bits, prof.mip_fraction_bits, prof.brilinear > 0, prof.output_bits,
        )
        w_out = to_warp(out, V4, device)
        w_st = [to_warp(a, t, device) for a, t in zip(st, (F, wp.int32, wp.int32), strict=True)]
        inputs = [
            storage.texels, storage.levels, storage.num_levels - 1,
            to_warp(uv.reshape(n, 2), V2, device), to_warp(lam_base, F, device), stride,
            V4(bias, sampler.min_lod, sampler.max_lod, 0.0), V4(*sampler.border_color),
            w_out, *w_st, to_warp(level_in, wp.int32, device), F(max(prof.brilinear, 1.0)),
        ]  # fmt: skip
        parallel_launch(kernel, n, inputs, device)
        from_warp(w_out, out)
        for w, a in zip(w_st, st, strict=True):
            from_warp(w, a)
    colours = out[:, : texture.channels].reshape(shape + (texture.channels,))
    if not stats:
        return colours
    return colours, SampleStats(
        lod=st[0].reshape(shape).astype(np.float32), probes=np.ones(shape, dtype=np.int32),
        texels=st[1].reshape(shape), levels=st[2].reshape(shape),
    )  # fmt: skip


@dataclass(frozen=True)
class ProfileCost:
    """What one profile saves and costs on one workload (a row of the report's profile section).

    Attributes:
        profile: the profile's name.
        max_err_spec: max abs difference from the ``spec`` profile's result.
        mean_err_spec: mean abs difference from ``spec``.
        max_err_truth: max abs difference from the ground truth (NaN when none was given).
        mean_err_truth: mean abs difference from the ground truth (NaN when none was given).
        texels: texel reads per sample (mean); the taps a knob such as brilinear saves.
        levels: mip levels read per sample (mean).
        seconds: best wall time of the lookup over the repeats.
    """

    profile: str
    max_err_spec: float
    mean_err_spec: float
    max_err_truth: float
    mean_err_truth: float
    texels: float
    levels: float
    seconds: float


def compare_profiles(texture, sampler, uv, duv_dx=None, duv_dy=None, *, lod=None, profiles=tuple(PROFILES),
                     ground_truth: np.ndarray | None = None, repeats: int = 3) -> list[ProfileCost]:
    """Run one lookup under several profiles and measure each against ``spec`` and the ground truth.

    Args:
        texture: as for ``sampling.sample``.
        sampler: the sampler state; its own profile is replaced by each of ``profiles``.
        uv: as for ``sampling.sample``.
        duv_dx: as for ``sampling.sample``.
        duv_dy: as for ``sampling.sample``.
        lod: as for ``sampling.sample``.
        profiles: names or :class:`Profile` objects.
        ground_truth: optional reference colours of the result's shape (e.g. a supersampled render).
        repeats: timing repeats (the best is kept; the first call also compiles).

    Returns:
        One :class:`ProfileCost` per profile, in order.
    """
    import time

    from sampling.sample import sample

    def run(prof: Profile):
        s = dataclasses.replace(sampler, profile=prof)
        best = float("inf")
        for _ in range(max(1, repeats)):
            t0 = time.perf_counter()
            colours, st = sample(texture, s, uv, duv_dx, duv_dy, lod=lod, stats=True)
            best = min(best, time.perf_counter() - t0)
        return colours.astype(np.float64), st, best

    spec_colours = run(SPEC)[0]
    rows = []
    for p in profiles:
        prof = resolve(p)
        colours, st, seconds = run(prof)
        err = np.abs(colours - spec_colours)
        if ground_truth is None:
            truth_max = truth_mean = float("nan")
        else:
            e = np.abs(colours - np.asarray(ground_truth, dtype=np.float64))
            truth_max, truth_mean = float(e.max()), float(e.mean())
        rows.append(ProfileCost(prof.name, float(err.max()), float(err.mean()), truth_max, truth_mean,
                                float(st.texels.mean()), float(st.levels.mean()), seconds))
    return rows


def _driver_ewa(texture, sampler, uv, duv_dx, duv_dy, stats: bool, precision: str, device):
    """Anisotropic lookups under ``aniso="softpipe"`` or ``"llvmpipe"`` (float32, as the drivers)."""
    import warp as wp

    from sampling import _validate
    from sampling._buffers import from_warp, output_array, to_warp
    from sampling._launch import parallel_launch
    from sampling.kernels.profile_ewa import softpipe_ewa_kernel, weight_lut
    from sampling.kernels.profile_lod import log2_table
    from sampling.sample import SampleStats

    if precision != "float32":
        raise ValueError("precision: the drivers' EWA profiles reproduce their float32 arithmetic only")
    f = np.float32
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=f)
    dx = _validate.coordinate_array(duv_dx, "duv_dx", last_dim=2, dtype=f)
    dy = _validate.coordinate_array(duv_dy, "duv_dy", last_dim=2, dtype=f)
    _validate.matching_shape(dx, "duv_dx", uv.shape, "uv")
    _validate.matching_shape(dy, "duv_dy", uv.shape, "uv")
    shape, n = uv.shape[:-1], uv.size // 2
    chain = texture.mipmaps()
    storage = chain.storage(chain.num_levels, precision, device)
    out = output_array((n, 4), f)
    st = [output_array((n if stats else 1,), t) for t in (f, np.int32, np.int32)]
    if n:
        bias = effective_bias(sampler.profile, sampler.lod_bias, True)
        # Measured: llvmpipe 22.3 filters as if TEXTURE_MAX_ANISOTROPY were 16 (its maximum) whatever
        # the sampler says (2, 4 and 8 all match 16, none matches itself); docs/profiles.md.
        max_aniso = 16.0 if sampler.profile.aniso == "llvmpipe" else sampler.max_anisotropy
        params = wp.vec4f(bias, max(sampler.min_lod, 0.0), sampler.max_lod, max_aniso)
        w_out = to_warp(out, wp.vec4f, device)
        w_st = [to_warp(a, t, device) for a, t in zip(st, (wp.float32, wp.int32, wp.int32), strict=True)]
        kernel = softpipe_ewa_kernel(sampler.wrap_u, sampler.wrap_v, stats, sampler.profile.aniso)
        parallel_launch(kernel, n, [
            storage.texels, storage.levels, storage.num_levels - 1, wp.vec2i(texture.width, texture.height),
            *(to_warp(a.reshape(n, 2), wp.vec2f, device) for a in (uv, dx, dy)), params,
            wp.vec4f(*sampler.border_color), to_warp(log2_table(), wp.float32, device),
            to_warp(weight_lut(), wp.float32, device), w_out, *w_st,
        ], device)  # fmt: skip
        from_warp(w_out, out)
        for w, a in zip(w_st, st, strict=True):
            from_warp(w, a)
    colours = out[:, : texture.channels].reshape(shape + (texture.channels,))
    if not stats:
        return colours
    return colours, SampleStats(lod=st[0].reshape(shape), probes=np.ones(shape, dtype=np.int32),
                                texels=st[1].reshape(shape), levels=st[2].reshape(shape))
