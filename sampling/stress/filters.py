"""Stress cases for the footprint filters: anisotropic, EWA and the summed-area table.

Anisotropy and EWA are pushed to eccentricity → ∞ (one derivative shrinking to 0), zero-area
footprints (both derivatives 0, or parallel) and footprints larger than the texture. The summed-area
table is checked on 4096x4096 8-bit data against exact integer box sums: a float32 table would lose
the low bits of its far-corner sums (~8.4e6, ulp 1), the float64 one must not.

Bounds (docs/stability.md): a footprint filter's float32 result differs from float64 by the trilinear
rounding of each probe, plus what the float32 *probe positions* and λ' move: the probes sit at
uv + t·d, rounded to float32, so a probe moves by up to δ = 2·ulp(|uv| + |d|) (normalised), i.e.
δ·max(W, H) texels, and a bilinear level changes by at most 2·S per texel moved along both axes.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable

import numpy as np

from sampling.mipmap import level_sizes
from sampling.sample import sample
from sampling.sampler import MAX_ANISOTROPY_PROBES, Sampler
from sampling.stress.base import (
    TRILINEAR_ULP,
    StressCase,
    StressInputs,
    grazing,
    random_texture,
    ulp,
)
from sampling.texture import Texture

SIZE = 128
ECCENTRICITIES = (1.0, 16.0, 1e3, 1e6, 1e12, math.inf)
ANISO16 = {scheme: Sampler(max_anisotropy=16.0, anisotropy=scheme) for scheme in ("gl", "vulkan", "ellipse")}


def _footprint_bound(
    sampler: Sampler, uv_extent: float, d_extent: float, level_size: int, size: int = SIZE, probes: int | None = None
) -> float:
    """The float32 bound in ulp(S) (S < 1) of one footprint case (docs/stability.md).

    Sum rounding: the mean of N <= max_anisotropy probes adds N − 1 roundings to each probe's
    trilinear bound; EWA's Σw·t / Σw over up to ``ewa_max_texels`` texels on each of two levels adds
    (K − 1) roundings to numerator and denominator. Position: each probe at uv + t·d moves by up to
    δ = 2 ulp(|uv| + |d|), i.e. δ·level_size texels, and a bilinear level changes by at most 2·S per
    texel along each axis (none on a 1x1 level). λ' within 2 ulp(q) moves the level blend by δλ'·S.
    """
    if sampler.min_filter.name == "EWA":
        sums = 2 * 2 * sampler.ewa_max_texels
    else:
        sums = sampler.max_anisotropy if probes is None else probes
    delta = 2 * ulp(uv_extent + d_extent)
    moved = 0.0 if level_size <= 1 else 4 * delta * level_size
    q = len(level_sizes(size, size)) - 1
    return TRILINEAR_ULP + sums + (moved + 2 * ulp(q)) / ulp(0.99999)


def _footprints(kind: str, n: int, rng: np.random.Generator, value: float) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives (normalised units) of the named footprint family, float32."""
    phi = rng.uniform(0, 2 * np.pi, n)
    c, s = np.cos(phi), np.sin(phi)
    if kind == "eccentricity":  # major 2^[-1, 5] level-0 texels, minor = major / e (0 for e = inf)
        major = 2.0 ** rng.uniform(-1, 5, n) / SIZE
        minor = np.zeros(n) if math.isinf(value) else major / value
        dx = np.stack([c * major, s * major], -1)
        dy = np.stack([-s * minor, c * minor], -1)
    elif kind == "zero":
        dx = np.zeros((n, 2))
        dy = np.zeros((n, 2))
    elif kind == "parallel":  # a line footprint: dy = t·dx
        major = 2.0 ** rng.uniform(-1, 5, n) / SIZE
        dx = np.stack([c * major, s * major], -1)
        dy = dx * rng.uniform(-2, 2, (n, 1))
    else:  # "large": |d| = value texture widths
        dx = np.stack([c, s], -1) * value
        dy = np.stack([-s, c], -1) * value * rng.uniform(0.1, 1, (n, 1))
    return dx.astype(np.float32), dy.astype(np.float32)


def _footprint_case(sampler: Sampler, kind: str, value: float, n: int = 1500) -> Callable[[], StressInputs]:
    def build() -> StressInputs:
        rng = np.random.default_rng(zlib.crc32(repr((sampler, kind, value)).encode()))
        dx, dy = _footprints(kind, n, rng, value)
        uv = rng.uniform(0, 1, (n, 2)).astype(np.float32)
        return StressInputs(random_texture(9, SIZE, SIZE), sampler, uv, dx, dy)

    return build


