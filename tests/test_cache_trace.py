"""Texel traces of the 2D GL filters: Σ weight · texel reproduces sample(), and the traces feed the cache model."""

import zlib

import numpy as np
import pytest
from trace_ref import reconstruct, reconstruct_cube

import sampling
from sampling.cost import CacheModel, simulate_cache, texel_trace

GL_FILTERS = ["nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear",
              "linear_mipmap_linear"]  # fmt: skip
WRAPS = ["repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge"]


def random_lookup(rng, n=(6, 5)):
    uv = (rng.random(n + (2,)) * 3 - 1).astype(np.float32)
    scale = np.exp2(rng.uniform(-3, 2, n + (1,)))  # magnified to 8x minified
    dx = (rng.normal(size=n + (2,)) * scale / 16).astype(np.float32)
    dy = (rng.normal(size=n + (2,)) * scale / 16).astype(np.float32)
    return uv, dx, dy


def covering_cases() -> list[tuple[str, str, str, str]]:
    """(min_filter, mag_filter, wrap_u, wrap_v): every filter twice, and every wrap on each axis under both a
    nearest-tap and a linear-tap min filter (how a wrap enters a trace: one texel or a 2x2 footprint)."""
    cases = []
    for taps in (GL_FILTERS[0::2], GL_FILTERS[1::2]):  # nearest, nearest_mipmap_*; linear, linear_mipmap_*
        for i in range(6):
            mag = ("linear", "nearest")[i % 2]
            cases.append((taps[i % 3], mag, WRAPS[i % 5], WRAPS[(i + 2) % 5]))
    return cases


@pytest.mark.parametrize(("min_filter", "mag_filter", "wrap_u", "wrap_v"), covering_cases())
def test_weights_times_texels_is_the_lookup(device, min_filter, mag_filter, wrap_u, wrap_v):
    rng = np.random.default_rng(zlib.crc32(f"{min_filter} {wrap_u}".encode()))
    texture = sampling.Texture(rng.random((16, 12, 3)).astype(np.float32))
    border = (0.9, 0.2, 0.4, 1.0)
    sampler = sampling.Sampler(min_filter=min_filter, mag_filter=mag_filter, wrap_u=wrap_u, wrap_v=wrap_v,
                               border_color=border)  # fmt: skip
    uv, dx, dy = random_lookup(rng)
    trace = texel_trace(texture, sampler, uv, dx, dy, device=device)
    # stats=True: the lookup texel_trace ran for its λ (one kernel to compile, not a second without stats)
    expected = sampling.sample(texture, sampler, uv, dx, dy, stats=True, device=device)[0].reshape(-1, 3)
    np.testing.assert_allclose(reconstruct(trace, texture, border), expected, rtol=0, atol=2e-6)
    sums = np.bincount(trace.sample, weights=trace.weight, minlength=trace.num_samples)
    np.testing.assert_allclose(sums, 1.0, rtol=0, atol=1e-6)
    assert trace.num_samples == uv.shape[0] * uv.shape[1] and np.all(np.diff(trace.sample) >= 0)
    assert not np.isnan(trace.weight).any() and (trace.level >= 0).all()  # every poisoned row written


def test_texture_lod_and_no_derivatives(device):
    rng = np.random.default_rng(5)
    texture = sampling.Texture(rng.random((32, 32, 4)).astype(np.float32))
    uv = rng.random((40, 2)).astype(np.float32)
    sampler = sampling.Sampler(lod_bias=0.3, max_lod=3.5)
    lod = rng.uniform(-1, 6, 40).astype(np.float32)
    for kwargs in (dict(lod=lod), {}):
        trace = texel_trace(texture, sampler, uv, device=device, **kwargs)
        expected = sampling.sample(texture, sampler, uv, stats=True, device=device, **kwargs)[0]
        np.testing.assert_allclose(reconstruct(trace, texture, (0, 0, 0, 0)), expected, rtol=0, atol=2e-6)


def test_bilinear_rows_in_read_order(device):
    texture = sampling.Texture(np.zeros((8, 8), np.float32))
    sampler = sampling.Sampler(min_filter="linear", mag_filter="linear")
    trace = texel_trace(texture, sampler, np.array([[0.25, 0.5]], np.float32), device=device)  # s·8 − ½ = 1.5
    assert list(zip(trace.x.tolist(), trace.y.tolist(), strict=True)) == [(1, 3), (2, 3), (1, 4), (2, 4)]
    np.testing.assert_allclose(trace.weight, [0.25, 0.25, 0.25, 0.25])


