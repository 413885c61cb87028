"""Stress cases for cube maps: edges, corners, their 1-ulp neighbours, and direction scale.

Directions exactly on the 12 edges and 8 corners and every direction one float32 ulp away in any
component (27 per point), scaled by 1e-30, 1 and 1e30, looked up with seamless and clamped
filtering; float32 against float64 on the same float32 directions (ulp of the full-scale output).
Bounds: NEAREST exact (at an edge or corner s·S is 0 or S, far from any texel edge the rounding could
cross); bilinear / trilinear as in 2D (6 / 8 ulp), plus 2 ulp for the seamless corner, whose texel
is the average of the three faces' corner texels, plus the face coordinate's rounding:
s = (sc/|ma| + 1)/2 is within 2u of exact, i.e. 2u·S texels, and a bilinear face changes by at most
2·S per texel along each axis: 4·S·2u = 8·SIZE ulp (S < 1).
"""

from __future__ import annotations

import itertools

import numpy as np

from sampling.environment.cubemap import CubeMap
from sampling.sample_cube import sample_cube
from sampling.sampler import Sampler
from sampling.stress.base import BILINEAR_ULP, LOD_ULP, NEAREST_ULP, TRILINEAR_ULP, StressCase, mag_for, ulp

SIZE = 16


def edges_and_corners() -> np.ndarray:
    """The 8 corners (±1, ±1, ±1) and the 12 edge midpoints (two of ±1, one 0), float32 (20, 3)."""
    dirs = list(itertools.product((-1.0, 1.0), repeat=3))
    for zero_axis in range(3):
        for a, b in itertools.product((-1.0, 1.0), repeat=2):
            v = [a, b]
            v.insert(zero_axis, 0.0)
            dirs.append(tuple(v))
    return np.array(dirs, np.float32)


def ulp_neighbours(d: np.ndarray) -> np.ndarray:
    """``d`` and every direction one float32 ulp away in one or more components (27 per row)."""
    out = []
    for steps in itertools.product((-1, 0, 1), repeat=3):
        v = d.copy()
        for k, step in enumerate(steps):
            if step:
                v[:, k] = np.nextafter(v[:, k], np.float32(np.inf * step))
        out.append(v)
    return np.concatenate(out)


def _colour_ulps(cube: CubeMap, sampler: Sampler, *args, **kwargs) -> float:
    """``sample_cube`` in float32 against float64, in ulp of the largest texel (inf where float32 is not finite)."""
    c32 = sample_cube(cube, sampler, *args, **kwargs).astype(np.float64)
    c64 = sample_cube(cube, sampler, *args, **kwargs, precision="float64")
    if not np.isfinite(c32).all():
        return float("inf")
    return float(np.abs(c32 - c64).max()) / ulp(float(cube.faces.max()))


def _edge_case(min_filter: str, seamless: bool, scale: float):
    def measure() -> tuple[float, int, dict[str, float]]:
        rng = np.random.default_rng(1)
        cube = CubeMap(rng.random((6, SIZE, SIZE, 3)).astype(np.float32))
        d = (ulp_neighbours(edges_and_corners()) * np.float32(scale)).astype(np.float32)
        d = np.tile(d, (8, 1))
        lam = rng.uniform(-1, 5, len(d)).astype(np.float32)
        s = Sampler(min_filter=min_filter, mag_filter=mag_for(min_filter))
        return _colour_ulps(cube, s, d, lod=lam, seamless=seamless), len(d), {}

    return measure


def _zero_vector():
    def measure() -> tuple[float, int, dict[str, float]]:
        cube = CubeMap(np.random.default_rng(2).random((6, SIZE, SIZE, 3)).astype(np.float32))
        got, st = sample_cube(cube, Sampler(), np.zeros((16, 3), np.float32), stats=True)
        return float(np.abs(got).max()) / ulp(1.0) + float(st.texels.max()), 16, {}

    return measure


