"""Numerical stress cases for float32 texsim, as data, and a runner that measures them.

Each :class:`StressCase` builds one set of inputs (texture, sampler, float32 coordinates and
derivatives or lods) at an edge where float32 texture samplers break: grazing angles, derivatives
from denormals to 1e30, |uv| up to 1e7 under every wrap mode, λ at integers, k + 1/2, its clamps
and ±1000 biases, 1x1 / 1xN / Nx1 textures and the last mip level. The runner evaluates the *same*
kernels in float32 and float64 on the *same* float32 inputs and reports the largest difference in
the case's unit, next to the bound it must stay under (docs/stability.md derives each bound):

* ``"ulp"``: |c32 − c64| / ulp(S), with S the largest texel or border magnitude: the spacing of
  float32 numbers at a full-scale output (per-element ulps mean nothing for a weighted sum whose
  small terms are absolute errors of its large ones).
* ``"q8"``: |c32 − c64| · 255, in steps of 8-bit quantisation.
* ``"lod_ulp"``: |λ32 − λ64| / ulp(max(|λ64|, 1)) for the LOD pre-pass (log2 ρ).

Large-coordinate cases also report ``input_q8``: how much the float32 rounding of the coordinate
itself moves the exact (float64) result, the loss no kernel can undo.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence

import numpy as np

from sampling.mipmap import level_sizes
from sampling.sample import lod_base_array
from sampling.sampler import Sampler
from sampling.stress.base import (
    BILINEAR_ULP,
    BORDER,
    FILTERS,
    LOD_ULP,
    NEAREST_ULP,
    TRILINEAR_ULP,
    UNITS,
    WRAPS,
    StressCase,
    StressInputs,
    StressResult,
    bound_for,
    full_scale,
    grazing,
    lookup_colours,
    mag_for,
    random_texture,
    ulp,
)
from sampling.stress.cube import cube_cases
from sampling.stress.filters import filter_cases

__all__ = [
    "BILINEAR_ULP", "BORDER", "FILTERS", "LOD_ULP", "NEAREST_ULP", "StressCase", "StressInputs",
    "StressResult", "TRILINEAR_ULP", "UNITS", "WRAPS", "bound_for", "full_scale", "grazing", "lookup_colours",
    "mag_for", "random_texture", "run_case", "run_suite", "stress_cases", "to_markdown", "to_records", "ulp"
]  # fmt: skip


def run_case(case: StressCase, device: str = "cpu") -> StressResult:
    """Evaluate ``case`` in float32 and float64 and measure the largest difference."""
    if case.measure is not None:
        err, samples, extra = case.measure()
        return StressResult(case.name, case.group, case.description, case.unit, case.bound, err, samples, extra)
    inp = case.build()
    extra: dict[str, float] = {}
    if case.unit == "lod_ulp":
        lam32 = lod_base_array(inp.texture, inp.uv, inp.duv_dx, inp.duv_dy, "float32", device).reshape(-1)
        lam64 = lod_base_array(inp.texture, inp.uv, inp.duv_dx, inp.duv_dy, "float64", device).reshape(-1)
        with np.errstate(invalid="ignore"):  # −inf − (−inf) where ρ = 0 in both: no error
            diff = np.where(lam32 == lam64, 0.0, np.abs(lam32.astype(np.float64) - lam64))
        scale = np.spacing(np.maximum(np.abs(lam64), 1.0).astype(np.float32)).astype(np.float64)
        err = float(np.max(diff / scale)) if diff.size else 0.0
        finite = lam64[np.isfinite(lam64)]
        if finite.size:
            extra["lambda_min"], extra["lambda_max"] = float(finite.min()), float(finite.max())
    else:
        diff = np.abs(lookup_colours(inp, "float32") - lookup_colours(inp, "float64"))
        worst = float(diff.max()) if diff.size else 0.0
        err = worst * 255.0 if case.unit == "q8" else worst / ulp(full_scale(inp))
        if inp.exact_uv is not None:
            exact = lookup_colours(inp, "float64", inp.exact_uv)
            extra["input_q8"] = float(np.abs(exact - lookup_colours(inp, "float64")).max()) * 255.0
    return StressResult(case.name, case.group, case.description, case.unit, case.bound, err, inp.uv.size // 2, extra)


def run_suite(cases: Sequence[StressCase] | None = None, groups: Sequence[str] | None = None) -> list[StressResult]:
    """Run ``cases`` (default :func:`stress_cases`), optionally only those in ``groups``."""
    cases = stress_cases() if cases is None else cases
    return [run_case(c) for c in cases if groups is None or c.group in groups]


# ---- the cases ---------------------------------------------------------------------------------


def _derivatives(magnitude: float, n: int = 2048, size: int = 256) -> Callable[[], StressInputs]:
    """Derivatives of length magnitude·[1, 2) in random directions (one of dx, dy zero at times)."""

    def build() -> StressInputs:
        rng = np.random.default_rng(zlib.crc32(repr(magnitude).encode()))
        ang = rng.uniform(0, 2 * np.pi, (2, n))
        length = magnitude * rng.uniform(1, 2, (2, n))
        length[1, : n // 4] = 0.0
        d = np.stack([np.cos(ang) * length, np.sin(ang) * length], axis=-1)
        with np.errstate(under="ignore"):
            dx, dy = d.astype(np.float32)
        uv = rng.uniform(0, 1, (n, 2)).astype(np.float32)
        return StressInputs(random_texture(2, size, size), Sampler(), uv, dx, dy)

    return build


def _large_uv(wrap: str, magnitude: float, n: int = 4096, size: int = 64) -> Callable[[], StressInputs]:
    """Bilinear lookups at |uv| ∈ magnitude·[1, 2) with both signs, under ``wrap`` on both axes."""

    def build() -> StressInputs:
        rng = np.random.default_rng(int(math.log10(magnitude) * 10) + WRAPS.index(wrap))
        exact = rng.choice([-1.0, 1.0], (n, 2)) * magnitude * rng.uniform(1, 2, (n, 2))
        s = Sampler(min_filter="linear_mipmap_linear", wrap_u=wrap, wrap_v=wrap, border_color=BORDER)
        return StressInputs(random_texture(3, size, size), s, exact.astype(np.float32), lod=0.0, exact_uv=exact)

    return build


def _lod_points(q: int) -> np.ndarray:
    """λbase at every integer and k + 1/2 from −2 to q + 2, and just around them."""
    k = np.arange(-2, q + 3, dtype=np.float32)
    pts = np.concatenate([k, k + 0.5])
    return np.concatenate([pts, np.nextafter(pts, np.float32(-np.inf)), np.nextafter(pts, np.float32(np.inf))])


def _lod_case(min_filter: str, sampler_kw: dict, size: int = 64, reps: int = 40) -> Callable[[], StressInputs]:
    def build() -> StressInputs:
        rng = np.random.default_rng(zlib.crc32(repr((min_filter, sampler_kw)).encode()))
        q = len(level_sizes(size, size)) - 1
        lam = np.tile(_lod_points(q), reps)
        uv = rng.uniform(-3, 4, (lam.size, 2)).astype(np.float32)
        s = Sampler(min_filter=min_filter, mag_filter=mag_for(min_filter), **sampler_kw)
        return StressInputs(random_texture(4, size, size), s, uv, lod=lam)

    return build


def _size_case(w: int, h: int, min_filter: str, lod_range: tuple[float, float], n: int = 3000):
    def build() -> StressInputs:
        rng = np.random.default_rng(w * 7919 + h)
        lam = rng.uniform(*lod_range, n).astype(np.float32)
        lam[: n // 4] = np.round(lam[: n // 4] * 2) / 2  # integers and k + 1/2
        uv = rng.uniform(-3, 4, (n, 2)).astype(np.float32)
        s = Sampler(min_filter=min_filter, mag_filter=mag_for(min_filter), wrap_u="repeat", wrap_v="clamp_to_border",
                    border_color=BORDER)  # fmt: skip
        return StressInputs(random_texture(5 + w + h, w, h), s, uv, lod=lam)

    return build


def stress_cases() -> list[StressCase]:
    """Every stress case, in report order."""
    cases = []
    size = 256
    q = len(level_sizes(size, size)) - 1
    # λ error δλ <= LOD_ULP·ulp(q) moves the trilinear blend by δλ·(c2 − c1), |c2 − c1| < S.
    grazing_bound = TRILINEAR_ULP + LOD_ULP * ulp(q) / ulp(0.99999)
    for theta in (0.0, 45.0, 80.0, 89.0, 89.9, 89.99):
        cases.append(StressCase(f"grazing/{theta:g}deg", "grazing", f"plane tilted {theta:g}°, trilinear",
                                "ulp", grazing_bound, grazing(theta, size=size)))  # fmt: skip
    for m in (1e-30, 1e-20, 1e-10, 1e-3, 1.0, 1e3, 1e10, 1e20, 1e30):
        cases.append(StressCase(f"derivatives/{m:g}", "derivatives", f"|∂uv| ≈ {m:g}: λ = log2 ρ",
                                "lod_ulp", LOD_ULP, _derivatives(m)))  # fmt: skip
    for m in (1e-38, 1e-40, 1e-45):  # ρ denormal in float32: fewer bits, |Δλ| <= log2(1 + 2^-150/ρ)
        rho = m * size  # the smallest ρ of the case
        bound = LOD_ULP + math.log2(1 + 2.0**-150 / rho) / ulp(math.log2(1 / rho) - 1)
        cases.append(StressCase(f"derivatives/{m:g}", "derivatives", f"|∂uv| ≈ {m:g} (denormal ρ): λ",
                                "lod_ulp", bound, _derivatives(m)))  # fmt: skip
    for wrap in WRAPS:
        for m in (1.0, 1e2, 1e4, 1e5, 1e6, 1e7):
            cases.append(StressCase(f"large_uv/{wrap}/{m:g}", "large_uv", f"|uv| ≈ {m:g}, {wrap}, bilinear",
                                    "ulp", BILINEAR_ULP, _large_uv(wrap, m)))  # fmt: skip
    for f in FILTERS:
        cases.append(StressCase(f"lod/{f}", "lod", f"λ at integers, k + 1/2 and ±1 ulp, {f}",
                                "ulp", bound_for(f), _lod_case(f, {})))  # fmt: skip
    for name, kw in (("bias+1000", {"lod_bias": 1000.0}), ("bias-1000", {"lod_bias": -1000.0}),
                     ("min_lod=max_lod=2.5", {"min_lod": 2.5, "max_lod": 2.5}),
                     ("min_lod=1,max_lod=4", {"min_lod": 1.0, "max_lod": 4.0})):  # fmt: skip
        cases.append(StressCase(f"lod/{name}", "lod", f"trilinear, {name}", "ulp", TRILINEAR_ULP,
                                _lod_case("linear_mipmap_linear", kw)))  # fmt: skip
    for w, h in ((1, 1), (1, 7), (7, 1), (1, 1000), (1000, 1)):
        for f in ("linear_mipmap_linear", "nearest_mipmap_nearest"):
            cases.append(StressCase(f"sizes/{w}x{h}/{f}", "sizes", f"{w}x{h} texture, λ ∈ [−2, 12], {f}",
                                    "ulp", bound_for(f), _size_case(w, h, f, (-2.0, 12.0))))  # fmt: skip
    cases.append(StressCase("sizes/last_level", "sizes", "λ ∈ [q, q + 1000]: the 1x1 level", "ulp",
                            TRILINEAR_ULP, _size_case(37, 23, "linear_mipmap_linear", (5.0, 1005.0))))  # fmt: skip
    return cases + filter_cases() + cube_cases()


# ---- reports -----------------------------------------------------------------------------------


def to_records(results: Sequence[StressResult]) -> list[dict]:
    """Plain dicts (JSON-ready) of ``results``."""
    return [
        {"name": r.name, "group": r.group, "description": r.description, "unit": r.unit, "bound": r.bound,
         "max_error": r.max_error, "passed": r.passed, "samples": r.samples, **r.extra}
        for r in results
    ]  # fmt: skip


def to_markdown(results: Sequence[StressResult]) -> str:
    """A Markdown table per group: case, max float32-vs-float64 error, bound, unit, verdict."""
    lines = []
    for group in dict.fromkeys(r.group for r in results):
        rows = [r for r in results if r.group == group]
        extra = sorted({k for r in rows for k in r.extra})
        lines += [f"### {group}", "", "| case | what | max error | bound | unit | " + " | ".join(extra)
                  + (" | " if extra else "") + "ok |",
                  "|---" * (6 + len(extra)) + "|"]  # fmt: skip
        for r in rows:
            cells = [r.name.split("/", 1)[-1], r.description, f"{r.max_error:.3g}", f"{r.bound:.3g}", r.unit]
            cells += [f"{r.extra[k]:.3g}" if k in r.extra else "" for k in extra]
            cells.append("yes" if r.passed else "**NO**")
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines.append("")
    return "\n".join(lines)
