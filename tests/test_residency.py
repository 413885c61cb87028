"""Sampler feedback and tiles from texel traces: hand cases and an independent reference (docs/residency.md)."""

import numpy as np
import pytest

import sampling
from sampling.residency import NOT_REQUESTED, PACKED, TILE_BYTES, feedback, tiles

TRILINEAR = sampling.Sampler(min_filter="linear_mipmap_linear", mag_filter="linear")
NEAREST = sampling.Sampler(min_filter="nearest", mag_filter="nearest")


def _levels_data(size, rng):
    """Different data on every level (a LOD test must tell the levels apart)."""
    sizes = sampling.mipmap.level_sizes(size, size)
    return [rng.random((h, w, 4)).astype(np.float32) for w, h in sizes[1:]]


@pytest.fixture(scope="module")
def tex1024():
    rng = np.random.default_rng(26)
    return sampling.Texture(rng.random((1024, 1024, 4)).astype(np.float32), mip_levels=_levels_data(1024, rng))


@pytest.fixture(scope="module")
def nearest_one_to_one(tex1024):
    n = 1024
    j, i = np.mgrid[0:n, 0:n]
    uv = np.stack([(i + 0.5) / n, (j + 0.5) / n], -1)
    dx = np.zeros_like(uv)
    dy = np.zeros_like(uv)
    dx[..., 0] = dy[..., 1] = 1.0 / n
    return sampling.texel_trace(tex1024, NEAREST, uv, dx, dy)


