"""The report's residency figures: each configuration's resident tiles, from the traffic's own traces."""

import numpy as np
import pytest

from sampling.cost.trace import TexelTrace
from sampling.report.cost import frame_traces, frame_traffic
from sampling.report.replay import record_lookups
from sampling.residency import TILE_BYTES, tiles
from sampling.residency.layout import ChainLayout
from sampling.residency.tiles import touched_keys, touched_tile_keys
from sampling.scene import render
from sampling.scene.render import sampler_overrides


@pytest.fixture(scope="module")
def batches():
    return record_lookups(render("default", filter="bilinear", size=(48, 32)))


@pytest.mark.parametrize("name", ["trilinear", "aniso16", "ewa"])
def test_resident_figures_are_the_tiles_of_the_frame(batches, name):
    overrides = sampler_overrides(name)
    out = frame_traffic(batches, overrides, (32, 48))
    frame = frame_traces(batches, overrides, 32 * 48)
    resident = full = 0
    for trace in frame.traces:  # the default scene: two 512² textures, the sky's cube map, its irradiance map
        source = next(b.request.material.texture for b in batches
                      if getattr(b.request.material, "texture", None) is not None
                      and b.request.material.texture.width == trace.level_sizes[0][0] and trace.faces == 1) \
            if trace.faces == 1 else None  # fmt: skip
        if source is not None:
            ts = tiles(trace, source, texel_format="rgba8")  # the cache model's format
            resident, full = resident + ts.resident_bytes, full + ts.full_chain_bytes
        else:
            layout = ChainLayout.of(trace.level_sizes, 6, "rgba8")
            keys = np.unique(touched_keys(trace, layout))
            resident += _cube_bytes(layout, keys)
            full += layout.full_chain_bytes
    assert out["resident_bytes"] == resident and out["full_chain_bytes"] == full
    assert out["resident_mb"] == resident / 2**20 and out["resident_share"] == resident / full
    assert 0 < out["resident_share"] <= 1


def _cube_bytes(layout, keys):
    per_face = sum(layout.level_tiles(k) for k in range(layout.packed_first)) + 1  # a face's tail key last
    tail = (keys % per_face) == per_face - 1
    return int((~tail).sum() + tail.sum() * layout.tail_tiles) * TILE_BYTES


def test_marking_kernel_matches_the_numpy_keys(device):
    rng = np.random.default_rng(9)
    for faces, sizes in ((1, ((300, 200), (150, 100), (75, 50), (37, 25), (18, 12), (9, 6), (4, 3), (2, 1), (1, 1))),
                         (6, ((128, 128), (64, 64), (32, 32), (16, 16), (8, 8), (4, 4), (2, 2), (1, 1)))):
        n = 50000
        level = rng.integers(0, len(sizes), n)
        w = np.asarray(sizes)[level]
        x = rng.integers(-1, w[:, 0] + 1)  # border texels (-1, size) included: they mark nothing
        y = rng.integers(-1, w[:, 1] + 1)
        weight = np.where(rng.random(n) < 0.2, 0.0, rng.random(n)).astype(np.float32)
        trace = TexelTrace(sample=np.arange(n), level=level, x=x, y=y, face=rng.integers(0, faces, n),
                           weight=weight, num_samples=n, level_sizes=sizes, faces=faces)
        for fmt in ("rgba32f", "bc1"):
            layout = ChainLayout.of(sizes, faces, fmt)
            for zero in (False, True):
                np.testing.assert_array_equal(touched_tile_keys(trace, layout, zero, device),
                                              np.unique(touched_keys(trace, layout, zero)))


def test_residency_study_from_full_demand_to_the_tails(tmp_path):
    from sampling.report.residency_study import residency_study, study_pictures

    batches = record_lookups(render("default", filter="bilinear", size=(160, 100)))  # finer than the tails need
    truth = np.random.default_rng(3).random((100, 160, 3))
    study = residency_study(batches, truth, filters=("trilinear", "aniso16"), shares=(1.0, 0.5, 0.0))
    rows = study["rows"]
    assert [(r["filter"], r["share"]) for r in rows] == [(f, s) for f in ("trilinear", "aniso16") for s in (1, .5, 0)]
    for r in rows:
        assert r["resident_bytes"] <= r["budget_bytes"] <= r["demand_bytes"]
        if r["share"] == 1.0:  # every demanded tile: nothing clamped, the unconstrained render
            assert r["rmse_unconstrained"] == 0.0 and r["rmse"] == r["rmse_full"] and r["clamped_share"] == 0
        if r["share"] == 0.0:  # the two 512² textures' packed tails alone (one 64 KB tile each)
            assert r["resident_bytes"] == 2 * TILE_BYTES and r["rmse_unconstrained"] > 0
    assert set(study["feedback"]) == {(f, m) for f in ("trilinear", "aniso16") for m in ("checker", "zoneplate")}
    assert all(m.shape == (32, 32) for m in study["feedback"].values())
    written = {}

    def put(name, rgb8):
        written[name] = rgb8
        return f"images/{name}.png"

    shown = study_pictures(study, put, str(tmp_path / "plot.png"))
    assert (tmp_path / "plot.png").stat().st_size > 0 and shown["plot"] == "images/plot.png"
    assert len(written) == 4 and all(img.shape == (256, 256, 3) for img in written.values())
