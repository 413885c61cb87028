"""λ at its edges: derivatives from 0 through denormals to 1e30, λ at k + 1/2 ± 1 ulp, bias ±1000, clamps."""

import glref
import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture
from sampling.mipmap import level_sizes


def random_levels(seed, w, h, c=1):
    rng = np.random.default_rng(seed)
    levels = [rng.random((lh, lw, c)).astype(np.float32) for lw, lh in level_sizes(w, h)]
    return Texture(levels[0], mip_levels=levels[1:]), levels


@pytest.mark.parametrize("magnitude", [1e-45, 1e-40, 1e-30, 1e-20, 1e-10, 1.0, 1e10, 1e20, 1e30, 1e35])
def test_lambda_from_extreme_derivatives_matches_float64_gl(magnitude):
    """ρ's squares overflowed float32 above ~1e19 texels (λ = max_lod) and underflowed below ~1e-19 (min_lod)."""
    rng = np.random.default_rng(int(-np.log10(magnitude) * 10) + 500)
    tex, _ = random_levels(1, 64, 32)
    n = 500
    ang = rng.uniform(0, 2 * np.pi, (2, n))
    d = (np.stack([np.cos(ang), np.sin(ang)], -1) * magnitude * rng.uniform(1, 2, (2, n, 1))).astype(np.float32)
    _, st = sampling.sample(tex, Sampler(), rng.random((n, 2)), d[0], d[1], stats=True)
    want = glref.final_lambda(glref.lam_from_grads(d[0], d[1], 64, 32), 0.0, -1000.0, 1000.0)
    rho_min = np.float64(magnitude) * 32
    if rho_min >= 2.0**-126:  # ρ a normal float32: λ within 2 ulp of max(|λ|, 1)
        tol = 2 * np.spacing(np.maximum(np.abs(want), 1.0).astype(np.float32))
    else:  # denormal ρ keeps fewer bits: |Δλ| <= log2(1 + 2^-150 / ρ) (docs/stability.md)
        tol = np.log2(1 + 2.0**-150 / rho_min) + 2 * np.spacing(np.float32(np.abs(want).max()))
    assert np.isfinite(st.lod).all()
    np.testing.assert_array_less(np.abs(st.lod - want), tol)


def test_rho_beyond_float32_gives_max_lod_and_the_last_level():
    """Documented defined result: ρ >= 2^128 rounds to inf in float32, so λ = max_lod; the colour is the last level.

    (Each component times the size stays below FLT_MAX, or the boundary rejects it; ρ = √2·that does not.)
    """
    tex, levels = random_levels(2, 64, 64)
    d = np.array([[3.3e38 / 64, 3.3e38 / 64]], np.float32)
    c, st = sampling.sample(tex, Sampler(max_lod=50.0), [[0.3, 0.3]], d, d, stats=True)
    assert st.lod[0] == 50.0
    np.testing.assert_allclose(c[0], levels[-1][0, 0], rtol=1e-6)
    c64 = sampling.sample(tex, Sampler(max_lod=50.0), [[0.3, 0.3]], d, d, precision="float64")
    np.testing.assert_allclose(c, c64, rtol=1e-6)


def ulp_neighbours(x):
    x = np.asarray(x, np.float32)
    return np.concatenate([x, np.nextafter(x, np.float32(-np.inf)), np.nextafter(x, np.float32(np.inf))])


@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("min_filter", ["nearest_mipmap_nearest", "linear_mipmap_nearest"])
def test_nearest_level_at_half_integers_and_their_neighbours(min_filter, precision):
    """d = ceil(λ + 1/2) − 1 exactly: float32 λ + 1/2 used to tie to the power of two (1.5 + 1 ulp → level 1)."""
    tex, levels = random_levels(3, 64, 64)
    q = len(levels) - 1
    k = np.arange(-1, q + 2, dtype=np.float32)
    lam = np.tile(ulp_neighbours(np.concatenate([k, k + 0.5])), 20)
    rng = np.random.default_rng(4)
    uv = rng.uniform(-1, 2, (lam.size, 2)).astype(np.float32)
    mag = "linear" if min_filter.startswith("linear") else "nearest"
    got = sampling.sample(tex, Sampler(min_filter=min_filter, mag_filter=mag), uv, lod=lam, precision=precision)
    want = glref.gl_sample(levels, uv, lam.astype(np.float64), min_filter, mag)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 if precision == "float32" else 1e-12)


@pytest.mark.parametrize("bias", [1000.0, -1000.0, 16.0, -16.0, 15.75])
def test_bias_is_clamped_to_max_texture_lod_bias(bias):
    tex, levels = random_levels(5, 32, 32)
    lam = np.array([-3.0, 0.0, 0.5, 2.0, 5.0], np.float32)
    uv = np.random.default_rng(6).random((5, 2)).astype(np.float32)
    got, st = sampling.sample(tex, Sampler(lod_bias=bias), uv, lod=lam, stats=True)
    want_lam = lam + np.float32(np.clip(bias, -16, 16))
    np.testing.assert_array_equal(st.lod, want_lam)
    np.testing.assert_allclose(got, glref.gl_sample(levels, uv, want_lam.astype(np.float64), "linear_mipmap_linear"),
                               rtol=0, atol=1e-6)  # fmt: skip


@pytest.mark.parametrize("min_filter", ["nearest_mipmap_nearest", "linear_mipmap_linear"])
@pytest.mark.parametrize("clamp", [0.0, 0.5, 1.0, 2.5, 5.0, 6.0])
def test_lambda_at_min_lod_and_max_lod(min_filter, clamp):
    """min_lod = max_lod pins λ; λ exactly at the clamp chooses the same level as the unclamped λ would."""
    tex, levels = random_levels(7, 32, 32)
    lam = ulp_neighbours([clamp, clamp - 3, clamp + 3])
    uv = np.random.default_rng(8).random((lam.size, 2)).astype(np.float32)
    mag = "linear" if min_filter.startswith("linear") else "nearest"
    for kw in ({"min_lod": clamp, "max_lod": clamp}, {"max_lod": clamp}, {"min_lod": clamp}):
        got, st = sampling.sample(tex, Sampler(min_filter=min_filter, mag_filter=mag, **kw), uv, lod=lam, stats=True)
        want_lam = glref.final_lambda(lam.astype(np.float64), 0.0, kw.get("min_lod", -1000), kw.get("max_lod", 1000))
        np.testing.assert_array_equal(st.lod, want_lam.astype(np.float32))
        np.testing.assert_allclose(got, glref.gl_sample(levels, uv, want_lam, min_filter, mag), rtol=0, atol=1e-6)