def test_nearest_one_to_one_marks_all_of_level_0_and_nothing_else(tex1024, nearest_one_to_one):
    trace = nearest_one_to_one
    for region in ((64, 64), (4, 512), (16, 8)):
        min_mip = feedback(trace, tex1024, region, "min_mip")
        assert min_mip.shape == (1024 // region[1], 1024 // region[0]) and min_mip.dtype == np.uint8
        assert (min_mip == 0).all()
        used = feedback(trace, tex1024, region, "mip_region_used")
        assert len(used) == 11
        assert used[0].all()
        for k, m in enumerate(used[1:], start=1):
            assert m.shape == (max(1, -(-(1024 >> k) // region[1])), max(1, -(-(1024 >> k) // region[0])))
            assert not m.any()


def test_nearest_one_to_one_tiles_by_hand(tex1024, nearest_one_to_one):
    ts = tiles(nearest_one_to_one, tex1024)  # rgba32f: 64x64 tiles
    assert ts.tiles.shape == (256, 3)
    assert (ts.tiles[:, 0] == 0).all()
    assert sorted(map(tuple, ts.tiles[:, 1:])) == [(x, y) for x in range(16) for y in range(16)]
    assert ts.resident_bytes == 256 * 65536
    # levels 1024..64 standard (256 + 64 + 16 + 4 + 1 tiles); 32..1 packed: 1365 texels x 16 B = 1 tile
    assert ts.full_chain_bytes == 342 * 65536
    assert ts.layout.packed_first == 5
    # rgba8: 128x128 tiles, levels 1024..128 standard (64 + 16 + 4 + 1), 64..1 packed: 5461 x 4 B = 1 tile
    r8 = tiles(nearest_one_to_one, tex1024, texel_format="rgba8")
    assert len(r8.tiles) == 64 and r8.full_chain_bytes == 86 * TILE_BYTES
    # rgba16f: 128x64 tiles: level 0 8 x 16 = 128 tiles
    assert len(tiles(nearest_one_to_one, tex1024, texel_format="rgba16f").tiles) == 128


def test_block_format_tiles_by_hand(tex1024):
    # BC1 1024²: 512x256 tiles: level 0 2x4, level 1 1x2, levels 256..1 packed: 43704 B of blocks = 1 tile.
    bc1 = sampling.Texture(np.zeros((1024, 1024, 4), np.float32), texel_format="bc1")
    trace = sampling.texel_trace(bc1, TRILINEAR, np.array([[0.3, 0.7]]), lod=1.5)  # levels 1 and 2
    ts = tiles(trace, bc1)
    assert ts.layout.tile_shape == (512, 256) and ts.layout.packed_first == 2
    assert ts.full_chain_bytes == 11 * TILE_BYTES
    # level 1 (512²): v = 0.7 is row 358 of 512: tile row 1; level 2 is in the tail
    assert [tuple(t) for t in ts.tiles] == [(1, 0, 1), (2, PACKED, PACKED)]
    assert ts.resident_bytes == 2 * TILE_BYTES
    bc7 = tiles(trace, bc1, texel_format="bc7")  # 256x256: levels 1024..256 standard (16 + 4 + 1)
    assert bc7.layout.packed_first == 3 and bc7.full_chain_bytes == 22 * TILE_BYTES


def _bilinear_texels(uv, w, h):
    """GL's LINEAR texels at uv on a w x h level under REPEAT (all four weights nonzero off-grid)."""
    i0 = np.floor(uv[:, 0] * w - 0.5).astype(np.int64)
    j0 = np.floor(uv[:, 1] * h - 0.5).astype(np.int64)
    xs = np.concatenate([i0, i0 + 1, i0, i0 + 1]) % w
    ys = np.concatenate([j0, j0, j0 + 1, j0 + 1]) % h
    return xs, ys


def test_constant_lambda_2_5_trilinear_marks_levels_2_and_3_only(tex1024):
    rng = np.random.default_rng(5)
    uv = rng.random((20000, 2))
    trace = sampling.texel_trace(tex1024, TRILINEAR, uv, lod=2.5)
    region = (16, 32)
    used = feedback(trace, tex1024, region, "mip_region_used")
    expect_min = np.full((1024 // 32, 1024 // 16), NOT_REQUESTED)
    for k in (3, 2):  # coarse first: the finer level wins
        size = 1024 >> k
        xs, ys = _bilinear_texels(uv, size, size)
        want = np.zeros((-(-size // 32), -(-size // 16)), bool)
        want[ys // 32, xs // 16] = True
        np.testing.assert_array_equal(used[k], want)
        # a level-k texel covers level-0 texels [x 2^k, (x + 1) 2^k): regions of 16 x 32 hold whole texels
        expect_min[(ys << k) // 32, (xs << k) // 16] = k
    for k, m in enumerate(used):
        if k not in (2, 3):
            assert not m.any(), k
    np.testing.assert_array_equal(feedback(trace, tex1024, region), expect_min)


def _reference_min_mip(trace, w0, h0, region):
    """Float64 interval overlap of every read texel with every level-0 region, one texel at a time."""
    rw, rh = region
    out = np.full((-(-h0 // rh), -(-w0 // rw)), 255)
    keep = trace.weight != 0
    for lv, x, y in set(zip(trace.level[keep], trace.x[keep], trace.y[keep], strict=True)):
        w, h = trace.level_sizes[lv]
        ax, bx = x * w0 / w, (x + 1) * w0 / w
        ay, by = y * h0 / h, (y + 1) * h0 / h
        for ry in range(int(ay // rh), int(np.ceil(by / rh))):
            for rx in range(int(ax // rw), int(np.ceil(bx / rw))):
                out[ry, rx] = min(out[ry, rx], lv)
    return out


@pytest.mark.parametrize("scheme", ["gl", "ellipse"])
def test_min_mip_matches_interval_reference_on_odd_sizes(scheme):
    rng = np.random.default_rng(7)
    tex = sampling.Texture(rng.random((60, 100, 3)).astype(np.float32), mip_levels=None)
    sampler = sampling.Sampler(min_filter="linear_mipmap_linear", mag_filter="linear", max_anisotropy=8,
                               anisotropy=scheme)
    n = 300
    uv = rng.random((n, 2))
    ang = rng.random(n) * 2 * np.pi
    scale = np.exp(rng.uniform(np.log(0.002), np.log(0.3), n))
    dx = np.stack([np.cos(ang), np.sin(ang)], -1) * scale[:, None]
    dy = np.stack([-np.sin(ang), np.cos(ang)], -1) * (scale * rng.uniform(0.05, 1, n))[:, None]
    trace = sampling.texel_trace(tex, sampler, uv, dx, dy)
    assert len(np.unique(trace.level)) >= 4  # the case reaches coarse levels spanning several regions
    for region in ((4, 4), (8, 16), (32, 16)):
        np.testing.assert_array_equal(feedback(trace, tex, region), _reference_min_mip(trace, 100, 60, region))


def test_small_tail_rule():
    # 256², region 16: W0 / rw = 16, so levels narrower than 16 (5: 8x8 onward) are small tail mips.
    tex = sampling.Texture(np.random.default_rng(1).random((256, 256, 4)).astype(np.float32))
    trace = sampling.texel_trace(tex, TRILINEAR, np.array([[0.31, 0.62]]), lod=6.5)  # levels 6 and 7
    exact = feedback(trace, tex, (16, 16))
    lowest = feedback(trace, tex, (16, 16), small_tail="lowest")
    # level 6 (4x4) reads 2x2 texels over 8x8 of the 16x16 regions; level 7 (2x2) texels cover the rest
    assert (exact == 6).sum() == 64 and (exact == 7).sum() == 192
    assert set(np.unique(lowest)) == {5}
    # λ = 4.5: level 4 (16x16) is not small and writes 4 (2x2 texels, one region each) either way;
    # level 5 (small, 2x2 texels of 2x2 regions each) writes 5, the lowest small mip, either way
    trace = sampling.texel_trace(tex, TRILINEAR, np.array([[0.31, 0.62]]), lod=4.5)
    for rule in ("exact", "lowest"):
        out = feedback(trace, tex, (16, 16), small_tail=rule)
        assert (out == 4).sum() == 4 and (out == 5).sum() == 12 and (out == NOT_REQUESTED).sum() == 240


def test_zero_weight_reads_are_an_option():
    tex = sampling.Texture(np.random.default_rng(2).random((256, 256, 4)).astype(np.float32))
    # λ = 2 exactly on level 2 (64²), at the centre of texel (7, 7): LINEAR reads 7 and 8 on each axis,
    # texel 8 with weight 0.
    uv = np.array([[7.5 / 64, 7.5 / 64]])
    trace = sampling.texel_trace(tex, TRILINEAR, uv, lod=2.0)
    weighted = feedback(trace, tex, (4, 4), "mip_region_used")[2]
    every = feedback(trace, tex, (4, 4), "mip_region_used", zero_weight=True)[2]
    assert list(zip(*np.nonzero(weighted), strict=True)) == [(1, 1)]
    assert list(zip(*np.nonzero(every), strict=True)) == [(1, 1), (1, 2), (2, 1), (2, 2)]
    assert len(tiles(trace, tex).tiles) == 1


def test_cube_map_feedback_and_tiles():
    rng = np.random.default_rng(3)
    cube = sampling.CubeMap(rng.random((6, 128, 128, 3)).astype(np.float32))
    d = np.array([[1.0, 0.013, -0.021], [0.017, -0.011, -1.0]])  # +X (face 0) and -Z (face 5)
    trace = sampling.texel_trace_cube(cube, NEAREST, d, lod=0.0)
    used = feedback(trace, cube, (8, 8), "mip_region_used")
    assert used[0].shape == (6, 16, 16)
    assert [f for f in range(6) if used[0][f].any()] == [0, 5]
    assert all(not m.any() for m in used[1:])
    min_mip = feedback(trace, cube, (8, 8))
    assert min_mip.shape == (6, 16, 16) and (min_mip == 0).sum() == 2
    ts = tiles(trace, cube)
    assert ts.tiles.shape == (2, 4) and set(ts.tiles[:, 0]) == {0, 5}
    # 128² faces, 64x64 tiles: 4 + 1 standard, 32..1 packed (1 tile): 6 tail units per cube
    assert ts.full_chain_bytes == 6 * 6 * TILE_BYTES and ts.resident_bytes == 2 * TILE_BYTES


def test_tiles_match_the_rows():
    rng = np.random.default_rng(4)
    tex = sampling.Texture(rng.random((512, 384, 4)).astype(np.float32))
    uv = rng.random((2000, 2))
    dx = rng.normal(0, 0.01, (2000, 2))
    dy = rng.normal(0, 0.01, (2000, 2))
    trace = sampling.texel_trace(tex, sampling.Sampler(min_filter="ewa", max_anisotropy=16), uv, dx, dy)
    ts = tiles(trace, tex)
    keep = trace.weight != 0
    want = set()
    for lv, x, y in zip(trace.level[keep], trace.x[keep], trace.y[keep], strict=True):
        w, h = trace.level_sizes[lv]
        want.add((int(lv), int(x) // 64, int(y) // 64) if w >= 64 and h >= 64 else (ts.layout.packed_first, -1, -1))
    assert set(map(tuple, ts.tiles.tolist())) == want
    assert ts.resident_bytes == len(want) * TILE_BYTES  # the tail here is one tile


@pytest.mark.parametrize("region", [(6, 8), (8, 12), (2, 4), (4, 1024), (True, 4), (4.0, 4), (8,), "8x8"])
def test_bad_region_is_refused_by_name(tex1024, nearest_one_to_one, region):
    with pytest.raises(ValueError, match="^region: "):
        feedback(nearest_one_to_one, tex1024, region)


def test_bad_arguments_are_refused_by_name(tex1024):
    other = sampling.Texture(np.zeros((512, 512, 4), np.float32))
    trace = sampling.texel_trace(other, TRILINEAR, np.array([[0.5, 0.5]]), lod=1.0)
    with pytest.raises(ValueError, match="^trace: "):
        feedback(trace, tex1024, (8, 8))
    with pytest.raises(ValueError, match="^trace: "):
        tiles(trace, tex1024)
    with pytest.raises(ValueError, match="^kind: "):
        feedback(trace, other, (8, 8), "min_region")
    with pytest.raises(ValueError, match="^small_tail: "):
        feedback(trace, other, (8, 8), small_tail="first")
    with pytest.raises(ValueError, match="^texel_format: "):
        tiles(trace, other, texel_format="rgba64f")
    with pytest.raises(TypeError, match="^trace: "):
        tiles(np.zeros(3), other)


def test_docs_example_runs():
    import pathlib
    import re

    text = (pathlib.Path(__file__).resolve().parent.parent / "docs/residency.md").read_text()
    for code in re.findall(r"```python\n(.*?)```", text, flags=re.S):
        exec(compile(code, "docs/residency.md", "exec"), {})
