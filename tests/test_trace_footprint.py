"""Texel traces of the EWA lookups, 2D and cube: Σ weight · texel reproduces the lookup, rows in its read order."""

import zlib

import numpy as np
import pytest
from trace_ref import (
    check_rows,
    cube_directions,
    random_cube,
    random_texture,
    reconstruct,
    reconstruct_cube,
    weight_sums,
)

import sampling
from sampling.cost import texel_trace, texel_trace_cube

WRAPS = ["repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge"]
ATOL = 2e-6  # float32 rounding of a weighted mean of texels in [0, 1] (the float64 sums agree to ~1e-7)


def footprints(rng, n: int):
    """uv in [-1, 2) and derivatives from 4x magnified to 64x minified, a third of them grazing (up to 256:1)."""
    uv = (rng.random((n, 2)) * 3 - 1).astype(np.float32)
    scale = np.exp2(rng.uniform(-2, 6, (n, 1))) / 32
    dx = rng.normal(size=(n, 2)) * scale
    dy = rng.normal(size=(n, 2)) * scale
    grazing = rng.random(n) < 0.35
    dy[grazing] = dx[grazing][:, ::-1] * [1, -1] / np.exp2(rng.uniform(2, 8, (grazing.sum(), 1)))
    return uv, dx.astype(np.float32), dy.astype(np.float32)


