"""Rendering within a texture-memory budget: every read resident, the finest clamp, the error reported."""

import dataclasses

import numpy as np
import pytest

import sampling
from sampling.cost.trace import TexelTrace
from sampling.residency import Budget, render

TILE = 65536


def _lookups(n, rng):
    """Random uv and derivatives over λ ≈ −1 .. 6 with anisotropy up to ~20 on a 512² texture."""
    uv = rng.random((n, 2))
    ang = rng.random(n) * 2 * np.pi
    major = np.exp(rng.uniform(np.log(0.5), np.log(64.0), n)) / 512
    minor = major / np.exp(rng.uniform(0, np.log(20.0), n))
    dx = np.stack([np.cos(ang), np.sin(ang)], -1) * major[:, None]
    dy = np.stack([-np.sin(ang), np.cos(ang)], -1) * minor[:, None]
    return uv, dx, dy


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(261)
    sizes = sampling.mipmap.level_sizes(512, 512)
    levels = [rng.random((h, w, 4)).astype(np.float32) for w, h in sizes[1:]]  # different data per level
    tex = sampling.Texture(rng.random((512, 512, 4)).astype(np.float32), mip_levels=levels)
    return tex, *_lookups(3000, rng)


SAMPLERS = {
    "trilinear": dict(min_filter="linear_mipmap_linear", mag_filter="linear"),
    "aniso8": dict(min_filter="linear_mipmap_linear", mag_filter="linear", max_anisotropy=8),
    "ewa": dict(min_filter="ewa", max_anisotropy=16),
    "bilinear": dict(min_filter="linear", mag_filter="linear"),
}


def _clamped(sampler, c):
    """The textureClamp sampler, written from the definition: λ >= c; without mipmaps, level c itself."""
    if c == 0:
        return sampler
    if sampler.min_filter.name in ("NEAREST", "LINEAR"):
        name = sampler.min_filter.name.lower() + "_mipmap_nearest"
        return dataclasses.replace(sampler, min_filter=name, min_lod=float(c), max_lod=float(c))
    return dataclasses.replace(sampler, min_lod=float(c))