def test_nearest_one_to_one_trace_through_the_cache(device):
    """The hand-computed case through a real trace: 64x64 rgba8, linear, 64-byte lines, scanline: 256 misses."""
    texture = sampling.Texture(np.zeros((64, 64), np.float32))
    j, i = np.mgrid[0:64, 0:64]
    uv = np.stack([(i + 0.5) / 64, (j + 0.5) / 64], -1).astype(np.float32)
    trace = texel_trace(texture, sampling.Sampler(min_filter="nearest", mag_filter="nearest"), uv, device=device)
    model = CacheModel(size_bytes=64, line_bytes=64, ways=1, layout="linear")
    st = simulate_cache(trace, model, image_shape=(64, 64), order="scanline", device=device)
    assert (st.misses, st.bytes_per_pixel) == (256, 4.0)


# Every scheme's probe placement (equal and Gaussian weights), and each per-probe filter (mip blend,
# nearest level, level 0) under more than one scheme; the per-probe filter's own trace is the GL one above.
@pytest.mark.parametrize(("scheme", "min_filter"), [
    ("gl", "linear_mipmap_linear"), ("gl", "nearest_mipmap_nearest"), ("vulkan", "linear"),
    ("ellipse", "nearest_mipmap_nearest"), ("feline", "linear"), ("ewa_probes", "linear_mipmap_linear")])  # fmt: skip
def test_anisotropic_probes(device, scheme, min_filter):
    rng = np.random.default_rng(zlib.crc32(f"{scheme} {min_filter}".encode()))
    texture = sampling.Texture(rng.random((32, 16, 2)).astype(np.float32))
    border = (0.3, 0.8, 0.0, 1.0)
    sampler = sampling.Sampler(min_filter=min_filter, max_anisotropy=8.0, anisotropy=scheme, wrap_u="clamp_to_border",
                               wrap_v="mirrored_repeat", border_color=border)  # fmt: skip
    uv, dx, dy = random_lookup(rng)
    dx[..., 0] *= 6  # stretched footprints: several probes
    trace = texel_trace(texture, sampler, uv, dx, dy, device=device)
    expected, stats = sampling.sample(texture, sampler, uv, dx, dy, stats=True, device=device)
    expected = expected.reshape(-1, 2)
    np.testing.assert_allclose(reconstruct(trace, texture, border), expected, rtol=0, atol=2e-6)
    np.testing.assert_allclose(np.bincount(trace.sample, weights=trace.weight), 1.0, rtol=0, atol=1e-6)
    assert stats.probes.max() > 1 and not np.isnan(trace.weight).any()


# Every filter once: the linear-tap ones seamless (a tap then reads across an edge or a corner), and
# seamless and not for a nearest-tap and a linear-tap blending filter.
@pytest.mark.parametrize(("min_filter", "seamless"), [
    ("linear", True), ("linear_mipmap_nearest", True), ("linear_mipmap_linear", True), ("linear_mipmap_linear", False),
    ("nearest", False), ("nearest_mipmap_nearest", False), ("nearest_mipmap_linear", True),
    ("nearest_mipmap_linear", False)])  # fmt: skip
def test_cube_weights_times_texels_is_the_lookup(device, min_filter, seamless):
    rng = np.random.default_rng(zlib.crc32(f"cube {min_filter} {seamless}".encode()))
    cube = sampling.CubeMap(rng.random((6, 8, 8, 3)).astype(np.float32))
    sampler = sampling.Sampler(min_filter=min_filter, mag_filter=str(rng.choice(["nearest", "linear"])))
    d = rng.normal(size=(60, 3)).astype(np.float32)
    d[:6] = [[1, 1, 1], [1, -1, 1], [-1, 1, -1], [0.999, 1, 0.3], [0, 0, 0], [1, 0, 0]]  # corners, zero, centre
    scale = np.exp2(rng.uniform(-4, 1, (60, 1)))
    dx, dy = ((rng.normal(size=(60, 3)) * scale).astype(np.float32) for _ in range(2))
    dx[:3], dy[:3] = [0.3, 0, 0], [0, 0.3, 0]  # the corners minified: their taps read across two edges
    trace = sampling.texel_trace_cube(cube, sampler, d, dx, dy, seamless=seamless, device=device)
    expected, stats = sampling.sample_cube(cube, sampler, d, dx, dy, seamless=seamless, stats=True, device=device)
    np.testing.assert_allclose(reconstruct_cube(trace, cube), expected, rtol=0, atol=2e-6)
    sums = np.bincount(trace.sample, weights=trace.weight, minlength=60)
    np.testing.assert_allclose(np.delete(sums, 4), 1.0, rtol=0, atol=1e-6)
    assert sums[4] == 0 and trace.faces == 6 and set(np.unique(trace.face)) <= set(range(6))
    if seamless and sampling.Filter[min_filter.upper()].texel_filter_is_linear:
        rows = np.bincount(trace.sample, minlength=60)
        assert (rows[:3] > stats.texels[:3]).all()  # a corner tap: its texel and the two across the edges
