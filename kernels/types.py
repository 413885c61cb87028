"""The enums every layer shares: filters, wrap modes, anisotropy schemes, profile knobs, precision.

This module is the only thing of the package the kernels import besides Warp and each other, and it
imports neither (``import sampling`` stays free of Warp): the Python side validates user strings
into these enums once, and kernel factories specialise on them.
"""

from __future__ import annotations

import enum
import functools
import threading
from dataclasses import dataclass

import numpy as np

_FACTORY_LOCK = threading.RLock()


def kernel_factory(fn):
    """``functools.cache`` for a kernel factory that also holds across threads: one build per arguments.

    Callers build kernels from worker threads (the report's memory-traffic tasks), and
    ``functools.cache`` alone lets two threads that ask for the same kernel at once both build it,
    each paying Warp's ~50 ms of Python to construct and hash a kernel. One re-entrant lock for
    every factory: a factory may call another, and no order between locks can deadlock.
    """
    cached = functools.cache(fn)

    @functools.wraps(fn)
    def factory(*args, **kwargs):
        with _FACTORY_LOCK:
            return cached(*args, **kwargs)

    factory.cache_info, factory.cache_clear = cached.cache_info, cached.cache_clear
    return factory

# The most probes one anisotropic lookup takes, whatever max_anisotropy asks (GL lets an
# implementation clamp the degree to its MAX_TEXTURE_MAX_ANISOTROPY; hardware stops at 16). 1024
# trilinear probes read at most 8192 texels, EWA's default bound twice over; the count must also
# stay an int32 (2^31 probes wrapped to −2^31).
MAX_ANISOTROPY_PROBES = 1024
# Samples one thread of a lookup kernel filters (its launch counts groups of this many:
# sampling/_launch.py). 4 and 8 measured the same; 4 keeps the unrolled kernels smaller.
SAMPLES_PER_THREAD = 4
# GL's MAX_TEXTURE_LOD_BIAS as Mesa reports it; the spec requires at least 2.
MAX_TEXTURE_LOD_BIAS = 16.0

# The per-sample stats a lookup kernel may write (kernels/args.py LookupOutputs), and the sets the
# kernel families write: GL's filters, the footprint filters (a probe count), EWA (its pushes too).
STAT_NAMES = ("lod", "probes", "texels", "levels", "coarser")
GL_STATS = ("lod", "texels", "levels")
FOOTPRINT_STATS = ("lod", "probes", "texels", "levels")
EWA_STATS = STAT_NAMES


class Filter(enum.IntEnum):
    """Minification / magnification filters (GL 4.6 §8.14, §8.15)."""

    NEAREST = 0
    LINEAR = 1
    NEAREST_MIPMAP_NEAREST = 2
    LINEAR_MIPMAP_NEAREST = 3
    NEAREST_MIPMAP_LINEAR = 4
    LINEAR_MIPMAP_LINEAR = 5
    EWA = 6  # elliptical weighted average (docs/filters.md); min_filter only
    SAT = 7  # summed-area table box filter over level 0; min_filter only
    CUBIC = 8  # Catmull-Rom 4x4 on level 0 (VK_EXT_filter_cubic)
    BSPLINE = 9  # uniform cubic B-spline 4x4 on level 0
    CUBIC_MIPMAP_LINEAR = 10  # Catmull-Rom on two mip levels blended by frac(λ); min_filter only
    BSPLINE_MIPMAP_LINEAR = 11  # B-spline on two mip levels blended by frac(λ); min_filter only

    @property
    def uses_mipmaps(self) -> bool:
        """True for the ``*_mipmap_*`` filters and EWA."""
        mip = Filter.NEAREST_MIPMAP_NEAREST <= self <= Filter.LINEAR_MIPMAP_LINEAR
        return mip or self in (Filter.EWA, Filter.CUBIC_MIPMAP_LINEAR, Filter.BSPLINE_MIPMAP_LINEAR)

    @property
    def texel_filter_is_cubic(self) -> bool:
        """True when the filter within one level is a 4x4 cubic (Catmull-Rom or B-spline)."""
        return Filter.CUBIC <= self <= Filter.BSPLINE_MIPMAP_LINEAR

    @property
    def is_bspline(self) -> bool:
        """True for the cubic B-spline filters (non-negative weights)."""
        return self in (Filter.BSPLINE, Filter.BSPLINE_MIPMAP_LINEAR)

    @property
    def texel_filter_is_linear(self) -> bool:
        """True when the filter within one level is bilinear (LINEAR, LINEAR_MIPMAP_*)."""
        return self in (Filter.LINEAR, Filter.LINEAR_MIPMAP_NEAREST, Filter.LINEAR_MIPMAP_LINEAR)

    @property
    def blends_levels(self) -> bool:
        """True for ``*_MIPMAP_LINEAR``: two levels blended by frac(λ)."""
        mip_linear = (Filter.NEAREST_MIPMAP_LINEAR, Filter.LINEAR_MIPMAP_LINEAR, Filter.CUBIC_MIPMAP_LINEAR,
                      Filter.BSPLINE_MIPMAP_LINEAR)  # fmt: skip
        return self in mip_linear


class Wrap(enum.IntEnum):
    """Texture wrap modes (GL 4.6 Table 8.20)."""

    REPEAT = 0
    CLAMP_TO_EDGE = 1
    MIRRORED_REPEAT = 2
    CLAMP_TO_BORDER = 3
    MIRROR_CLAMP_TO_EDGE = 4


