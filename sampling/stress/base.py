"""The stress cases' building blocks: cases, inputs, results, bounds and shared input builders.

:mod:`sampling.stress` (2D lookups, the runner and reports), :mod:`sampling.stress.filters` and
:mod:`sampling.stress.cube` build their cases from these.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sampling.mipmap import level_sizes
from sampling.sample import sample
from sampling.sampler import Sampler
from sampling.texture import Texture

UNITS = ("ulp", "q8", "lod_ulp")
WRAPS = ("repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge")
FILTERS = (
    "nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
    "nearest_mipmap_linear", "linear_mipmap_linear",
)  # fmt: skip
BORDER = (0.25, 0.75, 0.5, 1.0)

# Bounds in ulp(S) (docs/stability.md): NEAREST copies a texel (exact); one bilinear lookup rounds
# α and β once each, four weights, four products and three sums (<= 5.5 u·S, u = 2^-24, i.e. < 6
# ulp); the level blend adds 1 − f, two products and a sum (< 8 ulp).
NEAREST_ULP = 0.0
BILINEAR_ULP = 6.0
TRILINEAR_ULP = 8.0
LOD_ULP = 2.0  # ρ rounded once to float32 (0.5 u), log2f within 1 ulp: < 1.4 ulp(max(|λ|, 1))


@dataclass(frozen=True)
class StressInputs:
    """One lookup: ``sample(texture, sampler, uv, duv_dx, duv_dy, lod=lod)`` with float32 arrays."""

    texture: Texture
    sampler: Sampler
    uv: np.ndarray
    duv_dx: np.ndarray | None = None
    duv_dy: np.ndarray | None = None
    lod: np.ndarray | float | None = None
    exact_uv: np.ndarray | None = None  # float64 coordinates before their float32 rounding


@dataclass(frozen=True)
class StressCase:
    """A named stress case: how to build its inputs, what to measure, and the bound.

    Attributes:
        name: unique identifier (``group/...``).
        group: "grazing", "derivatives", "large_uv", "lod", "sizes", "aniso", "ewa", "sat" or "cube".
        description: what the case pushes, in a few words.
        unit: one of :data:`UNITS`; ``"lod_ulp"`` measures λbase, the others the colour.
        bound: the largest error allowed, in ``unit``.
        build: returns the inputs (seeded: the same every call), for the float32-vs-float64 runner.
        measure: instead of ``build``, a custom measurement returning (max error in ``unit``,
            samples, extra columns), e.g. against an exact reference.
    """

    name: str
    group: str
    description: str
    unit: str
    bound: float
    build: Callable[[], StressInputs] | None
    measure: Callable[[], tuple[float, int, dict[str, float]]] | None = None


@dataclass
class StressResult:
    """The measured outcome of one case."""

    name: str
    group: str
    description: str
    unit: str
    bound: float
    max_error: float
    samples: int
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True when the error is within the bound."""
        return bool(self.max_error <= self.bound)


def full_scale(inp: StressInputs) -> float:
    """The largest texel or border magnitude of a case (the ulp unit's scale)."""
    border = max(abs(c) for c in inp.sampler.border_color)
    return max(float(np.abs(inp.texture.data).max()), border)


def ulp(x: float) -> float:
    """The float32 spacing at |x|."""
    return float(np.spacing(np.float32(abs(x))))


def lookup_colours(inp: StressInputs, precision: str, uv: np.ndarray | None = None) -> np.ndarray:
    """The case's lookup in ``precision``, as float64 colours."""
    uv = inp.uv if uv is None else uv
    out = sample(inp.texture, inp.sampler, uv, inp.duv_dx, inp.duv_dy, lod=inp.lod, precision=precision)
    return np.asarray(out, dtype=np.float64)


def random_texture(seed: int, w: int, h: int, channels: int = 4) -> Texture:
    """Independent random texels in [0, 1) on every level, so a wrong level cannot agree."""
    rng = np.random.default_rng(seed)
    levels = [rng.random((lh, lw, channels)).astype(np.float32) for lw, lh in level_sizes(w, h)]
    return Texture(levels[0], mip_levels=levels[1:])


def mag_for(min_filter: str) -> str:
    """The magnification filter that goes with a minification filter."""
    return "linear" if min_filter.startswith("linear") else "nearest"


def bound_for(min_filter: str) -> float:
    """The float32 error bound (ulp) of a filter."""
    if min_filter.startswith("nearest") and not min_filter.endswith("mipmap_linear"):
        return NEAREST_ULP
    if min_filter.endswith("mipmap_linear"):
        return TRILINEAR_ULP if min_filter.startswith("linear") else BILINEAR_ULP
    return BILINEAR_ULP


def grazing(
    theta_deg: float, n: int = 4096, size: int = 256, sampler: Sampler | None = None
) -> Callable[[], StressInputs]:
    """A plane tilted by θ seen orthographically: the v footprint stretches by 1/cos θ.

    Each sample gets a random in-plane rotation φ and pixel scale p ∈ 2^[−12, 2] (texture units),
    so the derivatives are dx = R(φ)(p, 0), dy = R(φ)(0, p / cos θ), rounded to float32.
    """

    def build() -> StressInputs:
        rng = np.random.default_rng(int(theta_deg * 100) + 17)
        phi = rng.uniform(0, 2 * np.pi, n)
        p = 2.0 ** rng.uniform(-12, 2, n) / size
        c, s = np.cos(phi), np.sin(phi)
        stretch = p / math.cos(math.radians(theta_deg))
        dx = np.stack([c * p, s * p], axis=-1).astype(np.float32)
        dy = np.stack([-s * stretch, c * stretch], axis=-1).astype(np.float32)
        uv = rng.uniform(-2, 3, (n, 2)).astype(np.float32)
        return StressInputs(random_texture(1, size, size), sampler or Sampler(), uv, dx, dy)

    return build


