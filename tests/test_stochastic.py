"""Stochastic texture filtering: unbiased against the deterministic filters, 1/spp variance, reproducible.

The B-spline and Gaussian references are float64 NumPy from the filters' formulas (docs/filters.md),
independent of the kernels; bilinear and EWA are checked against texsim's deterministic lookups,
which tests/test_sample.py and tests/test_ewa.py check against their own references.
"""

import math

import numpy as np
import pytest

from sampling import CubeMap, Sampler, Texture, sample, sample_cube
from sampling.bluenoise import blue_noise_mask, check_mask

SEEDS = 1024
# Many lookups per launch cost little (one launch per seed either way) and give assert_unbiased's
# Σ z² its power: with 512 lookups x 3 channels a λ offset of 0.05 adds ~3 standard errors of the sum.
N = 512
SIZE = 16


@pytest.fixture(scope="module")
def texture() -> Texture:
    return Texture(np.random.default_rng(7).random((SIZE, SIZE, 3)).astype(np.float32))


@pytest.fixture(scope="module")
def lookups():
    """Random uv, derivatives reaching λ in about (−1, 3), and the explicit λ of the same range."""
    rng = np.random.default_rng(11)
    uv = rng.random((N, 2))
    scale = 2.0 ** rng.uniform(-1.0, 3.0, N) / SIZE
    angle = rng.uniform(0, 2 * np.pi, N)
    dx = np.stack([np.cos(angle), np.sin(angle)], -1) * scale[:, None]
    dy = np.stack([-np.sin(angle), np.cos(angle)], -1) * (scale * rng.uniform(0.3, 1.0, N))[:, None]
    lam = rng.uniform(-0.5, 2.7, N)
    return uv, dx, dy, lam


def seed_runs(fn, seeds: int = SEEDS) -> np.ndarray:
    """(seeds, ...) results of ``fn(seed)``; every element must have been written (outputs are poisoned)."""
    runs = np.stack([fn(seed) for seed in range(seeds)])
    assert np.all(np.isfinite(runs))
    return runs


def assert_unbiased(runs: np.ndarray, expected: np.ndarray) -> None:
    """The mean over seeds is ``expected``: per sample and channel within 5 standard errors, and
    all together, Σ z² (z = (mean − expected)/se, ~χ² with n degrees of freedom when unbiased)
    within n + 5·√(2n).

    The sum is what catches a small bias shared by many samples (a λ off by 0.05 moves each mean
    by ~0.5-1.5 standard errors at 1024 seeds, which no single sample shows at 5).
    """
    mean = runs.mean(axis=0)
    se = runs.std(axis=0, ddof=1) / math.sqrt(runs.shape[0])
    err = np.abs(mean - expected)
    live = se > 0  # constant elements (one texel whatever the draw) must be exact instead
    # An element whose draws nearly always pick one texel has its standard error estimated from the
    # few draws that did not, often far too small: floor it at a fifth of the median.
    se = np.maximum(se, 0.2 * np.median(se[live])) if live.any() else se
    z = err / (se + 1e-12)
    assert np.all(err[~live] <= 1e-6), f"{int(np.sum(err[~live] > 1e-6))} noiseless samples off the filter"
    assert np.all(err <= 5.0 * se + 1e-6), f"worst |mean - filter| = {np.max(z):.2f} standard errors"
    n = int(live.sum())
    chi2 = float(np.sum(z[live] ** 2))
    bound = n + 5.0 * math.sqrt(2.0 * n)
    assert chi2 <= bound, f"Σ z² = {chi2:.1f} over {n} samples (bound {bound:.1f})"


# ---- float64 NumPy references (the filters' formulas, repeat wrap) -----------------------------------


def bspline_weights(a: np.ndarray) -> np.ndarray:
    """The cubic B-spline weights of texels ⌊x⌋ − 1 .. ⌊x⌋ + 2 at fraction a, (n, 4)."""
    return np.stack([(1 - a) ** 3, 3 * a**3 - 6 * a**2 + 4, -3 * a**3 + 3 * a**2 + 3 * a + 1, a**3], -1) / 6.0


def gaussian_weights(x: np.ndarray, sigma: float, offsets: np.ndarray) -> np.ndarray:
    """Mass of N(x, σ²) over each texel cell [i − ½, i + ½), i = ⌊x⌋ + offsets, (n, len(offsets))."""
    from math import erf

    phi = np.vectorize(lambda z: 0.5 * (1.0 + erf(z / math.sqrt(2.0))))
    i = np.floor(x)[:, None] + offsets[None, :]
    return phi((i + 0.5 - x[:, None]) / sigma) - phi((i - 0.5 - x[:, None]) / sigma)