class Anisotropy(enum.IntEnum):
    """Anisotropic probe placement (docs/filters.md).

    ARB/GL, Vulkan, or along the ellipse's major axis with equal weights; Feline and the EWA
    probes place Gaussian-weighted probes along the major axis (kernels/weighted_probes.py).
    """

    GL = 0
    VULKAN = 1
    ELLIPSE = 2
    FELINE = 3
    EWA_PROBES = 4

    @property
    def weighted(self) -> bool:
        """True for the schemes whose probes carry Gaussian weights (Feline, EWA probes)."""
        return self in (Anisotropy.FELINE, Anisotropy.EWA_PROBES)


class Knob(str, enum.Enum):
    """A string-valued enum: members equal (and hash as) their lower-case value, so ``Rho.EXACT == "exact"``.

    Code compares members with plain strings freely; kernel factories are called with members.
    """

    __hash__ = str.__hash__

    def __str__(self) -> str:
        return self.value

    @classmethod
    def parse(cls, value: object, argument: str) -> Knob:
        """The member whose value is ``value`` (a member or its string).

        Raises:
            ValueError: naming ``argument`` and listing the valid values.
        """
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"{argument}: unknown value {value!r}; valid values are "
                             f"{tuple(m.value for m in cls)}") from None  # fmt: skip


class Precision(Knob):
    """Kernel arithmetic: the one mapping from its name to the NumPy dtype and the Warp scalar."""

    FLOAT32 = "float32"
    FLOAT64 = "float64"

    @property
    def numpy(self) -> type:
        """np.float32 or np.float64."""
        return np.dtype(self.value).type

    @property
    def warp(self) -> type:
        """wp.float32 or wp.float64 (imports Warp)."""
        import warp as wp  # noqa: PLC0415 - keeps `import sampling` free of Warp

        return getattr(wp, self.value)


class Stochastic(Knob):
    """Stochastic filtering (kernels/stochastic.py): the filter whose weights the one-texel draw follows."""

    BILINEAR = "bilinear"
    BSPLINE = "bspline"
    GAUSSIAN = "gaussian"
    EWA = "ewa"


class Rho(Knob):
    """ρ: exact lengths, max(mu, mv) (GL's lower bound; softpipe) or mu + mv."""

    EXACT = "exact"
    MAX_ABS = "max_abs"
    SUM = "sum"


class Log2(Knob):
    """log2 of ρ: exact, llvmpipe's piecewise log2 of ρ², or softpipe's 257-entry table."""

    EXACT = "exact"
    PIECEWISE = "piecewise"
    TABLE = "table"


class MipRounding(Knob):
    """NEAREST_MIPMAP level rule; ``LLVMPIPE`` resolves per sampler to ``EXPONENT`` or ``EVEN``."""

    SPEC = "spec"
    HALF_UP = "half_up"
    EVEN = "even"
    EXPONENT = "exponent"
    LLVMPIPE = "llvmpipe"


class AnisoMode(Knob):
    """A profile's anisotropic filter: none (the sampler's scheme, its probes under the knobs), or a driver's EWA."""

    NONE = "none"
    SOFTPIPE = "softpipe"
    LLVMPIPE = "llvmpipe"


class CubeRho(Knob):
    """Cube-map ρ: GL's from ∂(s, t) on the face, or softpipe's largest direction-derivative component."""

    FACE = "face"
    MAX_COMPONENT = "max_component"


class CubeCorner(Knob):
    """The missing texel at a seamless cube corner: the mean of three (GL) or the one across s (softpipe)."""

    MEAN = "mean"
    ACROSS_S = "across_s"


class CubeFaceTies(Knob):
    """The face of a direction with two equal largest components: z over y over x (Vulkan), or x first."""

    ZYX = "zyx"
    XYZ = "xyz"


class Coords(Knob):
    """Texel coordinates under REPEAT: exact, softpipe's float32 s·size − 1/2, or llvmpipe's.

    ``FLOAT32_POT`` (llvmpipe): float32 on the unreduced s for power-of-two sizes, on s − floor(s) for others.
    """

    EXACT = "exact"
    FLOAT32 = "float32"
    FLOAT32_POT = "float32_pot"


@dataclass(frozen=True)
class FilterKnobs:
    """The profile knobs a 2D lookup kernel is built with; the defaults are GL's exact lookup.

    Attributes:
        mip_rounding: the NEAREST_MIPMAP level rule (``EXPONENT``: the level the LOD pre-pass wrote).
        weight_bits: bilinear weights rounded to this many fraction bits (0: exact).
        fraction_bits: the mip blend fraction floored to this many fraction bits (0: exact).
        brilinear: 0 for trilinear, else the brilinear factor (> 1).
        output_bits: the result rounded to this many bits of unorm (0: off).
        coords: texel-coordinate arithmetic under REPEAT.
        lerp_blend: blend two levels as c1 + f·(c2 − c1) (the drivers' order) instead of GL's
            (1 − f)·c1 + f·c2; the two differ in the last bit, and the drivers' order is what keeps
            the profiles bit-exact against Mesa.
    """

    mip_rounding: MipRounding = MipRounding.SPEC
    weight_bits: int = 0
    fraction_bits: int = 0
    brilinear: float = 0.0
    output_bits: int = 0
    coords: Coords = Coords.EXACT
    lerp_blend: bool = False


SPEC_KNOBS = FilterKnobs()
