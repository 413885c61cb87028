"""Mip chains: GL level sizes, the area-exact box filter, Lanczos, lazy building, overhead."""

import math

import glref
import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture
from sampling.mipmap import level_sizes


@pytest.mark.parametrize("w,h", [(1, 1), (1, 7), (7, 1), (37, 23), (64, 64), (256, 3), (5, 5)])
def test_level_sizes_follow_gl(w, h):
    sizes = level_sizes(w, h)
    assert sizes[0] == (w, h) and sizes[-1] == (1, 1)
    assert len(sizes) == int(np.floor(np.log2(max(w, h)))) + 1
    for k, (lw, lh) in enumerate(sizes):
        assert (lw, lh) == (max(1, w >> k), max(1, h >> k))


@pytest.mark.parametrize("w,h", [(64, 64), (37, 23), (7, 1), (1, 7), (5, 9), (3, 3)])
def test_box_levels_match_area_overlap_reference(w, h):
    rng = np.random.default_rng(w * 100 + h)
    tex = Texture(rng.random((h, w, 3)).astype(np.float32))
    chain = tex.mipmaps()
    want = tex.data.astype(np.float64)
    for k in range(1, chain.num_levels):
        want = glref.box_downsample(want)
        np.testing.assert_allclose(chain.level(k), want, rtol=0, atol=2e-6)


def test_odd_box_matches_the_issue_formula():
    x = np.random.default_rng(0).random((1, 7, 1)).astype(np.float32)
    m = 3
    want = [((m - i) * x[0, 2 * i, 0] + m * x[0, 2 * i + 1, 0] + (i + 1) * x[0, 2 * i + 2, 0]) / 7 for i in range(m)]
    np.testing.assert_allclose(Texture(x).mipmaps().level(1)[0, :, 0], want, rtol=1e-6)


def test_box_preserves_the_mean_of_power_of_two_textures():
    data = np.random.default_rng(1).random((32, 16, 4)).astype(np.float32)
    chain = Texture(data).mipmaps()
    for k in range(chain.num_levels):
        np.testing.assert_allclose(chain.level(k).mean(axis=(0, 1)), data.mean(axis=(0, 1)), rtol=1e-5)


def test_overhead_tends_to_one_third_and_bytes_per_level():
    chain = Texture(np.zeros((1024, 1024, 4), np.float32)).mipmaps()
    assert chain.bytes_per_level[0] == 1024 * 1024 * 16 and chain.bytes_per_level[-1] == 16
    assert abs(chain.overhead - 1 / 3) < 1e-5
    assert chain.built == 1  # nothing was built to answer


def test_lanczos_keeps_constants_and_differs_from_box():
    const = np.full((32, 32, 1), 0.25, np.float32)
    chain = Texture(const, mip_filter="lanczos").mipmaps()
    for k in range(chain.num_levels):
        np.testing.assert_allclose(chain.level(k), 0.25, rtol=1e-6)
    noise = np.random.default_rng(2).random((32, 32, 1)).astype(np.float32)
    t = Texture(noise)
    assert not np.allclose(t.mipmaps("lanczos").level(1), t.mipmaps("box").level(1))


def test_explicit_levels_are_used_and_validated():
    rng = np.random.default_rng(3)
    l0 = rng.random((8, 8, 1)).astype(np.float32)
    l1 = np.full((4, 4, 1), 0.75, np.float32)
    tex = Texture(l0, mip_levels=[l1])
    out = sampling.sample(tex, Sampler(min_filter="nearest_mipmap_nearest"), [[0.3, 0.3]], lod=1.0)
    np.testing.assert_allclose(out, [[0.75]])
    assert tex.mipmaps().built == 2
    np.testing.assert_allclose(tex.mipmaps().level(2), 0.75)  # built from the last explicit level
    with pytest.raises(ValueError, match=r"mip_levels\[0\]"):
        Texture(l0, mip_levels=[np.zeros((3, 4, 1), np.float32)])
    with pytest.raises(ValueError, match="mip_levels"):
        Texture(l0, mip_levels=[l1] * 5)


def _lanczos3_level(parent: np.ndarray) -> np.ndarray:
    """The next level by a Lanczos-3 filter written from its formula, float64, one output texel at a time.

    Output texel (i, j) of an (h//2, w//2) level sits at input position ((j + ½)·w/m − ½, (i + ½)·h/l − ½)
    in texel-centre units; input texel k along an axis weighs L((k − c)/s), L(t) = sinc(t)·sinc(t/3) for
    |t| < 3, s the level ratio, weights normalised to 1, indices beyond the edge clamped to it.
    """

    def axis_weights(n):
        if n == 1:
            return [[(0, 1.0)]]
        m = n // 2
        s = n / m
        rows = []
        for i in range(m):
            c = (i + 0.5) * s - 0.5
            taps = [(k, math.sin(math.pi * t) * math.sin(math.pi * t / 3) / (math.pi**2 * t * t / 3) if t else 1.0)
                    for k in range(math.floor(c - 3 * s) - 1, math.ceil(c + 3 * s) + 2)
                    for t in [(k - c) / s] if abs(t) < 3]  # fmt: skip
            total = sum(w for _, w in taps)
            rows.append([(min(max(k, 0), n - 1), w / total) for k, w in taps])
        return rows

    h, w, c = parent.shape
    p = parent.astype(np.float64)
    out = np.zeros((max(1, h // 2), max(1, w // 2), c))
    for i, wy in enumerate(axis_weights(h)):
        for j, wx in enumerate(axis_weights(w)):
            out[i, j] = sum(a * b * p[y, x] for y, a in wy for x, b in wx)
    return out


@pytest.mark.parametrize("shape", [(16, 16), (23, 37), (9, 1)])
def test_lanczos_levels_match_a_float64_model(shape):
    rng = np.random.default_rng(sum(shape))
    chain = Texture(rng.random((*shape, 2)).astype(np.float32), mip_filter="lanczos").mipmaps()
    for k in range(1, min(chain.num_levels, 4)):
        parent = chain.level(k - 1)
        np.testing.assert_allclose(chain.level(k), _lanczos3_level(parent), rtol=0, atol=2e-6)
    assert not np.allclose(chain.level(1), Texture(chain.level(0)).mipmaps().level(1), atol=1e-3)  # not the box