def _lod_scale(scale: float):
    """λbase of (d, ∂d)·``scale``: float32 against float64 on the same float32 inputs, in lod_ulp.

    The face-coordinate derivative is formed in float64 from exact products and rounded once, so the
    2D bound applies (ρ within u/2, log2f within 1 ulp).
    """

    def measure() -> tuple[float, int, dict[str, float]]:
        rng = np.random.default_rng(3)
        cube = CubeMap(rng.random((6, SIZE, SIZE, 1)).astype(np.float32))
        d, dx, dy = rng.normal(size=(3, 2000, 3))
        with np.errstate(under="ignore"):
            scaled = [(a * f * scale).astype(np.float32) for a, f in ((d, 1.0), (dx, 0.05), (dy, 0.05))]
        _, want = sample_cube(cube, Sampler(), *scaled, stats=True, precision="float64")
        _, got = sample_cube(cube, Sampler(), *scaled, stats=True)
        unit = np.spacing(np.maximum(np.abs(want.lod), 1.0).astype(np.float32)).astype(np.float64)
        return float(np.max(np.abs(got.lod.astype(np.float64) - want.lod) / unit)), len(d), {}

    return measure


def _tiny_direction(sampler: Sampler):
    """|d| from 1e-38 to 1e-20 with ordinary to huge derivatives (1e-2 to 1e20): ∂(s, t) far past float32."""

    def measure() -> tuple[float, int, dict[str, float]]:
        rng = np.random.default_rng(4)
        cube = CubeMap(rng.random((6, SIZE, SIZE, 3)).astype(np.float32))
        n = 400
        d, gx, gy = rng.normal(size=(3, n, 3))
        with np.errstate(under="ignore", over="ignore"):
            d = (d * 10.0 ** rng.uniform(-38, -20, (n, 1))).astype(np.float32)
            gx, gy = ((g * 10.0 ** rng.uniform(-2, 20, (n, 1))).astype(np.float32) for g in (gx, gy))
        return _colour_ulps(cube, sampler, d, gx, gy), n, {}

    return measure


def cube_cases() -> list[StressCase]:
    """The cube-map cases, in report order."""
    cases = []
    bounds = {"nearest": NEAREST_ULP, "linear": BILINEAR_ULP, "linear_mipmap_linear": TRILINEAR_ULP}
    for min_filter, bound in bounds.items():
        for seamless in (True, False):
            for scale in (1e-30, 1.0, 1e30):
                extra = (8.0 * SIZE + (2.0 if seamless else 0.0)) if bound else 0.0
                mode = "seamless" if seamless else "clamped"
                measure = _edge_case(min_filter, seamless, scale)
                cases.append(StressCase(f"cube/{min_filter}/{mode}/x{scale:g}", "cube",
                                        f"20 edges/corners ± 1 ulp, |d| ~ {scale:g}, {mode}", "ulp",
                                        bound + extra, None, measure=measure))  # fmt: skip
    for scale in (1e-30, 1e-20, 1.0, 1e20, 1e30):
        cases.append(StressCase(f"cube/lod/x{scale:g}", "cube", f"λ of (d, ∂d)·{scale:g} (LOD pre-pass)",
                                "lod_ulp", LOD_ULP, None, measure=_lod_scale(scale)))  # fmt: skip
    # ∂(s, t) saturates at 2^64 face widths: the last level in both precisions; trilinear's bound
    # plus the mean of up to 16 probes (aniso) or EWA's float64 sums rounded once.
    for name, s in (("trilinear", Sampler()), ("aniso16", Sampler(max_anisotropy=16.0)),
                    ("ewa", Sampler(min_filter="ewa", max_anisotropy=16.0))):  # fmt: skip
        cases.append(StressCase(f"cube/tiny_dir/{name}", "cube", f"|d| 1e-38..1e-20, |∂d| 1e-2..1e20, {name}",
                                "ulp", TRILINEAR_ULP + 8.0 * SIZE + 2.0 + 16.0, None,
                                measure=_tiny_direction(s)))  # fmt: skip
    cases.append(StressCase("cube/zero_vector", "cube", "d = 0: zeros, no texel read", "ulp", 0.0, None,
                            measure=_zero_vector()))  # fmt: skip
    return cases