def separable_level(level: np.ndarray, uv: np.ndarray, weights_fn, offsets: np.ndarray) -> np.ndarray:
    """Σ w_u(i) w_v(j) τ[j, i] at one level (repeat wrap), texel centres at (i + ½)/w."""
    h, w = level.shape[:2]
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    wu, wv = weights_fn(x), weights_fn(y)
    iu = (np.floor(x)[:, None].astype(int) + offsets[None, :]) % w
    jv = (np.floor(y)[:, None].astype(int) + offsets[None, :]) % h
    lv = level.astype(np.float64)
    out = np.zeros((len(uv), level.shape[2]))
    for a in range(len(offsets)):
        for b in range(len(offsets)):
            out += (wu[:, a] * wv[:, b])[:, None] * lv[jv[:, b], iu[:, a]]
    return out


def trilinear_mix(texture: Texture, uv: np.ndarray, lam: np.ndarray, level_fn) -> np.ndarray:
    """GL's two-level blend of ``level_fn(level, uv)`` at λ (level 0 when λ <= 0)."""
    chain = texture.mipmaps()
    q = chain.num_levels - 1
    out = np.zeros((len(uv), 3))
    for n, l in enumerate(lam):
        if l <= 0:
            out[n] = level_fn(chain.level(0), uv[n : n + 1])[0]
            continue
        d = min(int(np.floor(l)), q)
        f = 0.0 if l >= q else l - d
        c = level_fn(chain.level(d), uv[n : n + 1])[0]
        if f > 0:
            c = (1 - f) * c + f * level_fn(chain.level(d + 1), uv[n : n + 1])[0]
        out[n] = c
    return out


def bspline_reference(texture, uv, lam):
    offsets = np.arange(-1, 3)
    weights = lambda x: bspline_weights(x - np.floor(x))  # noqa: E731
    return trilinear_mix(texture, uv, lam, lambda lv, p: separable_level(lv, p, weights, offsets))


def gaussian_reference(texture, uv, lam, sigma):
    k = int(np.ceil(6 * sigma)) + 2
    offsets = np.arange(-k, k + 2)
    weights = lambda x: gaussian_weights(x, sigma, offsets)  # noqa: E731
    return trilinear_mix(texture, uv, lam, lambda lv, p: separable_level(lv, p, weights, offsets))


def test_references_are_normalised():
    a = np.random.default_rng(0).random(50)
    np.testing.assert_allclose(bspline_weights(a).sum(-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(gaussian_weights(a * 7, 0.8, np.arange(-8, 10)).sum(-1), 1.0, atol=1e-12)


# ---- unbiased: the 1-spp mean over 1024 seeds is the deterministic filter --------------------------------


@pytest.mark.parametrize("stochastic_lod", [False, True])
def test_bilinear_matches_trilinear(texture, lookups, stochastic_lod):
    uv, dx, dy, _ = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bilinear", stochastic_lod=stochastic_lod)
    runs = seed_runs(lambda seed: sample(texture, s, uv, dx, dy, seed=seed))
    assert_unbiased(runs, sample(texture, Sampler(min_filter="linear_mipmap_linear"), uv, dx, dy, precision="float64"))


def test_bilinear_matches_bilinear_level0(texture, lookups):
    uv, _, _, lam = lookups
    s = Sampler(min_filter="linear", stochastic="bilinear")
    runs = seed_runs(lambda seed: sample(texture, s, uv, lod=lam, seed=seed))
    assert_unbiased(runs, sample(texture, Sampler(min_filter="linear"), uv, lod=lam, precision="float64"))


@pytest.mark.parametrize("stochastic_lod", [False, True])
def test_bspline_matches_numpy(texture, lookups, stochastic_lod):
    uv, _, _, lam = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bspline", stochastic_lod=stochastic_lod)
    runs = seed_runs(lambda seed: sample(texture, s, uv, lod=lam, seed=seed))
    assert_unbiased(runs, bspline_reference(texture, uv, lam))


@pytest.mark.parametrize("kind", ["bilinear", "bspline"])
def test_assert_unbiased_fails_an_estimator_off_by_a_lod_of_005(texture, lookups, kind):
    """The check has teeth: an estimator converging to the filter at λ + 0.05 fails it."""
    uv, _, _, lam = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic=kind)
    runs = seed_runs(lambda seed: sample(texture, s, uv, lod=lam + 0.05, seed=seed))
    if kind == "bspline":
        expected = bspline_reference(texture, uv, lam)
    else:
        expected = sample(texture, Sampler(min_filter="linear_mipmap_linear"), uv, lod=lam, precision="float64")
    with pytest.raises(AssertionError, match="standard errors|z²|noiseless"):
        assert_unbiased(runs, expected)


def test_bspline_reference_is_texsims_deterministic_bspline(texture, lookups):
    """The stochastic estimator's NumPy reference and texsim's bspline_mipmap_linear agree (two independent codes)."""
    uv, _, _, lam = lookups
    bspline = Sampler(min_filter="bspline_mipmap_linear", mag_filter="bspline")
    np.testing.assert_allclose(sample(texture, bspline, uv, lod=lam, precision="float64"),
                               bspline_reference(texture, uv, lam), atol=1e-12)  # fmt: skip


@pytest.mark.parametrize("sigma", [0.5, 1.3])
def test_gaussian_matches_numpy(texture, lookups, sigma):
    uv, _, _, lam = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="gaussian", stochastic_sigma=sigma)
    runs = seed_runs(lambda seed: sample(texture, s, uv, lod=lam, seed=seed))
    assert_unbiased(runs, gaussian_reference(texture, uv, lam, sigma))