def _large_uv_case(sampler: Sampler, magnitude: float, n: int = 1500) -> Callable[[], StressInputs]:
    """Eccentricity-16 footprints at |uv| ∈ magnitude·[1, 2), both signs (repeat: reduced to one period)."""

    def build() -> StressInputs:
        rng = np.random.default_rng(zlib.crc32(repr((sampler, "large_uv", magnitude)).encode()))
        dx, dy = _footprints("eccentricity", n, rng, 16.0)
        uv = (rng.choice([-1.0, 1.0], (n, 2)) * magnitude * rng.uniform(1, 2, (n, 2))).astype(np.float32)
        return StressInputs(random_texture(9, SIZE, SIZE), sampler, uv, dx, dy)

    return build


def _ratio_case(sampler: Sampler, eps: float, n: int = 1400) -> Callable[[], StressInputs]:
    """Orthogonal derivatives with |dx| / |dy| = k·(1 + eps), k = 2..15: N just above an integer."""

    def build() -> StressInputs:
        rng = np.random.default_rng(zlib.crc32(repr((sampler, "ratio", eps)).encode()))
        ratios = np.resize(np.arange(2.0, 16.0), n) * (1 + eps)
        minor = 2.0 ** rng.uniform(-1, 1, n) / SIZE
        phi = rng.uniform(0, 2 * np.pi, n)
        c, s = np.cos(phi), np.sin(phi)
        dx = np.stack([c, s], -1) * (minor * ratios)[:, None]
        dy = np.stack([-s, c], -1) * minor[:, None]
        uv = rng.uniform(0, 1, (n, 2)).astype(np.float32)
        return StressInputs(random_texture(9, SIZE, SIZE), sampler, uv, dx.astype(np.float32), dy.astype(np.float32))

    return build


def _sat_case(size: int = 4096, n: int = 4000) -> Callable[[], tuple[float, int, dict[str, float]]]:
    """SAT box means on 8-bit data against exact integer sums, near the far corner (largest sums)."""

    def measure() -> tuple[float, int, dict[str, float]]:
        rng = np.random.default_rng(4096)
        data = rng.integers(0, 256, (size, size), dtype=np.uint8)
        tex = Texture(data, color_space="linear")
        half = rng.integers(0, 8, (n, 2))  # box half-widths k + 1/2 texels: edges on texel boundaries
        centre = size - 1 - rng.integers(0, 64, (n, 2)) - half  # boxes inside the far corner
        uv = ((centre + 0.5) / size).astype(np.float32)
        d = ((2 * half + 1) / size).astype(np.float32)
        dx = np.stack([d[:, 0], np.zeros(n)], -1).astype(np.float32)
        dy = np.stack([np.zeros(n), d[:, 1]], -1).astype(np.float32)
        s = Sampler(min_filter="sat")
        got32 = sample(tex, s, uv, dx, dy)[:, 0].astype(np.float64)
        got64 = sample(tex, s, uv, dx, dy, precision="float64")[:, 0]
        ints = np.zeros((size + 1, size + 1), np.int64)
        ints[1:, 1:] = data.astype(np.int64).cumsum(0).cumsum(1)
        i0, j0 = centre[:, 0] - half[:, 0], centre[:, 1] - half[:, 1]
        i1, j1 = centre[:, 0] + half[:, 0] + 1, centre[:, 1] + half[:, 1] + 1
        area = (i1 - i0) * (j1 - j0)
        exact = (ints[j1, i1] - ints[j0, i1] - ints[j1, i0] + ints[j0, i0]) / (255.0 * area)
        # What a float32 table would give (the same corner formula on float32 prefix sums)
        t32 = np.zeros((size + 1, size + 1), np.float32)
        norm = (data / np.float32(255)).astype(np.float32)
        t32[1:, 1:] = norm.cumsum(0, dtype=np.float32).cumsum(1, dtype=np.float32)
        naive = (t32[j1, i1] - t32[j0, i1] - t32[j1, i0] + t32[j0, i0]).astype(np.float64) / area
        extra = {
            "float64_vs_exact_q8": float(np.abs(got64 - exact).max() * 255),
            "float32_table_q8": float(np.abs(naive - exact).max() * 255),
        }
        return float(np.abs(got32 - exact).max() * 255), n, extra

    return measure


