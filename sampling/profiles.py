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

from sampling.kernels.types import (
    MAX_TEXTURE_LOD_BIAS,
    AnisoMode,
    Coords,
    CubeCorner,
    CubeFaceTies,
    CubeRho,
    Log2,
    MipRounding,
    Rho,
)

_USER_ROUNDINGS = tuple(m.value for m in MipRounding if m != MipRounding.EXPONENT)
_FLOAT32_MAX = float(np.finfo(np.float32).max)  # the largest brilinear factor a float32 kernel holds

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
            (the sampler's ``anisotropy`` scheme, each probe a GL lookup under the knobs above and
            the mean under ``output_bits``; ρ, log2 and the pre-pass do not apply: a scheme takes its
            λ from the footprint's axes), ``"softpipe"`` (softpipe's EWA for
            ``*_mipmap_linear``: one level at (int)λ of the clamped minor axis, a 1024-entry
            exp(−2r²) table, NEAREST texels) or ``"llvmpipe"`` (gallivm's port of it, any mip
            filter; kernels/profile_ewa.py).
        cube_rho: cube-map ρ: ``"face"`` (GL: from ∂(s, t) on the face, then ``rho`` and ``log2``) or
            ``"max_component"`` (softpipe: the largest |component| of the direction derivatives
            times S/2, then ``log2``); kernels/cube_sample.py (cube_lod_kernel).
        cube_corner: the missing texel at a seamless cube corner: ``"mean"`` of the three that exist
            (GL) or ``"across_s"``, the texel across the s edge with t clamped (softpipe).
        cube_face_ties: which face a direction with two equal largest components takes: ``"zyx"``
            (z over y over x, Vulkan's rule and texsim's) or ``"xyz"`` (softpipe).
        coords: texel-coordinate arithmetic under ``repeat``: ``"exact"`` (s reduced to one period,
            s·size − 1/2 exact; spec, hw8), ``"float32"`` (s·size rounded to float32 and 1/2
            subtracted in float32, no reduction: softpipe's wrap_*_repeat, whose bilinear weights
            then move by up to half an ulp of s·size, ~5e-5 at |s| = 40 on a 37-wide level) or
            ``"float32_pot"`` (llvmpipe: the same on power-of-two sizes, where the − 1/2 rounds
            when it crosses a power of two, 3e-5 at |s| = 8 on a 64-wide level; on other sizes the
            same on s − floor(s) rounded to float32).
    """

    name: str = dataclasses.field(default="custom", compare=False)
    rho: Rho | str = Rho.EXACT
    log2: Log2 | str = Log2.EXACT
    mip_rounding: MipRounding | str = MipRounding.SPEC
    weight_bits: int = 0
    mip_fraction_bits: int = 0
    output_bits: int = 0
    brilinear: float = 0.0
    per_quad_lod: bool = False
    bias_under_grad: bool = True
    lod_bias_bits: int = 0
    aniso: AnisoMode | str = AnisoMode.NONE
    cube_rho: CubeRho | str = CubeRho.FACE
    cube_corner: CubeCorner | str = CubeCorner.MEAN
    cube_face_ties: CubeFaceTies | str = CubeFaceTies.ZYX
    coords: Coords | str = Coords.EXACT

    def __post_init__(self) -> None:
        for field, knob in (("rho", Rho), ("log2", Log2), ("mip_rounding", MipRounding), ("aniso", AnisoMode),
                            ("cube_rho", CubeRho), ("cube_corner", CubeCorner), ("cube_face_ties", CubeFaceTies),
                            ("coords", Coords)):  # fmt: skip
            object.__setattr__(self, field, knob.parse(getattr(self, field), field))
        if self.mip_rounding == MipRounding.EXPONENT:  # a kernel variant that "llvmpipe" resolves to
            raise ValueError(f"mip_rounding: unknown value 'exponent'; valid values are {_USER_ROUNDINGS}")
        for field in ("weight_bits", "mip_fraction_bits", "output_bits", "lod_bias_bits"):
            value = getattr(self, field)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 16:
                raise ValueError(f"{field}: expected an integer in 0..16, got {value!r}")
        for field in ("per_quad_lod", "bias_under_grad"):  # "False" is true: only booleans say what they mean
            value = getattr(self, field)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{field}: expected True or False, got {value!r}")
            object.__setattr__(self, field, bool(value))
        b = self.brilinear
        # The kernels read the factor in the lookup's precision: past float32's largest value it would be inf.
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not (b == 0 or 1 <= b <= _FLOAT32_MAX):
            raise ValueError(f"brilinear: expected 0 (off) or a factor in [1, {_FLOAT32_MAX:.7g}], got {b!r}")
        object.__setattr__(self, "brilinear", float(b))

    @property
    def is_spec(self) -> bool:
        """True when every knob is off: lookups take GL's exact path."""
        return self == SPEC

    def replace(self, **knobs) -> Profile:
        """A copy with some knobs changed (named ``custom`` unless ``name`` is given)."""
        return dataclasses.replace(self, **{"name": "custom", **knobs})


SPEC = Profile(name="spec")
PROFILES: dict[str, Profile] = {
    "spec": SPEC,
    "llvmpipe": Profile(name="llvmpipe", log2="piecewise", mip_rounding="llvmpipe", lod_bias_bits=8,
                        aniso="llvmpipe", coords="float32_pot"),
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
    b = float(np.clip(lod_bias, -MAX_TEXTURE_LOD_BIAS, MAX_TEXTURE_LOD_BIAS))
    if prof.lod_bias_bits:
        scale = float(2**prof.lod_bias_bits)
        b = float(np.sign(b) * np.floor(abs(b) * scale + 0.5) / scale)
    return b


def kernel_mip_rounding(prof: Profile, bias: float, min_lod: float, max_lod: float) -> MipRounding:
    """The kernel variant of ``prof.mip_rounding`` for one sampler state."""
    if prof.mip_rounding != MipRounding.LLVMPIPE:
        return prof.mip_rounding
    if bias == 0.0 and min_lod <= 0.0 and max_lod >= _LLVMPIPE_MAX_LOD_APPLIED:
        return MipRounding.EXPONENT
    return MipRounding.EVEN