@pytest.mark.parametrize("stochastic_lod", [False, True])
def test_ewa_matches_ewa(texture, lookups, stochastic_lod):
    uv, dx, dy, _ = lookups
    dx = dx * np.array([3.0, 1.0])  # eccentric, rotated ellipses
    s = Sampler(stochastic="ewa", max_anisotropy=8, stochastic_lod=stochastic_lod)
    runs = seed_runs(lambda seed: sample(texture, s, uv, dx, dy, seed=seed))
    expected = sample(texture, Sampler(min_filter="ewa", max_anisotropy=8), uv, dx, dy, precision="float64")
    assert_unbiased(runs, expected)


def test_blue_noise_is_unbiased(texture, lookups):
    uv, dx, dy, _ = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bilinear")
    grid = uv.reshape(16, 32, 2)
    runs = seed_runs(lambda seed: sample(texture, s, grid, dx.reshape(16, 32, 2), dy.reshape(16, 32, 2), seed=seed,
                                         noise="blue"))  # fmt: skip
    trilinear = Sampler(min_filter="linear_mipmap_linear")
    expected = sample(texture, trilinear, grid, dx.reshape(16, 32, 2), dy.reshape(16, 32, 2), precision="float64")
    assert_unbiased(runs, expected)


def _cube_lookups(rng, n):
    """Directions on +Z with t in [0.3, 0.7] (off-face draws cross an edge, never a corner), λ <= 2."""
    s = rng.uniform(0.0, 1.0, n)
    t = rng.uniform(0.3, 0.7, n)
    d = np.stack([2 * s - 1, -(2 * t - 1), np.ones(n)], -1)
    return d, rng.uniform(-0.5, 2.0, n)


@pytest.fixture(scope="module")
def cube() -> CubeMap:
    rng = np.random.default_rng(5)
    return CubeMap([rng.random((8, 8, 3)).astype(np.float32) for _ in range(6)])


def test_cube_bilinear_matches_trilinear(cube):
    d, lam = _cube_lookups(np.random.default_rng(3), N)
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bilinear", stochastic_lod=True)
    runs = seed_runs(lambda seed: sample_cube(cube, s, d, lod=lam, seed=seed))
    trilinear = Sampler(min_filter="linear_mipmap_linear")
    assert_unbiased(runs, sample_cube(cube, trilinear, d, lod=lam, precision="float64"))


def test_cube_ewa_matches_ewa(cube):
    rng = np.random.default_rng(4)
    d, _ = _cube_lookups(rng, N)
    ddx = np.stack([rng.uniform(0.05, 0.3, N), np.zeros(N), np.zeros(N)], -1)
    ddy = np.stack([np.zeros(N), rng.uniform(0.02, 0.1, N), np.zeros(N)], -1)
    s = Sampler(stochastic="ewa", max_anisotropy=8)
    runs = seed_runs(lambda seed: sample_cube(cube, s, d, ddx, ddy, seed=seed), 512)
    ewa = Sampler(min_filter="ewa", max_anisotropy=8)
    assert_unbiased(runs, sample_cube(cube, ewa, d, ddx, ddy, precision="float64"))