def filter_cases() -> list[StressCase]:
    """The footprint-filter cases, in report order."""
    cases = []
    major = 32.0 / SIZE  # the largest major axis of the eccentricity cases, normalised
    for scheme, s in ANISO16.items():
        for e in ECCENTRICITIES:
            cases.append(StressCase(f"aniso/{scheme}/ecc={e:g}", "aniso", f"aniso16 ({scheme}), major/minor = {e:g}",
                                    "ulp", _footprint_bound(s, 1.0, major, SIZE),
                                    _footprint_case(s, "eccentricity", e)))  # fmt: skip
    ewa = Sampler(min_filter="ewa", max_anisotropy=16.0)
    for name, s in (("aniso16", Sampler(max_anisotropy=16.0)), ("ewa", ewa)):
        group = "aniso" if name == "aniso16" else "ewa"
        for theta in (80.0, 89.0, 89.99):
            # the grazing builder's pixels: p ∈ 2^[−12, 2] texels of a 256² texture, stretched 1/cos θ
            d_extent = 4.0 / 256 / math.cos(math.radians(theta))
            bound = _footprint_bound(s, 3.0, d_extent, 256, size=256)
            cases.append(StressCase(f"{group}/grazing/{name}/{theta:g}deg", group, f"plane tilted {theta:g}°, {name}",
                                    "ulp", bound, grazing(theta, 1500, 256, s)))  # fmt: skip
    for e in ECCENTRICITIES:
        cases.append(StressCase(f"ewa/ecc={e:g}", "ewa", f"EWA (max_anisotropy 16), major/minor = {e:g}",
                                "ulp", _footprint_bound(ewa, 1.0, major, SIZE),
                                _footprint_case(ewa, "eccentricity", e)))  # fmt: skip
    for group, s in (("aniso", Sampler(max_anisotropy=16.0)), ("ewa", ewa)):
        prefix = "aniso/gl" if group == "aniso" else "ewa"
        cases.append(StressCase(f"{prefix}/zero_area", group, "dx = dy = 0", "ulp",
                                _footprint_bound(s, 1.0, 0.0, SIZE), _footprint_case(s, "zero", 0.0)))  # fmt: skip
        cases.append(StressCase(f"{prefix}/parallel", group, "dy = t·dx (a line)", "ulp",
                                _footprint_bound(s, 1.0, 2 * major, SIZE),
                                _footprint_case(s, "parallel", 0.0)))  # fmt: skip
        for big in (1.0, 10.0, 1e3, 1e6):
            # ρ' >= 0.1·big·SIZE / 16 texels: the probes read levels of at most ~160 / big texels
            level_size = max(1, math.ceil(16 / (0.1 * big)))
            cases.append(StressCase(f"{prefix}/larger_than_texture/{big:g}", group, f"|d| ≈ {big:g} textures",
                                    "ulp", _footprint_bound(s, 1.0, big, min(level_size, SIZE)),
                                    _footprint_case(s, "large", big)))  # fmt: skip
    # Probes start from uv reduced to one period, so the position term is that of |uv| <= 1.
    for name, s in {**ANISO16, "ewa": ewa}.items():
        group, prefix = ("ewa", "ewa") if name == "ewa" else ("aniso", f"aniso/{name}")
        for m in (1e3, 1e4):
            cases.append(StressCase(f"{prefix}/large_uv/{m:g}", group, f"|uv| ≈ {m:g}, repeat, {name}", "ulp",
                                    _footprint_bound(s, 1.0, major, SIZE), _large_uv_case(s, m)))  # fmt: skip
    for scheme, s in ANISO16.items():
        for eps in (1e-7, 1e-6):
            cases.append(StressCase(f"aniso/{scheme}/ratio=k(1+{eps:g})", "aniso",
                                    f"|dx|/|dy| just above an integer k, {scheme}: the same N in both",
                                    "ulp", _footprint_bound(s, 1.0, 30.0 / SIZE, SIZE),
                                    _ratio_case(s, eps)))  # fmt: skip
    capped = Sampler(max_anisotropy=2.0**40)
    cases.append(StressCase("aniso/gl/max_anisotropy=2^40", "aniso", "probe count capped at 1024, float64 sums",
                            "ulp", _footprint_bound(capped, 1.0, 32.0 / SIZE, SIZE, probes=MAX_ANISOTROPY_PROBES),
                            _footprint_case(capped, "eccentricity", math.inf, n=200)))  # fmt: skip
    # 8-bit steps: the exact box mean vs the float32 lookup (float64 table, float32 coordinates)
    cases.append(StressCase("sat/4096x4096_uint8", "sat", "SAT box means near the far corner vs exact integer sums",
                            "q8", 0.01, None, measure=_sat_case()))  # fmt: skip
    return cases
