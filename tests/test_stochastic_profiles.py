"""Stochastic lookups under a profile: the LOD pre-pass knobs apply, the fixed-point ones stay exact (warned)."""

import numpy as np
import pytest
from test_profiles import random_grads, ref_lambda
from test_stochastic import assert_unbiased

from sampling import Profile, Sampler, Texture, profile, sample

LOD_KNOBS = Profile(rho="max_abs", log2="table", lod_bias_bits=8)


@pytest.fixture(scope="module")
def lookups():
    rng = np.random.default_rng(170)
    tex = Texture(rng.random((32, 32, 3)).astype(np.float32))
    dx, dy = random_grads(rng, 300, size=32)
    return tex, rng.random((300, 2)), dx, dy


@pytest.mark.parametrize("kind", ["bilinear", "bspline", "gaussian"])
def test_stochastic_lod_follows_the_profiles_lod_knobs(lookups, kind):
    tex, uv, dx, dy = lookups
    s = Sampler(stochastic=kind, lod_bias=0.3, profile=LOD_KNOBS)
    _, st = sample(tex, s, uv, dx, dy, seed=3, stats=True, precision="float64")
    lam = ref_lambda(dx, dy, 32.0, "max_abs", "table") + 77 / 256  # the bias in 1/256 steps
    np.testing.assert_allclose(st.lod, lam, atol=2e-6)  # the lod stat is float32


SEEDS, SPP = 64, 32  # 64 independent means of 32 estimates: a standard error per lookup for assert_unbiased


@pytest.fixture(scope="module")
def profile_runs(lookups):
    tex, uv, dx, dy = lookups
    s = Sampler(stochastic="bilinear", lod_bias=0.3, profile=LOD_KNOBS)
    return np.stack([sample(tex, s, uv, dx, dy, seed=seed, spp=SPP) for seed in range(SEEDS)])


def test_stochastic_mean_is_the_profiles_deterministic_filter(lookups, profile_runs):
    tex, uv, dx, dy = lookups
    want = sample(tex, Sampler(lod_bias=0.3, profile=LOD_KNOBS), uv, dx, dy, precision="float64")  # at the profile's λ
    assert_unbiased(profile_runs, want)


@pytest.mark.parametrize("knob", [{"rho": "exact"}, {"lod_bias": 0.35}])
def test_an_ignored_knob_or_a_lod_offset_would_fail(lookups, profile_runs, knob):
    """The check has teeth: the filter with the ρ knob off (what a stochastic path ignoring it would
    converge to), or at a λ 0.05 higher, is not what the estimator converges to. (log2="table" and
    the bias's 1/256 steps move λ by under 0.004 here: no test of 64 x 32 draws can see them.)"""
    tex, uv, dx, dy = lookups
    bias = knob.pop("lod_bias", 0.3)
    other = sample(tex, Sampler(lod_bias=bias, profile=LOD_KNOBS.replace(**knob)), uv, dx, dy, precision="float64")
    with pytest.raises(AssertionError, match="standard errors|z²"):
        assert_unbiased(profile_runs, other)


def test_fixed_point_knobs_stay_exact_with_a_warning(lookups):
    tex, uv, dx, dy = lookups
    with pytest.warns(RuntimeWarning, match="weight_bits.*stay exact"), pytest.warns(RuntimeWarning, match="per_quad"):
        hw8 = sample(tex, Sampler(stochastic="bilinear", profile="hw8"), uv, dx, dy, seed=7)
    lod_only = profile("hw8", weight_bits=0, mip_fraction_bits=0, output_bits=0)
    with pytest.warns(RuntimeWarning, match="per_quad_lod"):  # a flat list of samples has no quads
        flat = sample(tex, Sampler(stochastic="bilinear", profile=lod_only), uv, dx, dy, seed=7)
    np.testing.assert_array_equal(hw8, flat)