# ---- variance, reproducibility, cost ---------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["bilinear", "bspline", "gaussian", "ewa"])
def test_mse_falls_as_one_over_spp(texture, lookups, kind):
    uv, dx, dy, _ = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic=kind, stochastic_lod=True,
                max_anisotropy=8 if kind == "ewa" else 1)
    exact = sample(texture, s, uv, dx, dy, seed=0, spp=4096, precision="float64")  # the mean to ~1.5 %
    mse = []
    for spp in (1, 16):
        runs = seed_runs(lambda seed, spp=spp: sample(texture, s, uv, dx, dy, seed=seed, spp=spp), 192)
        mse.append(np.mean((runs - exact) ** 2))
    assert 16 / 1.3 <= mse[0] / mse[1] <= 16 * 1.3, f"MSE(1) / MSE(16) = {mse[0] / mse[1]:.2f}"


@pytest.mark.parametrize("stochastic_lod", [False, True])
def test_blue_noise_converges_at_least_as_one_over_spp(texture, stochastic_lod):
    """Each pixel's blue-noise sequence over k must converge to the filter, not to a per-seed offset."""
    rng = np.random.default_rng(2)
    uv = rng.random((16, 16, 2))
    lam = rng.uniform(0.2, 2.5, (16, 16))
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bilinear", stochastic_lod=stochastic_lod)
    exact = sample(texture, Sampler(min_filter="linear_mipmap_linear"), uv, lod=lam, precision="float64")
    mse = {}
    for spp in (1, 64):
        runs = seed_runs(lambda seed, spp=spp: sample(texture, s, uv, lod=lam, seed=seed, spp=spp, noise="blue"), 16)
        mse[spp] = np.mean((runs - exact) ** 2)
    assert mse[1] / mse[64] >= 64 / 1.3, f"MSE(1) / MSE(64) = {mse[1] / mse[64]:.1f}"


@pytest.mark.parametrize("noise", ["white", "blue"])
def test_independent_of_thread_count(texture, monkeypatch, noise):
    rng = np.random.default_rng(1)
    uv = rng.random((64, 128, 2))  # 8192 samples: two tiles of parallel_launch
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bspline", stochastic_lod=True)
    results = []
    for threads in ("1", "2"):
        monkeypatch.setenv("TEXSIM_THREADS", threads)
        results.append(sample(texture, s, uv, lod=1.4, seed=9, spp=2, noise=noise))
    np.testing.assert_array_equal(results[0], results[1])
    again = sample(texture, s, uv, lod=1.4, seed=10, spp=2, noise=noise)
    assert np.mean(again != results[1]) > 0.5  # a different seed, different draws


@pytest.mark.parametrize("stochastic_lod", [False, True])
def test_stats_count_one_texel_per_level_per_estimate(texture, lookups, stochastic_lod):
    uv, dx, dy, _ = lookups
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="gaussian", stochastic_lod=stochastic_lod)
    colours, st = sample(texture, s, uv, dx, dy, seed=2, spp=8, stats=True)
    _, gl = sample(texture, Sampler(min_filter="linear_mipmap_linear"), uv, dx, dy, stats=True)
    np.testing.assert_array_equal(st.probes, 8)
    np.testing.assert_allclose(st.lod, gl.lod)
    if stochastic_lod:
        np.testing.assert_array_equal(st.texels, 8)
        assert np.all(st.levels <= gl.levels) and np.all(st.levels >= 1)
    else:
        np.testing.assert_array_equal(st.texels, 8 * gl.levels)
        np.testing.assert_array_equal(st.levels, gl.levels)
    assert np.all(np.isfinite(colours))


def test_float32_matches_float64(texture, lookups):
    uv, dx, dy, _ = lookups
    s = Sampler(stochastic="ewa", max_anisotropy=8)
    c32 = sample(texture, s, uv, dx, dy, seed=4, spp=16)
    c64 = sample(texture, s, uv, dx, dy, seed=4, spp=16, precision="float64")
    # The same random numbers: a sample differs only where a draw sits within rounding of a threshold.
    close = np.all(np.abs(c32 - c64) < 1e-5, axis=-1)
    assert close.mean() >= 0.9


def test_cube_zero_direction_reads_nothing(cube):
    s = Sampler(min_filter="linear_mipmap_linear", stochastic="bilinear", stochastic_lod=False)
    c, st = sample_cube(cube, s, np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), lod=0.5, seed=1, spp=3, stats=True)
    np.testing.assert_array_equal(c[0], 0.0)
    assert st.texels.tolist() == [0, 6] and st.probes.tolist() == [0, 3]


