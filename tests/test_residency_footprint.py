"""GL_NV_shader_texture_footprint from texel traces: hand cases and the extension's own decoding."""

import numpy as np
import pytest

import sampling
from sampling.residency import footprint

EDGE = {"wrap_u": "clamp_to_edge", "wrap_v": "clamp_to_edge"}


def _sampler(**kw):
    return sampling.Sampler(**EDGE, **kw)


@pytest.fixture(scope="module")
def tex():
    rng = np.random.default_rng(264)
    sizes = sampling.mipmap.level_sizes(256, 256)
    levels = [rng.random((h, w, 4)).astype(np.float32) for w, h in sizes[1:]]
    return sampling.Texture(rng.random((256, 256, 4)).astype(np.float32), mip_levels=levels)


def _decode(anchor, offset, mask, g):
    """The covered texel ranges, by the extension's pseudo-code (texel_group = 8 * anchor + (x, y) ...)."""
    out = []
    for y in range(8):
        for x in range(8):
            if not (int(mask) >> (y * 8 + x)) & 1:
                continue
            tg = [8 * int(anchor[0]) + x, 8 * int(anchor[1]) + y]
            if x + offset[0] >= 8:
                tg[0] -= 8
            if y + offset[1] >= 8:
                tg[1] -= 8
            out.append((tg[0] * g[0], tg[0] * g[0] + g[0] - 1, tg[1] * g[1], tg[1] * g[1] + g[1] - 1))
    return out


def test_bilinear_hand_case(tex):
    # LINEAR at u = 6 / 256, v = 10 / 256 on level 0: texels 5, 6 across and 9, 10 down (weights 1/4)
    uv = np.array([[6.0 / 256, 10.0 / 256]])
    bilinear = _sampler(min_filter="linear", mag_filter="linear")
    fp = footprint(tex, bilinear, uv, lod=0.0, granularity=(2, 2))
    # groups (2, 4), (3, 4), (2, 5), (3, 5) in the 8x8 set (0, 0): bits 34, 35, 42, 43
    assert fp.anchor.tolist() == [[0, 0]] and fp.offset.tolist() == [[0, 0]]
    assert int(fp.mask[0]) == (1 << 34) | (1 << 35) | (1 << 42) | (1 << 43)
    assert fp.lod.tolist() == [0] and fp.single_level.tolist() == [True] and fp.granularity.tolist() == [0]
    assert fp.covered.tolist() == [16] and fp.weighted.tolist() == [4]
    empty = footprint(tex, bilinear, uv, lod=0.0, granularity=(2, 2), coarse=True)
    assert int(empty.mask[0]) == 0


def test_neighbourhood_crossing_a_set_boundary(tex):
    # texels 15 and 16 across (u = 16 / 256): groups 7 and 8 of 2 texels, in two 8-group sets
    uv = np.array([[16.0 / 256, 100.5 / 256]])
    fp = footprint(tex, _sampler(min_filter="linear", mag_filter="linear"), uv, lod=0.0, granularity=(2, 2))
    assert fp.anchor[0].tolist() == [1, 6] and fp.offset[0].tolist() == [1, 0]
    ranges = _decode(fp.anchor[0], fp.offset[0], fp.mask[0], (2, 2))
    assert sorted(ranges) == [(14, 15, 100, 101), (16, 17, 100, 101)]


def test_trilinear_fine_and_coarse(tex):
    tri = _sampler(min_filter="linear_mipmap_linear", mag_filter="linear")
    uv = np.random.default_rng(0).random((50, 2))
    fine = footprint(tex, tri, uv, lod=2.5, granularity=(4, 4))
    coarse = footprint(tex, tri, uv, lod=2.5, granularity=(4, 4), coarse=True)
    assert (fine.lod == 2).all() and (coarse.lod == 3).all() and not fine.single_level.any()
    assert (fine.mask != 0).all() and (coarse.mask != 0).all()
    one = footprint(tex, tri, uv, lod=2.0, granularity=(4, 4), coarse=True)
    assert one.single_level.all() and (one.mask == 0).all()


