"""pytest-benchmark: the stages under every lookup, one at a time.

Mip building (box and Lanczos), a textureGrad lookup (λ in the kernel), footprints, a scene's ray cast and its ground
truth (fused kernel and the integrated NumPy path), on workloads small enough to repeat:
``pytest bench/bench_stages.py --benchmark-only``.
"""

import numpy as np
import pytest

import sampling
from sampling.mipmap import MipChain

RNG = np.random.default_rng(0)
LEVEL0 = RNG.random((1024, 1024, 4), dtype=np.float32)
N = 1 << 20
DX = (RNG.normal(size=(N, 2)) / 512).astype(np.float32)
DY = (RNG.normal(size=(N, 2)) / 512).astype(np.float32)


@pytest.mark.parametrize("filter_name", ["box", "lanczos"])
def test_mip_chain_build(benchmark, filter_name):
    def build():
        chain = MipChain(LEVEL0, filter_name)
        chain.ensure(chain.num_levels - 1)

    benchmark.pedantic(build, rounds=3, iterations=1)


def test_gradient_lookup_nearest_mipmap(benchmark):
    tex = sampling.Texture(LEVEL0)
    uv = RNG.random((N, 2)).astype(np.float32)
    s = sampling.Sampler(min_filter="nearest_mipmap_nearest", mag_filter="nearest")
    sampling.sample(tex, s, uv, DX, DY)
    benchmark.pedantic(lambda: sampling.sample(tex, s, uv, DX, DY), rounds=5, iterations=1)


def test_footprint(benchmark):
    tex = sampling.Texture(LEVEL0)
    sampling.footprint(tex, DX, DY)
    benchmark.pedantic(lambda: sampling.footprint(tex, DX, DY), rounds=5, iterations=1)


def test_scene_raycast(benchmark):
    from sampling.scene import cast_rays
    from sampling.scene.render import resolve_scene

    scene = resolve_scene("default").with_resolution(640, 480)
    cast_rays(scene)
    benchmark.pedantic(lambda: cast_rays(scene), rounds=5, iterations=1)


def test_scene_ground_truth_integrated(benchmark):
    from sampling.report.truth import integrated_truth
    from sampling.scene import render

    base = render("plane", filter="bilinear", size=(48, 32))
    benchmark.pedantic(lambda: integrated_truth(base, max_strata=32), rounds=1, iterations=1)


def test_scene_ground_truth_fused(benchmark):
    from sampling.report.truth import TruthSettings, scene_truths
    from sampling.scene import render

    base = render("plane", filter="bilinear", size=(48, 32))
    settings = TruthSettings(max_strata=32)
    scene_truths(base, settings, cache=False)
    benchmark.pedantic(lambda: scene_truths(base, settings, cache=False), rounds=3, iterations=1)
