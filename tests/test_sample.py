"""sample() against the independent float64 GL model in glref.py, on fresh seeded random inputs."""

import zlib

import glref
import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture

MIN_FILTERS = [
    "nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest",
    "nearest_mipmap_linear", "linear_mipmap_linear",
]  # fmt: skip
WRAPS = ["repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge"]
SIZES = [(1, 1), (1, 7), (7, 1), (37, 23), (64, 64), (256, 256)]
BORDER = (0.25, -1.0, 2.0, 0.5)
TOL32 = 1e-5  # float32 kernel against the float64 model on the same float32 inputs


def random_texture(rng, w, h, c=4):
    """A texture with independent random data on every level, so a wrong level cannot pass."""
    sizes = sampling.mipmap.level_sizes(w, h)
    levels = [rng.random((lh, lw, c)).astype(np.float32) for lw, lh in sizes]
    return Texture(levels[0], mip_levels=levels[1:]), levels


def dyadic_lods(rng, n, q):
    """λbase from −3 to past the last level: random multiples of 1/64, exact integers and k + 1/2."""
    lam = rng.integers(-3 * 64, (q + 3) * 64, n) / 64.0
    k = rng.integers(-3, q + 3, n)
    lam[: n // 4] = k[: n // 4]
    lam[n // 4 : n // 2] = k[n // 4 : n // 2] + 0.5
    return lam.astype(np.float32)


def mag_for(min_filter):
    return "linear" if min_filter.startswith("linear") else "nearest"


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
@pytest.mark.parametrize("wrap", WRAPS)
@pytest.mark.parametrize("min_filter", MIN_FILTERS)
def test_explicit_lod_matches_gl_model(size, wrap, min_filter, device):
    rng = np.random.default_rng(zlib.crc32(repr((size, wrap, min_filter)).encode()))
    tex, levels = random_texture(rng, *size)
    n = 600
    uv = rng.uniform(-3.0, 4.0, (n, 2)).astype(np.float32)
    uv[:50] = (rng.integers(-40, 40, (50, 2)) / 8.0).astype(np.float32)  # texel edges and centres
    lam = dyadic_lods(rng, n, len(levels) - 1)
    s = Sampler(min_filter=min_filter, mag_filter=mag_for(min_filter), wrap_u=wrap, wrap_v=wrap,
                border_color=BORDER, lod_bias=0.25)  # fmt: skip
    got, st = sampling.sample(tex, s, uv, lod=lam, stats=True, device=device)
    assert not np.isnan(got).any()
    lam_final = glref.final_lambda(lam.astype(np.float64), 0.25, -1000, 1000)
    want = glref.gl_sample(levels, uv, lam_final, min_filter, mag_for(min_filter), wrap, wrap, BORDER)
    np.testing.assert_allclose(got, want, rtol=0, atol=TOL32)
    np.testing.assert_array_equal(st.lod, lam_final.astype(np.float32))


@pytest.mark.parametrize("wrap_u,wrap_v", [("repeat", "clamp_to_border"), ("mirrored_repeat", "clamp_to_edge"),
                                           ("mirror_clamp_to_edge", "repeat")])  # fmt: skip
@pytest.mark.parametrize("mag", ["nearest", "linear"])
def test_mixed_wraps_and_mag_filters(wrap_u, wrap_v, mag, device):
    rng = np.random.default_rng(7)
    tex, levels = random_texture(rng, 37, 23, 3)
    uv = rng.uniform(-2.0, 3.0, (500, 2)).astype(np.float32)
    lam = dyadic_lods(rng, 500, len(levels) - 1)
    s = Sampler(min_filter="nearest_mipmap_linear", mag_filter=mag, wrap_u=wrap_u, wrap_v=wrap_v,
                border_color=BORDER)  # fmt: skip
    got = sampling.sample(tex, s, uv, lod=lam, device=device)
    want = glref.gl_sample(levels, uv, lam.astype(np.float64), "nearest_mipmap_linear", mag, wrap_u, wrap_v, BORDER)
    np.testing.assert_allclose(got, want, rtol=0, atol=TOL32)


@pytest.mark.parametrize("min_filter", ["linear_mipmap_linear", "nearest_mipmap_nearest"])
def test_gradients_give_gl_lambda(min_filter, device):
    rng = np.random.default_rng(11)
    tex, levels = random_texture(rng, 64, 64)
    n = 2000
    uv = rng.uniform(-1, 2, (n, 2)).astype(np.float32)
    scale = 2.0 ** rng.uniform(-10, 2, (n, 1))
    dx = (rng.normal(size=(n, 2)) * scale).astype(np.float32)
    dy = (rng.normal(size=(n, 2)) * scale).astype(np.float32)
    s = Sampler(min_filter=min_filter, min_lod=-2.0, max_lod=5.5)
    got, st = sampling.sample(tex, s, uv, dx, dy, stats=True, device=device)
    lam = glref.final_lambda(glref.lam_from_grads(dx, dy, 64, 64), 0.0, -2.0, 5.5)
    np.testing.assert_allclose(st.lod, lam, rtol=0, atol=2e-6)
    # float32 log2 can land on the other side of a level boundary only within its rounding error
    frac = lam - np.floor(lam)
    inside = (lam > -2.0) & (lam < 5.5)  # clamped λ are exact
    edge = inside & ((np.abs(frac - 0.5) < 1e-5) | (frac < 1e-5) | (frac > 1 - 1e-5))
    assert edge.mean() < 0.01
    want = glref.gl_sample(levels, uv, lam, min_filter, "linear")
    np.testing.assert_allclose(got[~edge], want[~edge], rtol=0, atol=TOL32)


@pytest.mark.parametrize("min_filter", MIN_FILTERS)
@pytest.mark.parametrize("wrap", ["repeat", "clamp_to_border"])
def test_float64_kernels_match_model_tightly(min_filter, wrap):
    rng = np.random.default_rng(3)
    tex, levels = random_texture(rng, 37, 23)
    uv = rng.uniform(-3.0, 4.0, (400, 2))
    lam = dyadic_lods(rng, 400, len(levels) - 1).astype(np.float64)
    s = Sampler(min_filter=min_filter, mag_filter=mag_for(min_filter), wrap_u=wrap, wrap_v=wrap, border_color=BORDER)
    got = sampling.sample(tex, s, uv, lod=lam, precision="float64")
    assert got.dtype == np.float64
    want = glref.gl_sample(levels, uv, lam, min_filter, mag_for(min_filter), wrap, wrap, BORDER)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("wrap", ["repeat", "mirrored_repeat"])
def test_large_coordinates_keep_subtexel_precision(wrap):
    """|u·W| far above 1024: reducing to one period before scaling keeps float32 within 1e-5."""
    rng = np.random.default_rng(5)
    tex, levels = random_texture(rng, 256, 256)
    uv = (rng.uniform(-1, 1, (2000, 2)) * 10.0 ** rng.uniform(0, 5, (2000, 1))).astype(np.float32)
    s = Sampler(min_filter="linear", wrap_u=wrap, wrap_v=wrap)
    got = sampling.sample(tex, s, uv)
    want = glref.gl_sample(levels, uv, np.zeros(2000), "linear", "linear", wrap, wrap)
    np.testing.assert_allclose(got, want, rtol=0, atol=TOL32)


def test_stats_count_texels_and_levels():
    rng = np.random.default_rng(1)
    tex, _ = random_texture(rng, 64, 64)
    uv = rng.random((4, 2)).astype(np.float32)
    lam = np.array([-1.0, 1.5, 2.0, 100.0], dtype=np.float32)
    _, st = sampling.sample(tex, Sampler(), uv, lod=lam, stats=True)
    np.testing.assert_array_equal(st.texels, [4, 8, 4, 4])
    np.testing.assert_array_equal(st.levels, [1, 2, 1, 1])
    np.testing.assert_array_equal(st.probes, [1, 1, 1, 1])
    _, st = sampling.sample(tex, Sampler(min_filter="nearest_mipmap_linear", mag_filter="nearest"), uv,
                            lod=lam, stats=True)  # fmt: skip
    np.testing.assert_array_equal(st.texels, [1, 2, 1, 1])


def test_only_levels_that_are_read_are_built():
    tex = Texture(np.random.default_rng(0).random((256, 256)).astype(np.float32))
    uv = np.full((10, 2), 0.3, dtype=np.float32)
    sampling.sample(tex, Sampler(), uv, lod=2.25)
    assert tex.mipmaps().built == 4  # levels 0..3: λ = 2.25 blends levels 2 and 3
    sampling.sample(tex, Sampler(min_filter="linear"), uv, lod=7.0)
    assert tex.mipmaps().built == 4  # no mipmapping: nothing more
    sampling.sample(tex, Sampler(), uv, lod=3.0)
    assert tex.mipmaps().built == 4  # frac 0: level 4 has weight 0 and is not read


def test_shapes_are_preserved_and_channels_sliced():
    tex = Texture(np.random.default_rng(0).random((8, 8, 2)).astype(np.float32))
    uv = np.random.default_rng(1).random((3, 5, 2))
    out = sampling.sample(tex, Sampler(), uv)
    assert out.shape == (3, 5, 2) and out.dtype == np.float32
    assert sampling.sample(tex, Sampler(), np.zeros((0, 2))).shape == (0, 2)
    assert sampling.sample(tex, Sampler(), [0.5, 0.5]).shape == (2,)


def test_two_threads_give_the_same_result_as_one():
    import warp as wp

    from sampling._launch import parallel_launch
    from sampling.kernels.lod import lod_kernel

    rng = np.random.default_rng(2)
    n = 50_000
    dx = wp.array(rng.normal(size=(n, 2)).astype(np.float32), dtype=wp.vec2f)
    dy = wp.array(rng.normal(size=(n, 2)).astype(np.float32), dtype=wp.vec2f)
    outs = []
    for threads in (1, 2, 3):
        o = wp.array(np.full(n, np.nan, dtype=np.float32), dtype=wp.float32)
        parallel_launch(lod_kernel("float32"), n, [dx, dy, wp.vec2f(64.0, 64.0), o], "cpu", threads=threads)
        outs.append(o.numpy())
    assert not np.isnan(outs[0]).any()
    np.testing.assert_array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(outs[0], outs[2])


@pytest.mark.parametrize("min_filter", ["linear_mipmap_linear", "nearest_mipmap_nearest"])
def test_gradient_lookups_build_only_the_levels_they_read(min_filter):
    """One pass: λ in the lookup kernel; missing levels are built and the pass runs again."""
    rng = np.random.default_rng(21)
    data = rng.random((256, 256, 4)).astype(np.float32)
    uv = rng.random((5000, 2)).astype(np.float32)
    dx = np.tile(np.float32([2.0**2.3 / 256, 0.0]), (5000, 1))  # λ = 2.3 everywhere
    dx[:10] *= 2.0  # a few at λ = 3.3
    dy = np.zeros_like(dx)
    s = Sampler(min_filter=min_filter)
    fresh = Texture(data)
    got, st = sampling.sample(fresh, s, uv, dx, dy, stats=True)
    full = Texture(data)
    full.mipmaps().ensure(8)
    want = sampling.sample(full, s, uv, dx, dy)
    np.testing.assert_array_equal(got, want)
    # linear: λ = 3.3 blends levels 3 and 4; nearest: ceil(3.3 - 1/2) = level 3
    assert fresh.mipmaps().built == (5 if min_filter == "linear_mipmap_linear" else 4)
    np.testing.assert_allclose(st.lod[10:], 2.3, atol=1e-5)
