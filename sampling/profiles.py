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
CUBE_RHO_MODES = ("face", "max_component")
CUBE_CORNERS = ("mean", "across_s")
CUBE_FACE_TIES = ("zyx", "xyz")
COORD_MODES = ("exact", "float32")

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
            derivatives, for ``uv`` of shape (..., H, W, 2); a flat list of samples keeps λ per
            sample, with a RuntimeWarning (scenes: render with ``derivatives="coarse"``).
        bias_under_grad: False drops TEXTURE_LOD_BIAS for derivative lookups (softpipe's textureGrad).
        lod_bias_bits: the bias rounded to this many fractional bits, half away from zero, after
            clamping to ±16 (Mesa's util_quantize_lod_bias: 8); 0 keeps it exact.
        aniso: the anisotropic filter of mipmapped samplers with ``max_anisotropy`` > 1: ``"none"``
            (the profile refuses anisotropic lookups), ``"softpipe"`` (softpipe's EWA for
            ``*_mipmap_linear``: one level at (int)λ of the clamped minor axis, a 1024-entry
            exp(−2r²) table, NEAREST texels) or ``"llvmpipe"`` (gallivm's port of it, any mip
            filter; kernels/profile_ewa.py).
        cube_rho: cube-map ρ: ``"face"`` (GL: from ∂(s, t) on the face, then ``rho`` and ``log2``) or
            ``"max_component"`` (softpipe: the largest |component| of the direction derivatives
            times S/2, then ``log2``); kernels/profile_cube.py.
        cube_corner: the missing texel at a seamless cube corner: ``"mean"`` of the three that exist
            (GL) or ``"across_s"``, the texel across the s edge with t clamped (softpipe).
        cube_face_ties: which face a direction with two equal largest components takes: ``"zyx"``
            (z over y over x, Vulkan's rule and texsim's) or ``"xyz"`` (softpipe).
        coords: texel-coordinate arithmetic under ``repeat``: ``"exact"`` (s reduced to one period,
            s·size − 1/2 exact; spec, llvmpipe, hw8) or ``"float32"`` (s·size rounded to float32
            and 1/2 subtracted in float32, no reduction: softpipe's wrap_*_repeat, whose bilinear
            weights then move by up to half an ulp of s·size, ~5e-5 at |s| = 40 on a 37-wide level).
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
    cube_rho: str = "face"
    cube_corner: str = "mean"
    cube_face_ties: str = "zyx"
    coords: str = "exact"

    def __post_init__(self) -> None:
        for field, valid in (("rho", RHO_MODES), ("log2", LOG2_MODES),
                             ("mip_rounding", (*MIP_ROUNDINGS[:-1], "llvmpipe")), ("aniso", ANISO_MODES),
                             ("cube_rho", CUBE_RHO_MODES), ("cube_corner", CUBE_CORNERS),
                             ("cube_face_ties", CUBE_FACE_TIES), ("coords", COORD_MODES)):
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
                        bias_under_grad=False, lod_bias_bits=8, aniso="softpipe", cube_rho="max_component",
                        cube_corner="across_s", cube_face_ties="xyz", coords="float32"),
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