# ---- bad input ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"seed": -1}, "seed"), ({"seed": 2**31}, "seed"), ({"seed": 1.5}, "seed"), ({"seed": True}, "seed"),
     ({"spp": 0}, "spp"), ({"spp": 4097}, "spp"), ({"spp": 2.0}, "spp"), ({"noise": "pink"}, "noise"),
     ({"noise": np.full((4, 4), 2.0)}, "noise"), ({"noise": np.zeros((4, 5))}, "noise")],
)  # fmt: skip
def test_bad_arguments_named(texture, kwargs, name):
    s = Sampler(stochastic="bilinear")
    with pytest.raises(ValueError, match=f"^{name}:"):
        sample(texture, s, np.zeros((2, 2)), **kwargs)


@pytest.mark.parametrize("kwargs", [{"seed": 1}, {"spp": 4}, {"noise": "blue"}])
def test_deterministic_sampler_rejects_stochastic_arguments(texture, kwargs):
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=f"^{name}:"):
        sample(texture, Sampler(), np.zeros((2, 2)), **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"stochastic": "box"}, "stochastic"), ({"stochastic": "ewa", "profile": "llvmpipe"}, "stochastic"),
     ({"stochastic": "bilinear", "min_filter": "sat"}, "stochastic"), ({"stochastic_lod": "yes"}, "stochastic_lod"),
     ({"stochastic_sigma": 0.0}, "stochastic_sigma"), ({"stochastic_sigma": float("nan")}, "stochastic_sigma")],
)  # fmt: skip
def test_bad_sampler_fields_named(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name}:"):
        Sampler(**kwargs)


def test_ewa_needs_derivatives(texture):
    with pytest.raises(ValueError, match="^duv_dx:"):
        sample(texture, Sampler(stochastic="ewa"), np.zeros((2, 2)), seed=1)


def test_blue_noise_mask_is_a_permutation_with_little_low_frequency_energy():
    m = blue_noise_mask(32)
    np.testing.assert_array_equal(np.sort(m.ravel()), (np.arange(32 * 32) + 0.5) / (32 * 32))
    f = np.fft.fftfreq(32)
    r = np.hypot(*np.meshgrid(f, f))
    spectrum = np.abs(np.fft.fft2((m < 0.25) - 0.25)) ** 2
    assert spectrum[(r > 0) & (r < 0.12)].mean() < 0.25 * spectrum[r > 0.3].mean()
    with pytest.raises(ValueError, match="^size:"):
        blue_noise_mask(3)
    with pytest.raises(ValueError, match="^noise:"):
        check_mask(np.array([[np.nan]]))


@pytest.mark.parametrize("kind", ["bilinear", "bspline", "gaussian", "ewa"])
def test_stress_inputs_stay_in_bounds_and_in_range(texture, kind):
    """Huge coordinates and footprints, zero and degenerate derivatives: finite texel values, no stray reads."""
    uv = np.array([[1e6, -3e5], [0.5, 0.5], [-1e-30, 1.0], [0.25, 0.75]])
    dx = np.array([[1e4, 0.0], [0.0, 0.0], [1e-3, 1e-3], [3e3, 2e3]])
    dy = np.array([[0.0, 1e4], [0.0, 0.0], [1e-3, 1e-3], [0.0, 1e-9]])
    s = Sampler(stochastic=kind, max_anisotropy=64 if kind == "ewa" else 1, wrap_u="clamp_to_border",
                wrap_v="mirrored_repeat", stochastic_sigma=3.0)  # fmt: skip
    c, st = sample(texture, s, uv, dx, dy, seed=5, spp=8, stats=True)
    assert np.all(np.isfinite(c)) and np.all(c >= 0.0) and np.all(c <= 1.0)
    assert np.all(st.texels >= 8) and np.all(st.texels <= 16)


def test_masks_load_from_npy_and_png(tmp_path):
    import imageio.v3 as iio

    from sampling.bluenoise import load_mask

    m = blue_noise_mask(16)
    np.save(tmp_path / "m.npy", m)
    np.testing.assert_array_equal(load_mask(tmp_path / "m.npy"), m)
    ranks = np.round(m * 256 - 0.5).astype(np.uint8)  # the 256 ranks as 8-bit grey levels
    iio.imwrite(tmp_path / "m.png", ranks)
    np.testing.assert_allclose(load_mask(tmp_path / "m.png"), m, atol=1e-12)
    with pytest.raises(ValueError, match="^path:"):
        load_mask(tmp_path / "missing.npy")
