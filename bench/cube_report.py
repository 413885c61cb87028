"""Measure what docs/cubemaps.md reports: irradiance build and shading times, SH against brute force.

Run: ``python bench/cube_report.py`` (about a minute on two cores). Prints markdown tables.
"""

import time

import numpy as np

from sampling.environment.cube_faces import cube_texel_directions
from sampling.environment.cubemap import cube_from_function
from sampling.environment.irradiance import irradiance_brute, irradiance_map, sh9, sh_irradiance
from sampling.environment.lighting import EnvironmentLighting
from sampling.environment.sky import DEFAULT_SKY, Sky
from sampling.sample_cube import sample_cube


def timed(fn, repeat=3):
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def maps(size):
    small_source = Sky(sun_radiance=(5.0e4, 5.0e4, 5.0e4), sun_angular_radius=0.01, glow=(0.0, 0.0, 0.0))
    return {
        "embedded sky": cube_from_function(DEFAULT_SKY.radiance, size, 4),
        "small bright source (r = 0.57°, 5·10⁴ vs sky ≤ 1.1)": cube_from_function(small_source.radiance, size, 8),
    }


def error_table():
    print("| environment | env size | normals | SH vs brute: mean rel. | max rel. | max abs / max E |")
    print("|---|---|---|---|---|---|")
    normals = cube_texel_directions(32).reshape(-1, 3)
    for name, env in maps(128).items():
        brute = irradiance_brute(env, normals, precision="float64")
        sh = sh_irradiance(sh9(env), normals)
        rel = np.abs(sh - brute) / brute
        peak = np.abs(sh - brute).max() / brute.max()
        print(f"| {name} | 6x128² | 6x32² | {rel.mean():.3f} | {rel.max():.3f} | {peak:.3f} |")


def build_table():
    print("| env size | irradiance size | brute force (s) | SH (s) | ratio |")
    print("|---|---|---|---|---|")
    for env_size, irr_size in ((32, 16), (64, 16), (128, 16), (128, 32)):
        env = maps(env_size)["embedded sky"]
        tb, _ = timed(lambda env=env, irr_size=irr_size: irradiance_map(env, irr_size, "brute"), repeat=1)
        ts, _ = timed(lambda env=env, irr_size=irr_size: irradiance_map(env, irr_size, "sh"))
        print(f"| 6x{env_size}² | 6x{irr_size}² | {tb:.4f} | {ts:.4f} | {tb / ts:.0f} |")


def shade_table(n=512 * 512):
    rng = np.random.default_rng(0)
    env = maps(128)["embedded sky"]
    light = EnvironmentLighting(env, irradiance_size=16)
    r = rng.normal(size=(n, 3))
    dr = r * 2.0 ** rng.uniform(-8, -4, size=(n, 1))
    t_build, _ = timed(lambda: light.irradiance)
    print("| work (512x512 pixels) | seconds | Mpixels/s |")
    print("|---|---|---|")
    for label, fn in (
        ("mirror: trilinear cube lookup with ∂R/∂x, ∂R/∂y", lambda: light.shade_mirror(r, dr, dr[::-1])),
        ("diffuse: bilinear irradiance lookup, E·albedo/π", lambda: light.shade_diffuse(r, (0.5, 0.5, 0.5))),
        ("diffuse: SH evaluated per pixel instead", lambda: sh_irradiance(sh9(env), r)),
        ("background: level-0 bilinear", lambda: sample_cube(env, None, r)),
    ):
        t, _ = timed(fn)
        print(f"| {label} | {t:.4f} | {n / t / 1e6:.1f} |")
    print(f"\nirradiance map (SH, 6x16²) built on first diffuse pixel: {light.timings['irradiance_build']:.4f} s")


if __name__ == "__main__":
    error_table()
    print()
    build_table()
    print()
    shade_table()