@pytest.mark.parametrize("max_texels", [4096, 16])
@pytest.mark.parametrize("wrap", WRAPS)
def test_ewa(device, wrap, max_texels):
    rng = np.random.default_rng(zlib.crc32(f"ewa {wrap} {max_texels}".encode()))
    texture = random_texture(rng, 32, 16, 3)
    border = (0.9, 0.2, 0.4, 1.0)
    # wrap_v: every wrap on v too, the same for both texel bounds (a runtime argument: one kernel for both)
    wrap_v = WRAPS[(WRAPS.index(wrap) + 2) % len(WRAPS)]
    sampler = sampling.Sampler(min_filter="ewa", wrap_u=wrap, wrap_v=wrap_v, max_anisotropy=64.0,
                               border_color=border, ewa_max_texels=max_texels, lod_bias=float(rng.uniform(-1, 1)))
    uv, dx, dy = footprints(rng, 48)
    trace = texel_trace(texture, sampler, uv, dx, dy, device=device)
    expected, stats = sampling.sample(texture, sampler, uv, dx, dy, stats=True, device=device)
    check_rows(trace, 48, border="clamp_to_border" in (sampler.wrap_u.name.lower(), sampler.wrap_v.name.lower()))
    np.testing.assert_allclose(reconstruct(trace, texture, border), expected, rtol=0, atol=ATOL)
    np.testing.assert_allclose(weight_sums(trace), 1.0, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(np.bincount(trace.sample, minlength=48), stats.texels)
    assert (stats.levels == 2).any()
    if max_texels == 16:
        assert stats.coarser.max() > 0  # the texel bound pushed some lookups to coarser levels


def test_ewa_rows_in_loop_order(device):
    """One level, a circular footprint: rows run along the box's rows, then columns, as the lookup's loop."""
    texture = sampling.Texture(np.zeros((16, 16), np.float32))
    uv = np.array([[0.5, 0.5]], np.float32)
    d = np.array([[2.0 / 16, 0.0]], np.float32)
    trace = texel_trace(texture, sampling.Sampler(min_filter="ewa", lod_bias=-1.0), uv, d, d[:, ::-1], device=device)
    assert (trace.level == 0).all() and trace.rows > 4
    order = trace.y.astype(np.int64) * 16 + trace.x
    assert np.all(np.diff(order) > 0)
    centre = np.hypot(trace.x - 7.5, trace.y - 7.5)
    assert trace.weight[np.argmin(centre)] == trace.weight.max()  # the Gaussian peaks at the centre


@pytest.mark.parametrize("max_texels", [4096, 16])
@pytest.mark.parametrize("seamless", [True, False])
def test_cube_ewa(device, seamless, max_texels):
    rng = np.random.default_rng(zlib.crc32(f"cube ewa {seamless} {max_texels}".encode()))
    cube = random_cube(rng, 8, 3)
    sampler = sampling.Sampler(min_filter="ewa", max_anisotropy=32.0, ewa_max_texels=max_texels)
    d, dx, dy = cube_directions(rng, 64)
    trace = texel_trace_cube(cube, sampler, d, dx, dy, seamless=seamless, device=device)
    expected, stats = sampling.sample_cube(cube, sampler, d, dx, dy, seamless=seamless, stats=True, device=device)
    check_rows(trace, 64, faces=6)
    np.testing.assert_allclose(reconstruct_cube(trace, cube), expected, rtol=0, atol=ATOL)
    sums = weight_sums(trace)
    np.testing.assert_allclose(sums[:-1], 1.0, rtol=0, atol=1e-6)
    assert sums[-1] == 0  # the zero direction reads nothing
    np.testing.assert_array_equal(np.bincount(trace.sample, minlength=64), stats.texels)
    # Seamless, lookups near an edge read texels of two or more faces; clamped, each reads its own face only.
    faces_per_sample = [np.unique(trace.face[trace.sample == i]).size for i in range(63)]
    assert (max(faces_per_sample) > 1) == seamless


GL_FILTERS = ["nearest", "linear", "nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear",
              "linear_mipmap_linear"]  # fmt: skip


# Every scheme once, seamless or not in turn, and GL's both ways (seamless corner taps are the GL
# filter's, traced under every filter in tests/test_cache_trace.py).
@pytest.mark.parametrize(("scheme", "seamless"), [("gl", True), ("gl", False), ("vulkan", False), ("ellipse", True),
                                                  ("feline", False), ("ewa_probes", True)])  # fmt: skip
def test_cube_anisotropic_probes(device, scheme, seamless):
    rng = np.random.default_rng(zlib.crc32(f"cube aniso {scheme} {seamless}".encode()))
    cube = random_cube(rng, 8, 2)
    mag = str(rng.choice(["nearest", "linear"]))
    sampler = sampling.Sampler(min_filter=str(rng.choice(GL_FILTERS)), mag_filter=mag, max_anisotropy=16.0,
                               anisotropy=scheme)  # fmt: skip
    d, dx, dy = cube_directions(rng, 80)
    trace = texel_trace_cube(cube, sampler, d, dx, dy, seamless=seamless, device=device)
    expected, stats = sampling.sample_cube(cube, sampler, d, dx, dy, seamless=seamless, stats=True, device=device)
    check_rows(trace, 80, faces=6)
    np.testing.assert_allclose(reconstruct_cube(trace, cube), expected, rtol=0, atol=ATOL)
    sums = weight_sums(trace)
    np.testing.assert_allclose(sums[:-1], 1.0, rtol=0, atol=1e-6)
    assert sums[-1] == 0 and stats.probes.max() > 2
    rows = np.bincount(trace.sample, minlength=80)
    assert (rows >= stats.texels).all()  # a seamless corner tap reads three texels where the lookup counts one
    if not seamless:
        np.testing.assert_array_equal(rows, stats.texels)


def summed_area_table(level0: np.ndarray, mirror_u: bool, mirror_v: bool) -> np.ndarray:
    """S[j, i] = Σ texels [0, i) x [0, j) of the tile (mirrored for the mirror modes), float64, (Ht+1, Wt+1, C)."""
    tile = level0.astype(np.float64)
    if mirror_u:
        tile = np.concatenate([tile, tile[:, ::-1]], axis=1)
    if mirror_v:
        tile = np.concatenate([tile, tile[::-1]], axis=0)
    return np.pad(tile.cumsum(0).cumsum(1), ((1, 0), (1, 0), (0, 0)))


@pytest.mark.parametrize("wrap", WRAPS)
def test_sat_entries(device, wrap):
    """SAT's rows are table entries: Σ weight · S[y, x] (the border colour at (−1, −1)) is the lookup.

    The weights are ±(wrap coefficient · bilinear weight) / area over entries that are sums of up
    to W·H texels, so they do not sum to 1 and rounding them to float32 (relative 2^-24) moves
    Σ weight · entry by up to 2^-24 · Σ |weight · entry|: the stated tolerance.
    """
    rng = np.random.default_rng(zlib.crc32(f"sat {wrap}".encode()))
    texture = random_texture(rng, 24, 10, 4)
    border = (0.9, 0.2, 0.4, 1.0)
    sampler = sampling.Sampler(min_filter="sat", wrap_u=wrap, wrap_v=str(rng.choice(WRAPS)), border_color=border)
    uv, dx, dy = footprints(rng, 40)
    trace = texel_trace(texture, sampler, uv, dx, dy, device=device)
    expected, stats = sampling.sample(texture, sampler, uv, dx, dy, stats=True, device=device)
    wraps = (sampler.wrap_u, sampler.wrap_v)
    mirror = [w in (sampling.Wrap.MIRRORED_REPEAT, sampling.Wrap.MIRROR_CLAMP_TO_EDGE) for w in wraps]
    table = summed_area_table(texture.mipmaps().level(0), *mirror)
    assert trace.sat_entry_bytes == 32 and trace.level_sizes == ((table.shape[1], table.shape[0]),)
    bordered = sampling.Wrap.CLAMP_TO_BORDER in wraps
    check_rows(trace, 40, border=bordered, signed=True)
    assert (trace.level == 0).all() and ((trace.x == -1) == (trace.y == -1)).all()
    entries = np.tile(np.asarray(border, np.float64), (trace.rows, 1))
    inside = trace.x >= 0
    entries[inside] = table[trace.y[inside], trace.x[inside]]
    terms = trace.weight[:, None].astype(np.float64) * entries
    got = np.zeros((40, 4))
    np.add.at(got, trace.sample, terms)
    bound = np.zeros((40, 4))
    np.add.at(bound, trace.sample, np.abs(terms))
    assert (np.abs(got - expected) <= bound * 2.0**-24 + ATOL).all()
    rows = np.bincount(trace.sample, minlength=40)
    np.testing.assert_array_equal(rows, stats.texels + (4 if bordered else 0))  # a border row per corner