def _tile_rows(trace, packed_first):
    """(level, x // 64, y // 64) of every read (rgba32f), the packed tail as (packed_first, -1, -1)."""
    sizes = np.asarray(trace.level_sizes)[trace.level]
    inside = (trace.x >= 0) & (trace.y >= 0) & (trace.x < sizes[:, 0]) & (trace.y < sizes[:, 1])
    lv, x, y = trace.level[inside], trace.x[inside], trace.y[inside]
    tail = lv >= packed_first
    return set(zip(np.where(tail, packed_first, lv).tolist(), np.where(tail, -1, x // 64).tolist(),
                   np.where(tail, -1, y // 64).tolist(), strict=True))


@pytest.mark.parametrize("name", list(SAMPLERS))
def test_budget_render_reads_only_resident_tiles(scene, name):
    tex, uv, dx, dy = scene
    sampler = sampling.Sampler(**SAMPLERS[name])
    full = render(tex, sampler, uv, dx, dy, residency=Budget(2**40))
    assert (full.clamp == 0).all() and np.array_equal(full.image, full.unconstrained)
    packed = full.needed.layout.packed_first  # 512² rgba32f: levels 512..64 standard, 32..1 packed
    assert packed == 4 and full.needed.full_chain_bytes == (64 + 16 + 4 + 1 + 1) * TILE
    for share in (0.6, 0.2):
        budget = TILE + int(share * (full.demand_bytes - TILE))
        r = render(tex, sampler, uv, dx, dy, residency=Budget(budget))
        assert r.resident.resident_bytes <= budget
        resident = set(map(tuple, r.resident.tiles.tolist()))
        assert r.clamp.max() > 0
        for c in np.unique(r.clamp):  # trace the constrained render independently, clamp by clamp
            idx = np.flatnonzero(r.clamp == c)
            s = _clamped(sampler, int(c))
            trace = sampling.texel_trace(tex, s, uv[idx], dx[idx], dy[idx])
            assert _tile_rows(trace, packed) <= resident, (c, _tile_rows(trace, packed) - resident)
            np.testing.assert_array_equal(r.image[idx], sampling.sample(tex, s, uv[idx], dx[idx], dy[idx]))
            if c > 0:  # the clamp is the finest: one level finer reads a tile that is not resident
                finer = sampling.texel_trace(tex, _clamped(sampler, int(c) - 1), uv[idx], dx[idx], dy[idx])
                for j in range(len(idx)):
                    rows = finer.sample == j
                    sub = TexelTrace(sample=finer.sample[rows] * 0, level=finer.level[rows], x=finer.x[rows],
                                     y=finer.y[rows], face=finer.face[rows], weight=finer.weight[rows], num_samples=1,
                                     level_sizes=finer.level_sizes)  # fmt: skip
                    assert not _tile_rows(sub, packed) <= resident
        assert _tile_rows(r.trace, packed) <= resident
        assert r.rmse_unconstrained > 0


def test_full_budget_tail_budget_and_truth(scene):
    tex, uv, dx, dy = scene
    sampler = sampling.Sampler(**SAMPLERS["aniso8"])
    first = render(tex, sampler, uv, dx, dy, residency=Budget(2**40), truth=np.zeros((3000, 3)))
    exact = render(tex, sampler, uv, dx, dy, residency=Budget(first.demand_bytes), truth=first.unconstrained)
    assert (exact.clamp == 0).all() and exact.rmse_unconstrained == 0.0 and exact.rmse_truth == 0.0
    assert first.rmse_truth == first.rmse_truth_unconstrained > 0
    tail = render(tex, sampler, uv, dx, dy, residency=Budget(TILE), truth=first.unconstrained)
    assert tail.resident.tiles.tolist() == [[4, -1, -1]]
    assert (tail.trace.level >= 4).all()
    assert tail.rmse_truth == tail.rmse_unconstrained > exact.rmse_unconstrained
    assert tail.rmse_truth_unconstrained == 0.0


def test_levels_policy_keeps_whole_levels(scene):
    tex, uv, dx, dy = scene
    sampler = sampling.Sampler(**SAMPLERS["trilinear"])
    r = render(tex, sampler, uv, dx, dy, residency=Budget(30 * TILE, policy="levels"))
    # tail (1) + level 3 (1) + level 2 (4) + level 1 (16) = 22 tiles; level 0 (64) does not fit
    assert sorted({t[0] for t in r.resident.tiles.tolist()}) == [1, 2, 3, 4]
    assert r.resident.resident_bytes == 22 * TILE
    assert r.clamp.min() >= 0 and (r.trace.level >= 1).all()


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"bytes": 0}, "bytes"), ({"bytes": -5}, "bytes"), ({"bytes": 2**63}, "bytes"), ({"bytes": 1.5e6}, "bytes"),
    ({"bytes": True}, "bytes"), ({"bytes": 2**20, "policy": "lru"}, "policy"),
])  # fmt: skip
def test_bad_budget_is_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name}: "):
        Budget(**kwargs)


def test_bad_render_arguments_are_refused_before_any_lookup(scene, monkeypatch):
    tex, uv, dx, dy = scene
    import sys

    module = sys.modules["sampling.residency.render"]  # the package's `render` is the function

    def no_lookup(*args, **kwargs):
        raise AssertionError("computed a lookup")

    monkeypatch.setattr(module, "sample", no_lookup)
    monkeypatch.setattr(module, "texel_trace", no_lookup)
    tri = sampling.Sampler(**SAMPLERS["trilinear"])
    with pytest.raises(ValueError, match="^residency: "):
        render(tex, tri, uv, dx, dy, residency=2**20)
    with pytest.raises(ValueError, match="^residency: .*below the packed mip tail"):
        render(tex, tri, uv, dx, dy, residency=Budget(1000))
    with pytest.raises(ValueError, match="^sampler: "):
        render(tex, sampling.Sampler(min_filter="sat"), uv, dx, dy, residency=Budget(2**20))
    with pytest.raises(ValueError, match="^truth: "):
        render(tex, tri, uv, dx, dy, residency=Budget(2**20), truth=np.zeros((5, 3)))
