"""Sampler state: the GL texture parameters that decide how a lookup filters.

Strings given by users are validated once, here, and turned into enums; kernels are specialised on
the enum values, never on strings.
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass

import numpy as np

from sampling.kernels.types import MAX_ANISOTROPY_PROBES, Anisotropy, Filter, Stochastic, Wrap
from sampling.profiles import Profile, resolve

__all__ = ["MAX_ANISOTROPY_PROBES", "MAX_EWA_TEXELS", "Anisotropy", "Filter", "Sampler", "Stochastic", "Wrap",
           "parse_enum"]  # fmt: skip

# The largest ewa_max_texels: texel counts are compared as float32 in the kernels, exact to 2^24
# (a 4096² level), and the bound is passed as an int32.
MAX_EWA_TEXELS = 1 << 24
# Filters on level 0 alone: the magnification filters (GL's two, and the cubic ones).
MAG_FILTERS = (Filter.NEAREST, Filter.LINEAR, Filter.CUBIC, Filter.BSPLINE)


def parse_enum(enum_type: type[enum.IntEnum], value: object, argument: str) -> enum.IntEnum:
    """Turn a string (case-insensitive) or enum member into ``enum_type``.

    Raises:
        ValueError: naming ``argument`` and listing the valid values.
    """
    if isinstance(value, enum_type):
        return value
    if isinstance(value, str):
        try:
            return enum_type[value.strip().upper()]
        except KeyError:
            pass
    valid = ", ".join(repr(m.name.lower()) for m in enum_type)
    raise ValueError(f"{argument}: unknown value {value!r}; valid values are {valid}")


@dataclass(frozen=True)
class Sampler:
    """GL sampler object state.

    Attributes:
        min_filter: filter when minifying (λ > 0): one of ``Filter``'s names, lower case (GL's six,
            ``"ewa"``, ``"sat"``, ``"cubic"`` / ``"bspline"`` on level 0 and ``"cubic_mipmap_linear"`` /
            ``"bspline_mipmap_linear"`` on two levels: 4x4 Catmull-Rom or cubic B-spline taps).
        mag_filter: filter when magnifying (λ <= 0): ``"nearest"``, ``"linear"``, ``"cubic"`` or ``"bspline"``.
        wrap_u: wrap mode along u (GL's S): one of ``Wrap``'s names, lower case.
        wrap_v: wrap mode along v (GL's T).
        border_color: RGBA colour of texels outside the image under ``clamp_to_border``.
        lod_bias: added to log2(ρ) (GL's TEXTURE_LOD_BIAS plus any shader bias).
        min_lod: lower clamp of λ (GL's TEXTURE_MIN_LOD).
        max_lod: upper clamp of λ (GL's TEXTURE_MAX_LOD).
        max_anisotropy: EXT_texture_filter_anisotropic's maximum degree; 1 disables anisotropy.
            For ``min_filter="ewa"`` it clamps the ellipse's eccentricity. Anisotropic lookups take
            at most ``MAX_ANISOTROPY_PROBES`` (1024) probes whatever the degree.
        anisotropy: probe scheme when ``max_anisotropy`` > 1: ``"gl"``, ``"vulkan"`` or ``"ellipse"``
            (equal weights), ``"feline"`` or ``"ewa_probes"`` (Gaussian weights along the ellipse's
            major axis, at most ``max_anisotropy`` probes; docs/filters.md).
        ewa_max_texels: EWA's bound on texels visited per level; a lookup over it uses coarser levels.
            At most ``MAX_EWA_TEXELS`` (2^24).
        profile: the implementation profile (``sampling.profiles``): ``"spec"`` (default, exact),
            ``"llvmpipe"``, ``"softpipe"``, ``"hw8"``, or a ``sampling.Profile`` with its own knobs.
        stochastic: None (deterministic filtering) or a stochastic filter: ``"bilinear"``,
            ``"bspline"``, ``"gaussian"`` or ``"ewa"`` (docs/filters.md): each estimate reads one texel
            per level read, drawn with its weight in that filter; ``sample(..., seed=, spp=)`` averages
            ``spp`` estimates. The levels are ``min_filter``'s (``"ewa"``: EWA's, with
            ``max_anisotropy`` and ``ewa_max_texels`` as for ``min_filter="ewa"``). Under a profile
            the LOD knobs apply (not to ``"ewa"``, which needs ``profile="spec"``; docs/profiles.md).
        stochastic_lod: True (default): an estimate reads one of the two levels ``min_filter`` blends,
            the upper with probability frac(λ), so one texel in all; False: one texel of each level,
            weighted 1 − frac(λ) and frac(λ).
        stochastic_sigma: the Gaussian's σ in texels of the level read (``stochastic="gaussian"``).
    """

    min_filter: Filter | str = Filter.LINEAR_MIPMAP_LINEAR
    mag_filter: Filter | str = Filter.LINEAR
    wrap_u: Wrap | str = Wrap.REPEAT
    wrap_v: Wrap | str = Wrap.REPEAT
    border_color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    lod_bias: float = 0.0
    min_lod: float = -1000.0
    max_lod: float = 1000.0
    max_anisotropy: float = 1.0
    anisotropy: Anisotropy | str = Anisotropy.GL
    ewa_max_texels: int = 4096
    profile: Profile | str = "spec"
    stochastic: Stochastic | str | None = None
    stochastic_lod: bool = True
    stochastic_sigma: float = 0.5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "min_filter", parse_enum(Filter, self.min_filter, "min_filter"))
        mag = parse_enum(Filter, self.mag_filter, "mag_filter")
        if mag not in MAG_FILTERS:
            valid = ", ".join(repr(f.name.lower()) for f in MAG_FILTERS)
            raise ValueError(f"mag_filter: must be one of {valid}, got {mag.name.lower()!r}")
        set_(self, "mag_filter", mag)
        set_(self, "anisotropy", parse_enum(Anisotropy, self.anisotropy, "anisotropy"))
        ewa = self.ewa_max_texels
        integer = isinstance(ewa, (int, np.integer)) and not isinstance(ewa, (bool, np.bool_))
        if not integer or not 1 <= ewa <= MAX_EWA_TEXELS:
            raise ValueError(f"ewa_max_texels: expected an integer in [1, {MAX_EWA_TEXELS}], got {ewa!r}")
        set_(self, "ewa_max_texels", int(ewa))
        set_(self, "wrap_u", parse_enum(Wrap, self.wrap_u, "wrap_u"))
        set_(self, "wrap_v", parse_enum(Wrap, self.wrap_v, "wrap_v"))
        try:
            border = tuple(float(c) for c in self.border_color)
        except (TypeError, ValueError):  # not iterable, or items that are not numbers
            border = ()
        if len(border) != 4 or not all(math.isfinite(c) for c in border):
            raise ValueError(f"border_color: expected 4 finite floats (RGBA), got {self.border_color!r}")
        flt_max = float(np.finfo(np.float32).max)
        if any(abs(c) > flt_max for c in border):  # the kernels hold it as float32: inf there
            raise ValueError(f"border_color: expected 4 finite floats within the float32 range (±{flt_max:g}), "
                             f"got {self.border_color!r}")  # fmt: skip
        set_(self, "border_color", border)
        for name in ("lod_bias", "min_lod", "max_lod", "max_anisotropy"):
            value = getattr(self, name)
            # numbers.Real: NumPy scalars (np.float32(1.0), np.int64(2)) are numbers too; bools are not
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
                raise ValueError(f"{name}: expected a number, got {value!r}")
            try:
                as_float = float(value)
            except OverflowError:  # an int beyond the float range (10**400)
                bits = abs(int(value)).bit_length()  # str() of a 5000-digit int raises
                raise ValueError(f"{name}: expected a number within ±1.8e308, got an integer of {bits} bits") from None
            if math.isnan(as_float):
                raise ValueError(f"{name}: expected a number, got {value!r}")
            set_(self, name, as_float)
        if not math.isfinite(self.lod_bias):
            raise ValueError(f"lod_bias: must be finite, got {self.lod_bias}")
        if self.min_lod > self.max_lod:
            raise ValueError(f"min_lod ({self.min_lod}) must be <= max_lod ({self.max_lod})")
        if not (self.max_anisotropy >= 1.0 and math.isfinite(self.max_anisotropy)):
            raise ValueError(f"max_anisotropy: must be a finite number >= 1, got {self.max_anisotropy}")
        set_(self, "profile", resolve(self.profile))
        self._check_stochastic()

    def _check_stochastic(self) -> None:
        set_ = object.__setattr__
        if self.stochastic is not None:
            set_(self, "stochastic", Stochastic.parse(self.stochastic, "stochastic"))
            if self.stochastic == Stochastic.EWA and not self.profile.is_spec:
                raise ValueError(f"stochastic: 'ewa' takes EWA's own λ and has no profile knobs; it needs "
                                 f"profile='spec', got profile {self.profile.name!r}")  # fmt: skip
            if self.min_filter == Filter.SAT:
                raise ValueError("stochastic: min_filter='sat' has no stochastic variant")
            if self.stochastic != Stochastic.EWA:  # min_filter only picks the levels: say what would be ignored
                kind = self.stochastic.name.lower()
                if self.min_filter == Filter.EWA or self.min_filter.texel_filter_is_cubic:
                    raise ValueError(f"min_filter: stochastic={kind!r} draws its own texel filter and takes only the "
                                     f"levels of a GL min_filter (e.g. 'linear_mipmap_linear'), got "
                                     f"{self.min_filter.name.lower()!r}; stochastic='ewa' is EWA's")  # fmt: skip
                if self.max_anisotropy != 1.0:
                    raise ValueError(f"max_anisotropy: stochastic={kind!r} reads an isotropic footprint; only "
                                     f"stochastic='ewa' takes max_anisotropy, got {self.max_anisotropy:g}")  # fmt: skip
        if not isinstance(self.stochastic_lod, (bool, np.bool_)):
            raise ValueError(f"stochastic_lod: expected a bool, got {self.stochastic_lod!r}")
        set_(self, "stochastic_lod", bool(self.stochastic_lod))
        sigma = self.stochastic_sigma
        if isinstance(sigma, (bool, np.bool_)) or not isinstance(sigma, numbers.Real) or not 0.0 < sigma <= 1.0e3:
            raise ValueError(f"stochastic_sigma: expected a number in (0, 1000] (texels), got {sigma!r}")
        set_(self, "stochastic_sigma", float(sigma))

    @property
    def uses_mipmaps(self) -> bool:
        """True when minification reads mip levels below level 0."""
        return self.min_filter.uses_mipmaps

    @property
    def needs_lod(self) -> bool:
        """True when λ changes the result: mipmapping, or different min and mag filters."""
        return self.uses_mipmaps or self.min_filter != self.mag_filter
