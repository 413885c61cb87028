"""The documented limits of 'within [min, max]' under float32: a few ulp above, and overflow only at FLT_MAX."""

import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture

FLT_MAX = np.finfo(np.float32).max


@pytest.mark.parametrize("min_filter", ["linear", "linear_mipmap_linear", "nearest_mipmap_linear"])
def test_constant_texture_overshoots_by_at_most_the_bound(min_filter):
    """Weights rounded to float32 sum to 1 ± a few u: the constant comes back within 8 ulp, often not exactly."""
    c = np.float32(0.7)
    tex = Texture(np.full((16, 16), c, np.float32))
    rng = np.random.default_rng(0)
    uv = rng.uniform(-2, 3, (20000, 2)).astype(np.float32)
    got = sampling.sample(tex, Sampler(min_filter=min_filter), uv, lod=rng.uniform(-1, 5, 20000).astype(np.float32))
    ulps = np.abs(got.astype(np.float64) - c) / np.spacing(c)
    assert ulps.max() <= 8
    assert (got != c).mean() > 0.01  # not exact: a clamp to the taps' range would be needed for that


def test_flt_max_texels_stay_finite_at_most_8_ulp_below_it():
    """Finite in, finite out holds for |texel| <= FLT_MAX − 8 ulp; at FLT_MAX itself bilinear may round to inf."""
    rng = np.random.default_rng(1)
    uv = rng.random((20000, 2)).astype(np.float32)
    safe = np.float32(float(FLT_MAX) - 8 * 2.0**104)  # 2^104: the spacing of float32 just below FLT_MAX
    for value, finite in ((safe, True), (-safe, True), (FLT_MAX, False)):
        got = sampling.sample(Texture(np.full((4, 4), value, np.float32)), Sampler(min_filter="linear"), uv)
        assert np.isfinite(got).all() == finite, value