FILTERS = {
    "nearest": dict(min_filter="nearest", mag_filter="nearest"),
    "trilinear": dict(min_filter="linear_mipmap_linear", mag_filter="linear"),
    "aniso16": dict(min_filter="linear_mipmap_linear", mag_filter="linear", max_anisotropy=16),
    "cubic": dict(min_filter="cubic_mipmap_linear", mag_filter="cubic"),
    "ewa": dict(min_filter="ewa", max_anisotropy=16),
}


@pytest.mark.parametrize("name", list(FILTERS))
@pytest.mark.parametrize("granularity", [(2, 2), (8, 4)])
def test_mask_is_exactly_the_groups_read(tex, name, granularity):
    """Decoded by the extension's logic, the mask's groups are exactly the groups holding a read texel."""
    rng = np.random.default_rng(hash((name, granularity)) % 2**32)
    n = 80
    uv = rng.uniform(0.05, 0.95, (n, 2))
    ang = rng.random(n) * 2 * np.pi
    major = np.exp(rng.uniform(np.log(0.5), np.log(40.0), n)) / 256
    minor = major / np.exp(rng.uniform(0, np.log(16.0), n))
    dx = np.stack([np.cos(ang), np.sin(ang)], -1) * major[:, None]
    dy = np.stack([-np.sin(ang), np.cos(ang)], -1) * minor[:, None]
    sampler = _sampler(**FILTERS[name])
    trace = sampling.texel_trace(tex, sampler, uv, dx, dy)
    starts = trace.row_starts()
    for coarse in (False, True):
        fp = footprint(tex, sampler, uv, dx, dy, granularity=granularity, coarse=coarse)
        for i in range(n):
            rows = slice(starts[i], starts[i + 1])
            lv = trace.level[rows]
            level = lv.min() + (1 if coarse else 0)
            assert fp.lod[i] == level and fp.single_level[i] == (lv.min() == lv.max())
            g = tuple(fp.group_size[i])
            assert g[0] >= granularity[0] and g[1] >= granularity[1]
            assert (fp.granularity[i] == 0) == (g == granularity)
            at = lv == level
            want = {(x // g[0], y // g[1]) for x, y in zip(trace.x[rows][at], trace.y[rows][at], strict=True)}
            got = {(a // g[0], c // g[1]) for a, _, c, _ in _decode(fp.anchor[i], fp.offset[i], fp.mask[i], g)}
            assert got == want, (i, coarse)
            weighted = {(x, y) for x, y, w in zip(trace.x[rows][at], trace.y[rows][at], trace.weight[rows][at],
                                                  strict=True) if w != 0}
            assert fp.weighted[i] == len(weighted) and fp.covered[i] >= len(weighted)


def test_anisotropic_footprint_enlarges_the_granularity(tex):
    uv = np.array([[0.5123, 0.5]])  # 16 probes on level 2 over texels 25..40: 9 groups of 2 across
    aniso = _sampler(**FILTERS["aniso16"])
    fp = footprint(tex, aniso, uv, np.array([[64.0 / 256, 0.0]]), np.array([[0.0, 4.0 / 256]]), granularity=(2, 2))
    assert fp.granularity[0] > 0 and fp.group_size[0].tolist() != [2, 2]


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"granularity": (3, 3)}, "granularity"), ({"granularity": (32, 32)}, "granularity"),
    ({"granularity": (2, 2, 2)}, "granularity"), ({"granularity": "2x2"}, "granularity"),
    ({"coarse": "yes"}, "coarse"),
])  # fmt: skip
def test_bad_arguments_are_refused_by_name(tex, kwargs, name):
    with pytest.raises((ValueError, TypeError), match=f"^{name}: "):
        footprint(tex, _sampler(min_filter="linear"), np.array([[0.5, 0.5]]), lod=0.0, **kwargs)


def test_wrap_other_than_clamp_to_edge_is_refused(tex):
    with pytest.raises(ValueError, match="^sampler: .*CLAMP_TO_EDGE"):
        footprint(tex, sampling.Sampler(), np.array([[0.5, 0.5]]), lod=0.0)
