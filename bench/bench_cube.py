"""pytest-benchmark: cube-map lookups and irradiance builds.

Run: ``pytest bench/bench_cube.py --benchmark-only``; ``python bench/cube_report.py`` measures the
build/shade times and SH-vs-brute-force errors recorded in docs/cubemaps.md.
"""

import numpy as np
import pytest

from sampling import Sampler
from sampling.environment.cubemap import CubeMap
from sampling.environment.irradiance import irradiance_map, sh9
from sampling.environment.sky import sky_cube
from sampling.sample_cube import sample_cube

N_LOOKUPS = 512 * 512
FILTERS = {"bilinear": Sampler(min_filter="linear"), "trilinear": Sampler(), "aniso16": Sampler(max_anisotropy=16),
           "ewa16": Sampler(min_filter="ewa", max_anisotropy=16)}  # fmt: skip


@pytest.fixture(scope="module")
def lookup_workload():
    rng = np.random.default_rng(0)
    cube = CubeMap(rng.uniform(size=(6, 256, 256, 4)).astype(np.float32))
    d = rng.normal(size=(N_LOOKUPS, 3))
    scale = np.linalg.norm(d, axis=1, keepdims=True) * 2.0 ** rng.uniform(-9, -4, size=(N_LOOKUPS, 1))
    return cube, d, rng.normal(size=d.shape) * scale, rng.normal(size=d.shape) * scale


@pytest.mark.parametrize("filter_name", list(FILTERS))
@pytest.mark.parametrize("seamless", [True, False])
def test_cube_lookups(benchmark, lookup_workload, filter_name, seamless):
    cube, d, dx, dy = lookup_workload
    sampler = FILTERS[filter_name]
    sample_cube(cube, sampler, d[:16], dx[:16], dy[:16], seamless=seamless)  # compile, build levels
    benchmark.extra_info["samples"] = N_LOOKUPS
    benchmark.pedantic(lambda: sample_cube(cube, sampler, d, dx, dy, seamless=seamless), rounds=3, iterations=1)


@pytest.mark.parametrize("env_size", [16, 32, 64])
@pytest.mark.parametrize("method", ["brute", "sh"])
def test_irradiance_build(benchmark, env_size, method):
    env = sky_cube(env_size, supersample=1)
    irradiance_map(env, 4, method)  # compile
    benchmark.extra_info["env_texels"] = 6 * env_size**2
    benchmark.extra_info["normals"] = 6 * 16**2
    benchmark.pedantic(lambda: irradiance_map(env, 16, method), rounds=3, iterations=1)


def test_sh_projection(benchmark):
    env = sky_cube(128, supersample=1)
    sh9(env)
    benchmark.pedantic(lambda: sh9(env), rounds=3, iterations=1)
